"""``--executor ray``: the same per-ball outcomes as ``--jobs 1``, streamed into the log, resumable.

The Ray tests start a local Ray instance of two CPUs (``ray.init(num_cpus=2)``, what the
executor does without ``RAY_ADDRESS``); they are skipped when Ray is not installed.
"""

from __future__ import annotations

import importlib.util
import json
import operator
import os
import subprocess
import sys
from pathlib import Path

import pytest
from cli_helpers import PINGPONG, without_timing

from pingpong.evaluation import EXECUTORS, make_executor

#: Long end-to-end runs: in the slow group that .ci/run also runs.
pytestmark = pytest.mark.slow

needs_ray = pytest.mark.skipif(importlib.util.find_spec("ray") is None,
                               reason='ray is not installed (pip install -e ".[cluster]")')


def _env() -> dict[str, str]:
    """This environment without RAY_ADDRESS: the executor starts its own local instance."""
    return {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}


def _evaluate(out: Path, *args: str) -> dict:
    proc = subprocess.run([*PINGPONG, "evaluate", "rally", "--json", str(out), "--no-progress",
                           *args], capture_output=True, text=True, timeout=300, env=_env())
    assert proc.returncode == 0, proc.stderr
    return without_timing(json.loads(out.read_text()))


def _strip_jobs(data: dict) -> dict:
    for key in ("jobs", "jobs_requested"):
        data["summary"].pop(key)
    return data


def test_ray_is_registered_and_imported_lazily() -> None:
    """The registry knows ``ray``; importing pingpong.evaluation does not import Ray."""
    code = "import sys, pingpong.evaluation as e; print('ray' in e.EXECUTORS, 'ray' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.stdout.split() == ["True", "False"], proc.stderr
    assert set(EXECUTORS) == {"local", "ray"}


def test_missing_ray_exits_2_naming_the_extra(tmp_path: Path) -> None:
    """Without Ray, ``--executor ray`` exits 2 saying which extra to install (nothing runs)."""
    code = ("import importlib.util as u; find = u.find_spec\n"
            "u.find_spec = lambda name, *a: None if name == 'ray' else find(name, *a)\n"
            "from pingpong.cli import main\n"
            f"raise SystemExit(main(['evaluate', 'rally', '--count', '2', '--jobs', '2', "
            f"'--executor', 'ray', '--json', {str(tmp_path / 'o.json')!r}]))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith("pingpong evaluate: error: --executor: ray is not installed")
    assert 'pip install -e ".[cluster]"' in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o.json").exists()


@needs_ray
def test_ray_executor_streams_results_and_reraises_task_errors() -> None:
    """Results come back (in completion order) for every task; a task's error is raised as
    itself, with the Ray worker's traceback as a note; the local instance is shut down."""
    import ray

    with make_executor("ray", 2, None, (), operator.add) as runner:
        got = sorted(runner.run([(i, 10) for i in range(5)]))
        assert len(runner.pids()) == 2
    assert got == [10, 11, 12, 13, 14]
    assert not ray.is_initialized()
    with pytest.raises(ZeroDivisionError) as err, make_executor(
            "ray", 2, None, (), operator.truediv) as runner:
        list(runner.run([(1, 1), (1, 0)]))
    assert any("Ray worker" in note for note in err.value.__notes__)


@needs_ray
def test_ray_gives_the_outcomes_of_jobs_1_and_resumes(tmp_path: Path) -> None:
    """Two balls as Ray tasks (two actors) give the same per-ball records as ``--jobs 1``;
    ``--resume`` on Ray continues a log holding the first ball and gives the same JSON."""
    one = _strip_jobs(_evaluate(tmp_path / "one.json", "--count", "3"))
    ray2 = _evaluate(tmp_path / "ray.json", "--count", "2", "--jobs", "2", "--executor", "ray")
    assert ray2["summary"]["jobs"] == 2
    assert ray2["balls"] == one["balls"][:2]
    lines = (tmp_path / "ray.jsonl").read_text().splitlines()
    assert len(lines) == 3 and sorted(json.loads(x)["index"] for x in lines[1:]) == [0, 1]
    # A log of the 3-ball run cut after its first ball, resumed on Ray (two balls left).
    log = (tmp_path / "one.jsonl").read_text().splitlines()
    (tmp_path / "resumed.jsonl").write_text("\n".join(log[:2]) + "\n")
    resumed = _evaluate(tmp_path / "resumed.json", "--count", "3", "--jobs", "2",
                        "--executor", "ray", "--resume")
    assert _strip_jobs(resumed) == one
