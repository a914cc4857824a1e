"""Bad input is refused before anything runs; Ctrl-C and --resume keep the results.

Every user error exits with code 2 and one line ``pingpong <cmd>: error: <field>: ...`` naming
the field (no traceback). The table runs ``pingpong.cli.main`` in this process (the errors come
before any simulation); the interruption tests run the real command.
"""

from __future__ import annotations

import json
import logging
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from cli_helpers import PINGPONG, alive, default_sigint, without_timing, worker_pids

from pingpong.ball import DEFAULT_SUBSET, load_ball_states
from pingpong.cli import main


@pytest.fixture(autouse=True)
def _keep_logging():
    """main() sets the levels of the pingpong loggers: put them back after each test."""
    names = ["pingpong"] + [n for n in logging.root.manager.loggerDict if n.startswith("pingpong")]
    levels = {n: logging.getLogger(n).level for n in names}
    handlers = list(logging.root.handlers)
    yield
    for n, level in levels.items():
        logging.getLogger(n).setLevel(level)
    logging.root.handlers[:] = handlers


def _files(tmp: Path) -> dict[str, str]:
    """Files the table's rows refer to, as {NAME} placeholders."""
    (tmp / "folder").mkdir()
    (tmp / "a_file").write_text("x")
    (tmp / "empty.json").write_text("[]")
    outgoing = [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] >= 0.0][:1]
    (tmp / "outgoing.json").write_text(json.dumps(outgoing))
    (tmp / "corrupt_model.json").write_text('{"format": "sadmp-model", "version": 1}')
    (tmp / "not_eval.json").write_text(json.dumps({"balls": [1, 2], "note": "not mine"}))
    (tmp / "six.urdf").write_text(_six_joint_arm())
    names = {"TMP": "", "FOLDER": "folder", "A_FILE": "a_file", "EMPTY": "empty.json",
             "OUTGOING": "outgoing.json", "CORRUPT_MODEL": "corrupt_model.json",
             "NOT_EVAL": "not_eval.json", "SIX": "six.urdf"}
    incoming = [r for r in load_ball_states(DEFAULT_SUBSET) if r["vel_y"] < 0.0][:2]
    for name, changes in _BAD_RECORDS.items():
        records = [{**incoming[0], "id": name.lower(), **changes}]
        if name == "TWINS":
            records = [{**incoming[0], "id": "twin"}, {**incoming[1], "id": "twin"}]
        (tmp / f"{name.lower()}.json").write_text(json.dumps(records))
        names[name] = f"{name.lower()}.json"
    (tmp / "two.json").write_text(json.dumps(incoming))
    names["REPEATED"] = "repeated.json"
    (tmp / "repeated.json").write_text('[{"id": "r", "pos_x": 0.1, "pos_x": 0.2}]')
    names["TWO"] = "two.json"
    return {k: str(tmp / v) for k, v in names.items()}


#: Ball files of one unphysical record each (its id: the name in lower case), and TWINS: two
#: records with one id. The table top is z = 0, the floor z = -0.76 m, the net at y = 0.
_BAD_RECORDS = {
    "FAST": {"vel_y": -1e6}, "SPIN": {"w_vel_z": 1e5}, "UNDER": {"pos_z": -1.0},
    "IN_TABLE": {"pos_x": 0.1, "pos_y": -0.5, "pos_z": -0.05},
    "IN_NET": {"pos_x": 0.0, "pos_y": 0.005, "pos_z": 0.08}, "FAR": {"pos_y": 50.0},
    "NOT_FINITE": {"vel_x": float("nan")}, "TWINS": {},
}


def _six_joint_arm() -> str:
    """A URDF arm with six revolute joints (one too few)."""
    inertial = ('<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" '
                'iyz="0" izz="0.01"/></inertial>')
    links = "".join(f'<link name="l{i}">{inertial}</link>' for i in range(7))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        f'<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>'
        f'<limit lower="-2" upper="2" velocity="5" effort="50"/></joint>' for i in range(1, 7))
    return f'<robot name="six">{links}{joints}</robot>'



_OUT = "{TMP}/out.json"
# (argv, scenario YAML body or None, substring naming the field). A YAML body is written to
# {TMP}/bad.yaml as scenario ``bad`` and passed as SCENARIO to ``evaluate``.
CASES = [
    # Scenario fields: ranges, finiteness, files.
    ([], "planner: {swing_time: -1.0}", "planner.swing_time"),
    ([], "planner: {landing_target: [.nan, 0.8, 0]}", "planner.landing_target"),
    ([], "planner: {landing_target: [0.0, 1.6, 0.0]}", "planner.landing_target"),
    ([], "planner: {landing_target: [0.9, 0.8, 0.0]}", "planner.landing_target"),
    ([], "simulation: {time_step: 0.5}", "simulation.time_step"),
    ([], "estimator: {meas_sigma: -0.002}", "estimator.meas_sigma"),
    ([], "random_seed: -1", "random_seed"),
    ([], "estimator: {max_step: 0}", "estimator.max_step"),
    ([], "balls: {first: 5000}", "balls.first"),
    ([], "ball: {radius: .inf}", "ball.radius"),
    ([], "camera: {rate_hz: 0}", "camera.rate_hz"),
    ([], "predictor: {horizon: -1.0}", "predictor.horizon"),
    ([], "striking: {step: .nan}", "striking.step"),
    ([], "balls: !Launcher {spin_max: -5.0}", "balls.spin_max"),
    (["--jobs", "2"], "model: no_such_model.json", "model"),
    # The robot section (contract 6).
    ([], "robot: {model: no_such_arm.urdf}", "robot.model"),
    ([], "robot: {model: package://pingpong_models/no_such_arm.urdf}", "robot.model"),
    ([], "robot: {model: {SIX}, base_frame: l0, paddle_frame: l6}", "robot.model"),
    ([], "robot: {paddle_frame: no_such_link}", "robot.paddle_frame"),
    ([], "robot: {base_frame: no_such_link}", "robot.base_frame"),
    ([], "robot: {arm_joints: [a, b, c, d, e, f, g]}", "robot.arm_joints"),
    ([], "robot: {arm_joints: [shoulder_pitch]}", "robot.arm_joints"),
    ([], "robot: {X_WB: {translation: [0.0, -1.0, -0.15]}}", "robot.X_WB"),
    ([], "robot: {X_WB: {translation: [0.0, -2.0]}}", "robot.X_WB.translation"),
    ([], "robot: {X_FH: {rotation: 90}}", "robot.X_FH.rotation"),
    ([], "robot: {base: walking}", "robot.base"),
    ([], "robot: {stepping: {x_range: [0.1, 0.5]}}", "robot.stepping.x_range"),
    ([], "robot: {stepping: {v_max_x: 0.0}}", "robot.stepping.v_max_x"),
    ([], "robot: {stepping: {lean_range_deg: [0.0, 20.0]}}", "robot.stepping.lean_range_deg"),
    ([], "robot: {base: stepping, stepping: {lean_range_deg: [0.0, 20.0], "
         "lean_joints: [waist_pitch, elbow]}}", "robot.stepping.lean_joints"),
    ([], "robot: {base: stepping, stepping: {lean_range_deg: [0.0, 60.0]}}",
     "robot.stepping.lean_range_deg"),
    ([], "robot: {base: stepping, stepping: {lean_range_deg: [0.0, 40.0]}}",
     "robot.stepping.lean_range_deg"),
    ([], "robot: {base: stepping, stepping: {lean_range_deg: [0.0, 20.0], lean_joints: [a, b]}}",
     "robot.stepping.lean_joints"),
    ([], "predictor: {strike_point: everywhere}", "predictor.strike_point"),
    ([], "striking: {face_rule: brush}", "striking.face_rule"),
    ([], "ik: {major_iterations: 0}", "ik.major_iterations"),
    ([], "ik: {optimality_tolerance: -1}", "ik.optimality_tolerance"),
    (["--jobs", "2"], "model: {CORRUPT_MODEL}", "model"),
    # Ball files.
    (["rally", "--balls", "{EMPTY}"], None, "--balls"),
    (["rally", "--balls", "{OUTGOING}"], None, "--balls"),
    (["rally", "--balls", "{TMP}/no_such.json"], None, "--balls"),
    # Output locations.
    (["rally", "--json", "{FOLDER}"], None, "--json"),
    (["rally", "--json", "{A_FILE}/out.json"], None, "--json"),
    (["rally", "--json", "/proc/pingpong-no-such/out.json"], None, "--json"),  # unwritable
    (["rally", "--plots", "{A_FILE}"], None, "--plots"),
    (["run", "--json", "{FOLDER}"], None, "--json"),
    (["run", "--record", "{FOLDER}"], None, "--record"),
    (["learn", "--out", "{FOLDER}"], None, "--out"),
    # Counts, jobs, seeds, files of the other commands.
    (["rally", "--count", "0"], None, "--count"),
    (["rally", "--count", "many"], None, "--count"),
    (["rally", "--jobs", "0"], None, "--jobs"),
    (["learn", "--seed", "-1", "--out", "{TMP}/m.json"], None, "--seed"),
    (["learn", "--demos", "{TMP}/no_such.json", "--out", "{TMP}/m.json"], None, "--demos"),
    (["learn", "--demos", "{NOT_EVAL}", "--out", "{TMP}/m.json"], None,
     "expected an object with a 'demonstrations' list"),
    (["plots", "{NOT_EVAL}", "--out", "{TMP}/plots"], None, "not an evaluation"),
    (["plots", "{NOT_EVAL}", "--out", "{A_FILE}"], None, "--out"),
    (["{TMP}/no_such.yaml"], None, "SCENARIO"),
    # Unphysical balls: the record's id and field are named.
    (["rally", "--balls", "{FAST}"], None,
     "record id 'fast' fields 'vel_x', 'vel_y', 'vel_z': the speed must be <= 40 m/s"),
    (["rally", "--balls", "{SPIN}"], None, "record id 'spin' fields 'w_vel_x', 'w_vel_y', "
                                           "'w_vel_z': the spin must be <= 1500 rad/s"),
    (["rally", "--balls", "{UNDER}"], None, "record id 'under' field 'pos_z': must be above "
                                            "the floor"),
    (["rally", "--balls", "{IN_TABLE}"], None, "record id 'in_table' field 'pos_z': the ball "
                                               "is inside or under the table"),
    (["rally", "--balls", "{IN_NET}"], None, "record id 'in_net' field 'pos_y': the ball is "
                                             "inside the net"),
    (["rally", "--balls", "{FAR}"], None, "record id 'far' field 'pos_y': must be within 3 m "
                                          "of the table"),
    (["rally", "--balls", "{NOT_FINITE}"], None, "record id 'not_finite' field 'vel_x' is not "
                                                 "finite"),
    (["rally", "--balls", "{TWINS}"], None, "record id 'twin' is given twice"),
    (["rally", "--balls", "{REPEATED}"], None, "key 'pos_x' is given twice in one record "
                                               "(record id 'r')"),
    (["rally", "--balls", "{TWO}", "--count", "5"], None, "--count: must be <= 2"),
    (["rally", "--count", "100000"], None, "--count: must be <= "),
    (["run", "rally", "--count", "100000"], None, "--count: must be <= "),
    ([], "balls: {count: 100000}", "balls.count: must be <= "),
    # YAML: a key given twice, the exponent form read as a number (then range-checked).
    ([], "ball: {radius: 0.02, radius: 0.03}", "ball.radius: given twice"),
    ([], "camera: {rate_hz: 1e9}", "camera.rate_hz: must be in (0, 10000] Hz, got "
                                   "1000000000.0 Hz"),
    ([], "ball: {k_drag: 1E2}", "ball.k_drag: must be in [0, 10] 1/m, got 100.0 1/m"),
    ([], "simulation: {max_time: 1e12}", "simulation.max_time: must be in (0, 10] s"),
    ([], "rally: {max_hits: 1e12}", "rally.max_hits: expected an integer, got 1000000000000.0"),
    ([], "balls: !Launcher {count: 1000000000000}", "balls.count: must be in [1, 100000]"),
    ([], "ball: {mass: -1}", "ball.mass: must be in (0, 1] kg, got -1.0 kg"),
    ([], "ball: {radius: .nan}", "ball.radius: must be finite"),
    ([], "robot: {X_WB: {translation: [.nan, -2.0, -0.15]}}",
     "robot.X_WB.translation: must be finite"),
    ([], "robot: {X_WB: {rotation: !Rpy {deg: [0.0, .inf, 90.0]}}}",
     "robot.X_WB.rotation: must be a fixed, finite rotation"),
]


def _fill(text: str, files: dict[str, str]) -> str:
    for name, path in files.items():
        text = text.replace("{" + name + "}", path)
    return text


def _argv(args: list[str], yaml_body: str | None, files: dict[str, str]) -> list[str]:
    """The full argument list of a row (``evaluate`` unless the row names a command)."""
    args = [_fill(a, files) for a in args]
    if yaml_body is not None:
        path = Path(files["TMP"]) / "bad.yaml"
        path.write_text("bad:\n  " + _fill(yaml_body, files) + "\n")
        args = [str(path), *args]
    if not args or args[0] not in ("run", "learn", "plots"):
        args = ["evaluate", *args]
        if "--json" not in args:
            args += ["--json", _fill(_OUT, files)]
    return args


@pytest.mark.parametrize(("args", "yaml_body", "field"), CASES,
                         ids=[f"{' '.join(a)} {y or ''}".strip() for a, y, _ in CASES])
def test_bad_input_exits_2_with_one_line_naming_the_field(
        tmp_path: Path, capsys: pytest.CaptureFixture, args: list[str], yaml_body: str | None,
        field: str) -> None:
    """Exit code 2, one line ``pingpong <cmd>: error: ...`` naming the field, nothing written."""
    argv = _argv(args, yaml_body, _files(tmp_path))
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's usage errors
        code = stop.code
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if ": error: " in line]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith(f"pingpong {argv[0]}: error: "), err
    assert field in lines[0], err
    assert "Traceback" not in err
    assert not (tmp_path / "out.json").exists() and not (tmp_path / "out.jsonl").exists()







@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.slow
def test_ctrl_c_stops_workers_writes_partial_json_and_exits_130(tmp_path: Path) -> None:
    """SIGINT after the first streamed record: exit 130 before the other balls run, no
    traceback, the partial JSON written (interrupted, its balls in the log), and no worker
    process left."""
    out, log = tmp_path / "out.json", tmp_path / "out.jsonl"
    argv = [*PINGPONG, "evaluate", "rally", "--count", "6", "--jobs", "2", "--json", str(out),
            "--no-progress"]
    # The command starts with SIGINT at its default, as from a terminal: a test run started in
    # the background of a non-interactive shell inherits SIGINT ignored, and Python then never
    # raises KeyboardInterrupt.
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)
    deadline = time.monotonic() + 240
    while not (log.exists() and len(log.read_text().splitlines()) >= 2):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read()
        time.sleep(0.05)
    workers = worker_pids(proc.pid)
    assert len(workers) == 2
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted after" in stderr
    data = json.loads(out.read_text())
    assert data["summary"]["interrupted"] is True and data["summary"]["balls_requested"] == 6
    logged = [json.loads(line) for line in log.read_text().splitlines()[1:]]
    assert 1 <= data["summary"]["balls"] == len(data["balls"]) == len(logged) < 6
    assert not [pid for pid in workers if alive(pid)]


@pytest.mark.slow
def test_resume_skips_logged_balls_and_gives_the_uninterrupted_json(tmp_path: Path) -> None:
    """A run cut after its first ball (its log truncated, a half-written line left) resumes:
    the logged ball is not run again, the final JSON equals the uninterrupted one."""
    full, cut = tmp_path / "full.json", tmp_path / "cut.json"
    base = ["evaluate", "rally", "--count", "2", "--no-progress"]
    proc = subprocess.run([*PINGPONG, *base, "--json", str(full)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = (tmp_path / "full.jsonl").read_text().splitlines()
    assert len(lines) == 3  # header and two balls
    (tmp_path / "cut.jsonl").write_text("\n".join(lines[:2]) + "\n" + lines[2][:40])
    proc = subprocess.run([*PINGPONG, *base, "--json", str(cut), "--resume"], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    first, second = json.loads(full.read_text()), json.loads(cut.read_text())
    assert without_timing(first) == without_timing(second)
    # The logged ball kept its record (its wall time too): it was not simulated again.
    assert first["balls"][0]["wall_time_s"] == second["balls"][0]["wall_time_s"]
    assert len((tmp_path / "cut.jsonl").read_text().splitlines()) == 3


def test_resume_refuses_the_log_of_another_run(tmp_path: Path,
                                               capsys: pytest.CaptureFixture) -> None:
    """--resume with a log written by another scenario or seed exits 2 naming --resume."""
    log = tmp_path / "out.jsonl"
    log.write_text(json.dumps({"format": "pingpong-evaluation-log", "scenario": "rally",
                               "method": "sadmp", "seed": 99, "fingerprint": "0"}) + "\n")
    code = main(["evaluate", "rally", "--count", "1", "--json", str(tmp_path / "out.json"),
                 "--resume", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "--resume" in err and "another run" in err, err


def test_internal_errors_are_exit_1_with_the_traceback_only_with_v(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    """A bug (not a user error) exits 1; its traceback is printed only with -v."""
    import pingpong.cli as cli

    def boom(*_: object) -> None:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli, "resolve_scenario", boom)
    assert main(["run"]) == 1
    err = capsys.readouterr().err
    assert "internal error: ZeroDivisionError" in err and "Traceback" not in err
    assert main(["-v", "run"]) == 1
    assert "Traceback" in capsys.readouterr().err
