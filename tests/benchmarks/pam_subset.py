"""Write the launcher-flight subset of tests/data/pam/ from the MPI-IS archive (BSD-3).

Usage: ``python tests/benchmarks/pam_subset.py ball_trajectories.zip`` (the archive of
intelligent-soft-robots/pam_configuration, ``config/context/ball_trajectories``). Keeps the
first ``PER_SETUP`` flights (file-name order) of each of the four launcher set-ups that
bounce once on the table and stay above it for the post-bounce samples kept, as positions
(mm, the lab's frame) and the camera frames between samples: a sample is taken every 10 ms
of the latest camera frame, so consecutive samples are one, two (mostly) or three frames
apart; the frame count is the velocity-projected step over the nominal frame, rounded.
"""

from __future__ import annotations

import json
import sys
import zipfile
from pathlib import Path

import numpy as np

SETUPS = ("ball_gun_pos_1", "ball_gun_pos_2", "ball_gun_pos_3", "new_ball_gun")
PER_SETUP = 8
NOMINAL_FRAME = 1.0 / 180.0  # s, for the rounding only (the period is fitted)
OUT = Path(__file__).resolve().parents[1] / "data" / "pam" / "launcher_flights.json"


def _frames(ob: np.ndarray) -> list[int]:
    """Camera frames between consecutive samples (velocity-projected steps, rounded)."""
    dp = np.diff(ob[:, 0:3], axis=0)
    vm = 0.5 * (ob[1:, 3:6] + ob[:-1, 3:6])
    dt = np.einsum("ij,ij->i", dp, vm) / np.maximum(np.einsum("ij,ij->i", vm, vm), 1e-9)
    return [int(max(1, round(d / NOMINAL_FRAME))) for d in dt]


def _bounce(z: np.ndarray) -> int | None:
    """Index of the table bounce: the first local minimum below -0.38 m (the lab's z)."""
    for i in range(2, len(z) - 12):
        if z[i] < -0.38 and z[i] <= z[i - 1] and z[i] <= z[i + 1] and z[i + 2] > z[i]:
            return i
    return None


def main(archive: str) -> None:
    """Write ``OUT`` from the archive."""
    out: dict = {"source": "intelligent-soft-robots/pam_configuration, ball_trajectories.zip",
                 "licence": "BSD-3-Clause (see LICENSE in this folder)",
                 "units": "positions mm (lab frame); frames: camera frames between samples",
                 "setups": {}}
    with zipfile.ZipFile(archive) as z:
        names = sorted(n for n in z.namelist() if n.endswith(".json"))
        for setup in SETUPS:
            kept = []
            for name in (n for n in names if f"/{setup}/" in n):
                ob = np.array(json.loads(z.read(name))["ob"])
                ib = _bounce(ob[:, 2])
                if ib is None or np.min(ob[ib + 1:ib + 30, 2]) < ob[ib, 2] - 0.02:
                    continue
                kept.append({"file": name.split("/")[-1],
                             "p_mm": np.round(1000.0 * ob[:, 0:3]).astype(int).tolist(),
                             "frames": _frames(ob)})
                if len(kept) == PER_SETUP:
                    break
            out["setups"][setup] = kept
    OUT.write_text(json.dumps(out, separators=(",", ":")))


if __name__ == "__main__":
    main(sys.argv[1])
