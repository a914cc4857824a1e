"""Generalization to held-out demonstrations: SADMP against simple baselines, on every set.

Each set is split into folds (seeded k-fold, or leave-one-out for small sets); every method is
fitted on the training demonstrations of a fold and asked for each held-out demonstration with
that demonstration's own start x0, goal g (its last sample) and duration τ. The prediction is
compared with the held-out demonstration on normalised time s = t/τ (200 points), every DoF
divided by its range over the whole set (so m, rad and mm DoFs weigh alike):

* ``rmse``: RMS over s and DoFs of the position difference [fraction of the range];
* ``end``: norm of the position difference at s = 1 [fraction of the range];
* ``peak_v``: |max speed − true max speed| / true max speed (speed in ranges per unit s);
* ``peak_t``: |s of the speed peak − its true s|.

Methods (the same splits for all):

* ``sadmp``: the paper's method, ``StyleAdaptiveDMP(n_styles=2)``, eq. 13;
* ``nearest``: the paper's baseline, the principal weights of the nearest principal goal;
* ``stretched``: the training demonstration whose goal is nearest (range-scaled distance),
  stretched to τ and offset linearly from its own start and goal to x0 and g;
* ``one_dmp``: one DMP whose weights are fitted by least squares on the forcing targets of all
  training demonstrations together;
* ``promp``: movement_primitives' ProMP (weights of every demonstration, their mean and
  covariance) conditioned on x0 at s = 0 and on g at s = 1: an oracle-like reference;
* ``generalizing``: ``StyleAdaptiveDMP.generalizing()``, the best documented options (both
  local spaces, ``local_space="both"``);
* with ``--candidates``: one row per candidate explanation of SADMP's losses (see
  docs/generalization.md), each changing one option of the paper's method, and
  ``c5_sadmp_stretched`` and ``c5_nearest_stretched`` (eq. 13 and the nearest principal goal
  blending the principal trajectories themselves, stretched and offset linearly: no DMP),
  ``c6_sadmp_rescaled_velocity`` and ``c6_nearest_rescaled_velocity`` (strike sets only: the
  moving-target form's final velocity rescaled to the new duration, Σ c_k ġ_k τ_k/τ),
  ``generalizing_trajectory`` (``generalizing(local_space="trajectory")``: the stretched
  demonstrations alone, the previous ``generalizing()``),
  ``generalizing_weights`` (``generalizing(local_space="weights", smoothing="auto")``: the
  DMP weights blended, not the stretched demonstrations: the previous ``generalizing()``),
  and, all blending the DMP weights with these two options (the space they were measured
  in): ``generalizing_unsmoothed``
  (``generalizing(smoothing=None)``: finite differences) and
  ``generalizing_dmp_frame`` (``generalizing(local_frame="dmp")``: the blend moved to the new
  start and goal by the DMP's own response, not along straight lines),
  ``generalizing_select`` (``generalizing(local_average=False)``: the one (h, ρ) of the least
  leave-one-out error instead of the error-weighted average of all), ``generalizing_fine_h``
  (``generalizing()`` with three smaller bandwidths, 0.01–0.03, among the candidates), and
  ``h_<h>``:
  ``generalizing(local_average=False)`` with its bandwidth fixed to h (the ridge still chosen
  by leave-one-out), to tell whether the leave-one-out choice or the blend itself loses.

Sets: ``strokes`` (the shipped strike strokes, blade centre in W up to the impact, 3-D),
``strokes_joints`` (the same strokes as the arm's joint angles, 7-D), ``robocup`` (the SSL
demonstrations, x, y, W), ``lasa_mm1`` … ``lasa_mm4`` (LASA handwriting Multi_Models 1–4, real
recorded motion, reversed in time so that the demonstrations share a start and differ in
their goals, as in the paper's setting).

Run:  python tests/benchmarks/bench_generalize.py [--sets strokes,robocup] [--candidates]
      [--rows generalizing_dmp_frame,c2_styles_3] [--folds 5] [--seed 0] [--json OUT.json]
      [--trials]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import sadmp

ROOT = Path(__file__).resolve().parents[2]
DEMO_DIR = ROOT / "scenarios" / "demonstrations"
N_EVAL = 200  # points of normalised time the errors are taken on
FINE_BANDWIDTHS = (0.01, 0.02, 0.03)  # the generalizing_fine_h row's extra, smaller h
WEIGHTS = {"local_space": "weights", "smoothing": "auto"}  # the DMP-weight blend's rows
Demo = tuple[np.ndarray, np.ndarray]
STRIKE_ONLY = ("c6_sadmp_rescaled_velocity", "c6_nearest_rescaled_velocity")  # final velocity


@dataclass
class DemoSet:
    """One set: demonstrations (t (T,) [s], x (T, D)) and how DMPs are run on it."""

    name: str
    demos: list[Demo]
    final_velocity: bool = False
    n_kernels: int = 30
    note: str = ""
    scale: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        allx = np.concatenate([x for _, x in self.demos])
        self.scale = np.maximum(allx.max(axis=0) - allx.min(axis=0), 1e-9)


# -- the sets --------------------------------------------------------------------------------
def strokes_sets() -> list[DemoSet]:
    """The shipped strike strokes: paddle paths (3-D) and joint angles (7-D), to the impact."""
    from scipy.interpolate import CubicSpline

    from pingpong.learning import approach, load_demonstrations

    out = [DemoSet("strokes", [approach(d) for d in load_demonstrations()], True, 15,
                   "blade centre p_WP [m], start to impact")]
    joints = DEMO_DIR / "strokes_joints.json"
    if joints.is_file():
        demos = []
        for d in load_demonstrations(joints):
            spline = CubicSpline(d.t, d.q, axis=0)
            t = np.concatenate([d.t[d.t < d.t_impact - 1e-6], [d.t_impact]])
            demos.append((t, spline(t)))
        out.append(DemoSet("strokes_joints", demos, True, 15,
                           "the same strokes as joint angles q [rad], start to impact"))
    return out


def robocup_set() -> DemoSet:
    """The SSL demonstrations, low-passed as the experiment does (x, y [m], W [rad])."""
    from pingpong.robocup import ExperimentParams, load_demos
    from pingpong.robocup.demos import filter_demos

    demos = filter_demos(load_demos(), ExperimentParams().filter_cutoff_hz)
    return DemoSet("robocup", [(d.t, d.x) for d in demos], False, 30,
                   "SSL robot pose x, y [m], W [rad]")


def lasa_sets() -> list[DemoSet]:
    """LASA Multi_Models 1–4, reversed in time (common start, different goals) [mm]."""
    data = json.loads((DEMO_DIR / "lasa_multi_models.json").read_text(encoding="utf-8"))
    out = []
    for i, (name, records) in enumerate(data["shapes"].items()):
        demos = []
        for r in records:
            t, x = np.asarray(r["t"]), np.asarray(r["x"])
            demos.append((t[-1] - t[::-1], x[::-1].copy()))
        out.append(DemoSet(f"lasa_mm{i + 1}", demos, False, 30,
                           f"LASA {name}, reversed in time, [mm]"))
    return out


def all_sets(names: Sequence[str] | None) -> list[DemoSet]:
    """The sets named (all by default)."""
    sets = [*strokes_sets(), robocup_set(), *lasa_sets()]
    return [s for s in sets if names is None or s.name in names]


# -- the methods -----------------------------------------------------------------------------
Predictor = Callable[[np.ndarray, np.ndarray, float], np.ndarray]  # (x0, g, τ) -> x (N_EVAL, D)
S_EVAL = np.linspace(0.0, 1.0, N_EVAL)


def on_s(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """A trajectory resampled on normalised time S_EVAL, (N_EVAL, D)."""
    s = (t - t[0]) / (t[-1] - t[0])
    return np.stack([np.interp(S_EVAL, s, x[:, d]) for d in range(x.shape[1])], axis=1)


def sadmp_method(ds: DemoSet, method: str | None, **options) -> Callable[[list[Demo]],
                                                                          Predictor]:
    """A StyleAdaptiveDMP with ``options``, rolled out by ``method`` (None: its default)."""
    def fit(train: list[Demo]) -> Predictor:
        model = sadmp.StyleAdaptiveDMP(n_kernels=ds.n_kernels, final_velocity=ds.final_velocity,
                                       **options).fit(train)
        return _predictor(model, method)
    return fit


def generalizing_method(ds: DemoSet, **overrides) -> Callable[[list[Demo]], Predictor]:
    """Contract 11: ``StyleAdaptiveDMP.generalizing(**overrides)``, its default rollout."""
    def fit(train: list[Demo]) -> Predictor:
        model = sadmp.StyleAdaptiveDMP.generalizing(
            n_kernels=ds.n_kernels, final_velocity=ds.final_velocity, **overrides).fit(train)
        return _predictor(model, None)
    return fit


def _predictor(model: sadmp.StyleAdaptiveDMP, method: str | None) -> Predictor:
    def predict(x0: np.ndarray, g: np.ndarray, tau: float) -> np.ndarray:
        kw = {} if method is None else {"method": method}
        r = model.rollout(g, x0=x0, duration=tau, dt=tau / 400, **kw)
        return on_s(r.t, r.x)
    return predict


def rescaled_velocity_method(ds: DemoSet, method: str) -> Callable[[list[Demo]], Predictor]:
    """Eq. 13 (``"sadmp"``) or the nearest principal goal (``"nearest"``) with the final
    velocity of the moving-target form rescaled to the new duration: Σ_k c_k ġ_k τ_k / τ
    (the principal trajectories stretched to τ arrive so), not Σ_k c_k ġ_k."""
    def fit(train: list[Demo]) -> Predictor:
        model = sadmp.StyleAdaptiveDMP(n_kernels=ds.n_kernels, final_velocity=True).fit(train)
        V = model.principal_goal_velocities_ * model.principal_durations_[:, None]

        def predict(x0: np.ndarray, g: np.ndarray, tau: float) -> np.ndarray:
            gd = (V[model.nearest_style(g)] if method == "nearest" else
                  np.einsum("dm,md->d", model.style_coefficients(g), V)) / tau
            r = model.rollout(g, x0=x0, duration=tau, dt=tau / 400, method=method,
                              goal_velocity=gd)
            return on_s(r.t, r.x)
        return predict
    return fit


def stretched_method(ds: DemoSet) -> Callable[[list[Demo]], Predictor]:
    """The training demonstration of the nearest goal, stretched and offset linearly."""
    def fit(train: list[Demo]) -> Predictor:
        shapes = [on_s(t, x) for t, x in train]
        goals = np.array([x[-1] for _, x in train]) / ds.scale

        def predict(x0: np.ndarray, g: np.ndarray, tau: float) -> np.ndarray:
            k = int(np.argmin(np.linalg.norm(goals - g / ds.scale, axis=1)))
            y = shapes[k]
            return y + np.outer(1.0 - S_EVAL, x0 - y[0]) + np.outer(S_EVAL, g - y[-1])
        return predict
    return fit


def principal_stretched_method(ds: DemoSet, rule: str) -> Callable[[list[Demo]], Predictor]:
    """Eq. 13 (``rule="sadmp"``) or the nearest principal goal (``"nearest"``) blending the
    M principal trajectories themselves on normalised time, offset linearly to x0 and g (no
    DMP): the paper's blend without the DMP's response to a new start, goal and duration."""
    def fit(train: list[Demo]) -> Predictor:
        model = sadmp.StyleAdaptiveDMP(n_kernels=ds.n_kernels,
                                       final_velocity=ds.final_velocity).fit(train)
        Y = np.stack([on_s(t, x) for t, x in model.pdm_.principal_trajectories_])  # (M, S, D)

        def predict(x0: np.ndarray, g: np.ndarray, tau: float) -> np.ndarray:
            if rule == "sadmp":
                c = model.style_coefficients(g)  # (D, M)
            else:
                c = np.eye(Y.shape[0])[np.full(Y.shape[2], model.nearest_style(g))]
            y = np.einsum("dm,msd->sd", c, Y)
            return y + np.outer(1.0 - S_EVAL, x0 - y[0]) + np.outer(S_EVAL, g - y[-1])
        return predict
    return fit


def one_dmp_method(ds: DemoSet) -> Callable[[list[Demo]], Predictor]:
    """One DMP, its weights fitted on the forcing targets of all demonstrations at once."""
    def fit(train: list[Demo]) -> Predictor:
        system = sadmp.DMPSystem.create(train[0][1].shape[1], ds.n_kernels, sadmp.DEFAULT_K,
                                        None, sadmp.DEFAULT_ALPHA, 0.8, ds.final_velocity)
        fs, us, gds = [], [], []
        for t, x in train:
            f, u = system.forcing_target(t, x)
            fs.append(f)
            us.append(u)
            gds.append(np.gradient(x, t, axis=0)[-1])
        w = sadmp.least_squares(system.kernels, np.concatenate(us), np.concatenate(fs), 1e-8)
        gd = np.mean(gds, axis=0)

        def predict(x0: np.ndarray, g: np.ndarray, tau: float) -> np.ndarray:
            r = system.rollout(w, x0, g, tau, tau / 400,
                               goal_velocity=gd if ds.final_velocity else None)
            return on_s(r.t, r.x)
        return predict
    return fit


def promp_method(ds: DemoSet) -> Callable[[list[Demo]], Predictor]:
    """movement_primitives' ProMP conditioned on the start (s = 0) and the goal (s = 1)."""
    from movement_primitives.promp import ProMP

    def fit(train: list[Demo]) -> Predictor:
        d = train[0][1].shape[1]
        promp = ProMP(d, n_weights_per_dim=20)
        W = np.array([promp.weights(S_EVAL, on_s(t, x) / ds.scale) for t, x in train])
        cov = np.cov(W.T) + 1e-6 * np.eye(W.shape[1])
        promp.from_weight_distribution(W.mean(axis=0), cov)

        def predict(x0: np.ndarray, g: np.ndarray, tau: float) -> np.ndarray:
            cond = promp.condition_position(x0 / ds.scale, 1e-8 * np.eye(d), t=0.0, t_max=1.0)
            cond = cond.condition_position(g / ds.scale, 1e-8 * np.eye(d), t=1.0, t_max=1.0)
            return cond.mean_trajectory(S_EVAL) * ds.scale
        return predict
    return fit


def methods_for(ds: DemoSet, candidates: bool | Sequence[str]
                ) -> dict[str, Callable[[list[Demo]], Predictor]]:
    """Every compared method of a set, and all candidate rows (True) or the ones named."""
    out = {
        "sadmp": sadmp_method(ds, "sadmp"),
        "nearest": sadmp_method(ds, "nearest"),
        "stretched": stretched_method(ds),
        "one_dmp": one_dmp_method(ds),
        "promp": promp_method(ds),
        "generalizing": generalizing_method(ds),
    }
    if candidates:
        more = candidate_methods(ds)
        unknown = set([] if candidates is True else candidates) - set(more) - set(STRIKE_ONLY)
        if unknown:
            raise SystemExit(f"unknown rows {sorted(unknown)}; known: {sorted(more)}")
        out.update(more if candidates is True else {k: more[k] for k in candidates if k in more})
    return out


def candidate_methods(ds: DemoSet) -> dict[str, Callable[[list[Demo]], Predictor]]:
    """One row per candidate explanation, each one option away from the paper's method."""
    return {
        "c0_smoothed_derivatives": sadmp_method(ds, "sadmp", smoothing="auto"),
        "c1_scaled_metric": sadmp_method(ds, "scaled"),
        "c2_styles_3": sadmp_method(ds, "sadmp", n_styles=3),
        "c2_styles_auto": sadmp_method(ds, "sadmp", n_styles="auto"),
        "c3_no_crop": sadmp_method(ds, "sadmp", onset_fraction=0.0),
        "c3_no_crop_nearest": sadmp_method(ds, "nearest", onset_fraction=0.0),
        "c4_local_all_demos": sadmp_method(ds, "local"),
        "c5_sadmp_stretched": principal_stretched_method(ds, "sadmp"),
        "c5_nearest_stretched": principal_stretched_method(ds, "nearest"),
        **({row: rescaled_velocity_method(ds, row.split("_")[1]) for row in STRIKE_ONLY}
           if ds.final_velocity else {}),
        "generalizing_trajectory": generalizing_method(ds, local_space="trajectory"),
        "generalizing_weights": generalizing_method(ds, **WEIGHTS),
        # The DMP-weight blend's diagnostics (local_space="weights", as they were measured).
        "generalizing_unsmoothed": generalizing_method(ds, **{**WEIGHTS, "smoothing": None}),
        "generalizing_dmp_frame": generalizing_method(ds, local_frame="dmp", **WEIGHTS),
        "generalizing_select": generalizing_method(ds, local_average=False, **WEIGHTS),
        "generalizing_fine_h": generalizing_method(
            ds, local_bandwidths=FINE_BANDWIDTHS + sadmp.generalize.BANDWIDTHS, **WEIGHTS),
        **{f"h_{h:g}": generalizing_method(ds, local_bandwidths=(h,), local_average=False,
                                           **WEIGHTS) for h in sadmp.generalize.BANDWIDTHS},
    }


# -- splits, metrics, table ------------------------------------------------------------------
def folds(n: int, k: int, seed: int) -> list[np.ndarray]:
    """Held-out index sets: seeded k-fold, or leave-one-out when n < 2k."""
    if n < 2 * k:
        return [np.array([i]) for i in range(n)]
    return np.array_split(np.random.default_rng(seed).permutation(n), k)


def metrics(pred: np.ndarray, true: np.ndarray, scale: np.ndarray) -> dict[str, float]:
    """The four errors of one prediction (see the module docstring)."""
    p, q = pred / scale, true / scale
    sp = np.linalg.norm(np.gradient(p, S_EVAL, axis=0), axis=1)
    sq = np.linalg.norm(np.gradient(q, S_EVAL, axis=0), axis=1)
    return {"rmse": float(np.sqrt(np.mean((p - q) ** 2))),
            "end": float(np.linalg.norm(p[-1] - q[-1])),
            "peak_v": float(abs(sp.max() - sq.max()) / sq.max()),
            "peak_t": float(abs(S_EVAL[np.argmax(sp)] - S_EVAL[np.argmax(sq)]))}


def extrapolating(train: list[Demo], g: np.ndarray) -> bool:
    """Whether goal g lies outside the training goals' range in some DoF."""
    goals = np.array([x[-1] for _, x in train])
    return bool(np.any(g < goals.min(axis=0)) or np.any(g > goals.max(axis=0)))


def run_set(ds: DemoSet, k: int, seed: int, candidates: bool | Sequence[str]) -> dict:
    """Every method on every fold of one set: per-trial errors and their medians."""
    methods = methods_for(ds, candidates)
    trials: dict[str, list[dict]] = {m: [] for m in methods}
    for held in folds(len(ds.demos), k, seed):
        train = [d for i, d in enumerate(ds.demos) if i not in set(held.tolist())]
        for name, fit in methods.items():
            try:
                predict = fit(train)
            except sadmp.SADMPError as err:  # e.g. a fold whose styles cannot be filled
                print(f"  {ds.name}/{name}: fold skipped ({err})", file=sys.stderr)
                continue
            for i in held:
                t, x = ds.demos[int(i)]
                pred = predict(x[0], x[-1], float(t[-1] - t[0]))
                m = metrics(pred, on_s(t, x), ds.scale)
                m["extrapolating"] = extrapolating(train, x[-1])
                m["demo"] = int(i)
                trials[name].append(m)
    summary = {}
    for name, rows in trials.items():
        summary[name] = {key: float(np.median([r[key] for r in rows]))
                         for key in ("rmse", "end", "peak_v", "peak_t")} if rows else {}
        summary[name]["trials"] = len(rows)
        inside = [r["rmse"] for r in rows if not r["extrapolating"]]
        outside = [r["rmse"] for r in rows if r["extrapolating"]]
        summary[name]["rmse_inside"] = float(np.median(inside)) if inside else None
        summary[name]["rmse_outside"] = float(np.median(outside)) if outside else None
    return {"demos": len(ds.demos), "dofs": int(ds.demos[0][1].shape[1]), "note": ds.note,
            "methods": summary, "trials": {m: {r["demo"]: r["rmse"] for r in rows}
                                           for m, rows in trials.items()}}


def fmt(v: float | None, pct: bool = True) -> str:
    """A table cell."""
    return "-" if v is None else (f"{100 * v:.2f}" if pct else f"{v:.3f}")


def print_table(results: dict) -> None:
    """One Markdown table per set."""
    for name, res in results.items():
        print(f"\n{name}: {res['demos']} demonstrations, {res['dofs']} DoFs ({res['note']}); "
              "medians, errors in % of each DoF's range")
        print("| method | RMSE % | inside % | outside % | end % | peak speed % | peak time % |"
              " trials |")
        print("|---|---|---|---|---|---|---|---|")
        for m, s in res["methods"].items():
            if not s.get("trials"):
                print(f"| {m} | - | - | - | - | - | - | 0 |")
                continue
            print(f"| {m} | {fmt(s['rmse'])} | {fmt(s['rmse_inside'])} | "
                  f"{fmt(s['rmse_outside'])} | {fmt(s['end'])} | {fmt(s['peak_v'])} | "
                  f"{fmt(s['peak_t'])} | {s['trials']} |")


def print_trials(results: dict) -> None:
    """Per set, each held-out demonstration's RMSE [%] by every method (``--trials``)."""
    for name, res in results.items():
        rows = res["trials"]
        print(f"\n{name}: RMSE % of each held-out demonstration")
        print("| demo | " + " | ".join(rows) + " |")
        print("|---" * (len(rows) + 1) + "|")
        for i in sorted(next(iter(rows.values()))):
            print(f"| {i} | " + " | ".join(fmt(r.get(i)) for r in rows.values()) + " |")


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sets", help="comma-separated set names (default: all)")
    ap.add_argument("--folds", type=int, default=5, help="k of k-fold (default 5)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the fold permutation")
    ap.add_argument("--candidates", action="store_true", help="also the candidate rows")
    ap.add_argument("--rows", help="comma-separated candidate rows to add (not all)")
    ap.add_argument("--json", type=Path, help="write the results here")
    ap.add_argument("--trials", action="store_true", help="also each held-out demo's RMSE")
    args = ap.parse_args()
    names = None if args.sets is None else args.sets.split(",")
    t0 = time.perf_counter()
    extra = args.candidates or ([] if args.rows is None else args.rows.split(","))
    results = {ds.name: run_set(ds, args.folds, args.seed, extra) for ds in all_sets(names)}
    print_table(results)
    if args.trials:
        print_trials(results)
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    if args.json:
        args.json.write_text(json.dumps({"folds": args.folds, "seed": args.seed,
                                         "sets": results}, indent=1), encoding="utf-8")


if __name__ == "__main__":
    main()
