"""The compiled shooting of the return gives the Python Newton loop's bits (results and errors).

`pingpong.ball.shoot_events` runs `shoot`'s Newton loop on `events_residual` in one numba
kernel; `fast_requirement` uses it (and the one-ball rebound kernel) instead of the Python loop
below, which is the implementation they replaced, kept verbatim as the reference. Bit-equality
matters as for the flight kernels (tests/test_kernels.py): the closed loop amplifies a rounding
difference into another plan. It rests on numba's ``np.linalg.solve`` and ``np.dot`` calling
the LAPACK/BLAS routines numpy's ``solve`` and ``norm`` call (the same bits on this machine's
OpenBLAS builds: numpy's and scipy's), checked first on the Newton step alone.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable

import numpy as np
import pytest

from pingpong.ball import (
    NET_HEIGHT,
    BallParams,
    FlightEvents,
    ShootingError,
    ShootingOptions,
    events_residual,
    fly_to_events,
    paddle_rebound,
    shoot,
    shoot_events,
)
from pingpong.ball._shoot_kernel import CONVERGED, SINGULAR, newton_step_kernel
from pingpong.strike import (
    FastRequirement,
    ReturnShootingParams,
    StrikeError,
    StrikingParams,
    fast_requirement,
)
from pingpong.strike._contact import paddle_motion
from pingpong.strike._requirement import (
    _SPIN_UPDATE_STEP,
    _SPIN_UPDATES,
    _drag_free_guess,
    _target_xy,
)

NET_AIM = NET_HEIGHT + 0.02 + 0.25  # m, the aimed net-crossing height: + radius + clearance


def _reference_flights(p_WS: np.ndarray, w_out: np.ndarray, V: np.ndarray,
                       ball_params: BallParams, step: float, horizon: float,
                       newton_iterations: int) -> FlightEvents:
    n = V.shape[0]
    X0 = np.hstack([np.tile(p_WS, (n, 1)), V, np.tile(w_out, (n, 1))])
    return fly_to_events(X0, ball_params, step, horizon, newton_iterations)


def _reference_residuals(events: FlightEvents, target: np.ndarray, z_aim: float
                         ) -> np.ndarray:
    land = events.p_land
    return np.column_stack([land[:, 0] - target[0], land[:, 1] - target[1],
                            events.z_net - z_aim])


def _reference_fast_shoot(residuals: Callable[[np.ndarray], np.ndarray], v: np.ndarray,
                          params: StrikingParams, shooting: ReturnShootingParams, what: str,
                          max_step: float = math.inf) -> np.ndarray:
    options = ShootingOptions(fd_step=shooting.fd_step, max_iterations=shooting.max_iterations,
                              tolerance=0.5 * params.landing_tolerance, retries=4,
                              max_step=max_step)
    try:
        result = shoot(residuals, v, options)
    except ShootingError as err:
        raise StrikeError(f"shooting {what}: {err}") from err
    miss = float(np.max(np.abs(result.residual)))
    if not result.converged and miss > params.landing_tolerance:
        raise StrikeError(f"shooting missed the target {what} by {miss:.4f} m")
    return result.v


def _reference_requirement(p_WS: np.ndarray, v_in: np.ndarray, w_in: np.ndarray,
                           target_W: np.ndarray, ball_params: BallParams,
                           params: StrikingParams, v_out_guess: np.ndarray | None = None,
                           shooting: ReturnShootingParams | None = None) -> FastRequirement:
    """`fast_requirement` before the kernel: `shoot` on the batched flights' residual."""
    shooting = shooting or ReturnShootingParams()
    target = _target_xy(target_W)
    z_aim = NET_HEIGHT + ball_params.radius + params.net_clearance
    v = (_drag_free_guess(p_WS, target, z_aim, ball_params) if v_out_guess is None
         else np.array(v_out_guess, dtype=float))
    w_out = np.array(w_in, dtype=float)

    def flights(V: np.ndarray) -> FlightEvents:
        return _reference_flights(p_WS, w_out, V, ball_params, shooting.step, params.horizon,
                                  0)

    what = f"to {target} from p_WS={np.round(p_WS, 3)}"
    for outer in range(_SPIN_UPDATES + 1):
        v = _reference_fast_shoot(lambda V: _reference_residuals(flights(V), target, z_aim), v,
                                  params, shooting, what,
                                  math.inf if outer == 0 else _SPIN_UPDATE_STEP)
        n, v_P = paddle_motion(v_in, w_in, v, ball_params, params.face_rule, shooting.fd_step)
        w_new = paddle_rebound(v_in, w_in, n, v_P, ball_params)[1]
        if np.allclose(w_new, w_out, atol=0.5):
            break
        w_out = w_new
    events = flights(v[None])
    margin = float(_reference_residuals(events, target, z_aim)[0, 2] + params.net_clearance)
    if not margin >= params.min_net_margin:
        raise StrikeError(f"net_margin {margin:.4f} m is below min_net_margin "
                          f"{params.min_net_margin} m")
    v_command = v_P - np.asarray(params.paddle_velocity_bias, dtype=float)
    return FastRequirement(v, n, v_command, events.p_land[0], margin, v_P, w_new)


def _outcome(function: Callable, *args: object) -> tuple:
    """("ok", result) or ("error", type name, message) of function(*args)."""
    try:
        return ("ok", function(*args))
    except (ShootingError, StrikeError) as err:
        return ("error", type(err).__name__, str(err))


def _kind(outcome: tuple) -> str:
    """The case an outcome covers: converged, not converged, or its error."""
    if outcome[0] == "ok":
        return "converged" if getattr(outcome[1], "converged", True) else "not converged"
    for words, kind in (("no flight event", "no event"), ("singular Jacobian", "singular"),
                        ("missed the target", "missed"), ("net_margin", "margin")):
        if words in outcome[2]:
            return kind
    raise AssertionError(outcome)


def _reference_step(r: np.ndarray, h: float, max_step: float) -> np.ndarray | None:
    """shoot's Newton step from the residuals r (4, 3) (None: singular)."""
    J = ((r[1:] - r[0]) / h).T
    try:
        dv = -np.linalg.solve(J, r[0])
    except np.linalg.LinAlgError:
        return None
    step = float(np.linalg.norm(dv))
    if step > max_step:
        dv = dv * (max_step / step)
    return dv


def test_the_newton_step_gives_numpys_bits() -> None:
    """The kernel's 3x3 solve and step length (numba's LAPACK and BLAS calls) are numpy's."""
    rng = np.random.default_rng(0)
    singular = 0
    for i in range(5000):
        r0 = rng.standard_normal(3) * 10.0 ** rng.uniform(-4, 1)
        J = rng.standard_normal((3, 3)) * 10.0 ** rng.uniform(-2, 2, size=(3, 1))
        h, max_step = 1e-3, float(rng.choice([math.inf, 1.0, 0.3]))
        r = np.ascontiguousarray(np.vstack([r0, r0 + h * J.T]))
        if i % 500 == 0:
            r[3] = r[0]  # a zero column of J: singular
        status, dv = newton_step_kernel(r, h, max_step)
        want = _reference_step(r, h, max_step)
        if want is None:
            assert status == SINGULAR
            singular += 1
        else:
            assert status == CONVERGED
            np.testing.assert_array_equal(dv, want)
    assert singular == 10


def _random_shooting(rng: np.random.Generator) -> tuple:
    """Start, spin, guess, aim, flight step and options of a return shooting."""
    p = np.array([rng.uniform(-0.9, 0.9), rng.uniform(-2.0, -1.1), rng.uniform(0.1, 0.6)])
    w = rng.uniform(-150.0, 150.0, 3)
    v = np.array([rng.uniform(-2.0, 2.0), rng.uniform(2.0, 7.0), rng.uniform(0.5, 3.0)])
    if rng.random() < 0.1:
        v[1] = -v[1]  # away from the net: no net crossing
    aim = np.array([rng.uniform(-0.7, 0.7), rng.uniform(0.2, 1.3), NET_AIM])
    options = ShootingOptions(
        fd_step=1e-30 if rng.random() < 0.05 else 1e-3,  # 1e-30: a singular Jacobian
        max_iterations=int(rng.choice([1, 2, 3, 8])), tolerance=float(rng.choice([2.5e-3, 1e-6])),
        norm_ord=float(rng.choice([math.inf, 2.0])), retries=int(rng.choice([0, 4])),
        max_step=float(rng.choice([math.inf, 1.0, 0.3])))
    return p, w, v, aim, float(rng.choice([0.06, 0.03])), options


def test_shoot_events_gives_shoots_bits() -> None:
    """On random return shootings the kernel's v, residual, convergence and errors are shoot's."""
    rng = np.random.default_rng(1)
    params = BallParams()
    kinds = Counter()
    for _ in range(400):
        p, w, v, aim, step, options = _random_shooting(rng)
        want = _outcome(shoot, events_residual(p, w, aim, params, step, 3.0), v, options)
        got = _outcome(shoot_events, p, w, v, aim, params, step, 3.0, options)
        if want[0] == "ok":
            assert got[0] == "ok"
            np.testing.assert_array_equal(got[1].v, want[1].v)
            np.testing.assert_array_equal(got[1].residual, want[1].residual)
            assert (got[1].converged, got[1].iterations) == (want[1].converged,
                                                              want[1].iterations)
        else:
            assert got == want
        kinds[_kind(want)] += 1
    assert set(kinds) == {"converged", "not converged", "no event", "singular"}, kinds


def test_a_converged_iterate_ends_the_shooting_whatever_its_perturbations() -> None:
    """The iterate's residual under the tolerance returns it, though its perturbations miss.

    (Before, shoot halved the last step and flew again until the perturbations' residuals were
    finite: it moved off a converged iterate. The kernel no longer flies them then.)
    """
    calls = []

    def residuals(V: np.ndarray) -> np.ndarray:
        calls.append(V.copy())
        out = np.full((len(V), 3), np.nan)
        out[0] = 1e-9 * (V[0] - [1.0, 2.0, 3.0])  # (converged anywhere near)
        return out

    result = shoot(residuals, np.array([1.0, 2.0, 3.0]), ShootingOptions(tolerance=1e-6))
    assert result.converged and result.iterations == 1 and len(calls) == 1
    np.testing.assert_array_equal(result.v, [1.0, 2.0, 3.0])
    # The kernel from the converged velocity of real shootings: one iteration, the same v.
    rng = np.random.default_rng(2)
    restarted = 0
    for _ in range(200):
        p, w, v, aim, step, options = _random_shooting(rng)
        first = _outcome(shoot_events, p, w, v, aim, BallParams(), step, 3.0, options)
        if first[0] != "ok" or not first[1].converged:
            continue
        again = shoot_events(p, w, first[1].v, aim, BallParams(), step, 3.0, options)
        assert again.converged and again.iterations == 1
        np.testing.assert_array_equal(again.v, first[1].v)
        np.testing.assert_array_equal(again.residual, first[1].residual)
        restarted += 1
    assert restarted >= 20


def test_shoot_events_runs_shoot_for_what_it_does_not_compile() -> None:
    """Levenberg-Marquardt and a 1-norm: shoot_events returns (or raises) what shoot does."""
    p, w = np.array([0.3, -1.5, 0.4]), np.array([10.0, -50.0, 5.0])
    aim = np.array([0.0, 0.8, NET_AIM])
    for options in (ShootingOptions(solver="lm", max_iterations=50), ShootingOptions(norm_ord=1),
                    ShootingOptions(norm_ord=1, max_step=0.5)):
        for v in ([0.5, 4.0, 1.5], [0.0, 4.5, 1.5]):
            want = _outcome(shoot, events_residual(p, w, aim, BallParams(), 0.06, 3.0), v,
                            options)
            got = _outcome(shoot_events, p, w, v, aim, BallParams(), 0.06, 3.0, options)
            assert got[0] == want[0]
            if want[0] == "ok":
                np.testing.assert_array_equal(got[1].v, want[1].v)
                assert got[1].converged == want[1].converged
            else:
                assert got == want


def _random_requirement(rng: np.random.Generator) -> tuple:
    """Arguments of fast_requirement around the rally's strikes (some made to fail)."""
    p_WS = np.array([rng.uniform(-0.9, 0.9), rng.uniform(-2.0, -1.1), rng.uniform(0.1, 0.5)])
    v_in = np.array([rng.uniform(-1.5, 2.5), rng.uniform(-5.0, -1.5), rng.uniform(-2.5, 1.5)])
    w_in = rng.uniform(-60.0, 150.0, 3)
    target = [rng.uniform(-0.7, 0.7), rng.uniform(0.2, 1.3), 0.0]
    ball = BallParams(paddle_friction=0.0) if rng.random() < 0.15 else BallParams()
    striking = StrikingParams(face_rule=str(rng.choice(["along_normal", "mirror"])),
                              min_net_margin=0.3 if rng.random() < 0.05 else 0.05)
    guess = None
    if rng.random() < 0.8:
        guess = np.array([rng.uniform(-2.0, 2.0), rng.uniform(3.5, 6.5), rng.uniform(0.5, 3.0)])
    shooting = ReturnShootingParams(max_iterations=int(rng.choice([8, 8, 2, 1])),
                                    fd_step=1e-30 if rng.random() < 0.03 else 1e-3)
    return p_WS, v_in, w_in, target, ball, striking, guess, shooting


def test_fast_requirement_gives_the_python_loops_bits() -> None:
    """On random strikes the requirement (every field) or its StrikeError is the Python loop's."""
    rng = np.random.default_rng(2)
    kinds = Counter()
    for _ in range(300):
        args = _random_requirement(rng)
        want = _outcome(_reference_requirement, *args)
        got = _outcome(fast_requirement, *args)
        if want[0] == "ok":
            assert got[0] == "ok", got
            for field in ("v_out", "paddle_normal_W", "v_WP_W", "landing_W", "net_margin",
                          "v_WP_W_contact", "w_out"):
                np.testing.assert_array_equal(getattr(got[1], field), getattr(want[1], field))
        else:
            assert got == want
        kinds[_kind(want)] += 1
    assert kinds["converged"] > 100, kinds
    assert set(kinds) == {"converged", "no event", "singular", "missed", "margin"}, kinds


@pytest.mark.parametrize("v_out_guess", [None, np.array([0.2, 4.5, 1.5])])
def test_a_frozen_strike_is_unchanged(v_out_guess: np.ndarray | None) -> None:
    """A rally strike (recorded) gives the reference's requirement (drag-free or warm start)."""
    args = (np.array([0.314, -1.5, 0.434]), np.array([0.89, -3.89, 0.84]),
            np.array([186.0, 43.0, -3.0]), [0.0, 0.8, 0.0], BallParams(), StrikingParams(),
            v_out_guess)
    got, want = fast_requirement(*args), _reference_requirement(*args)
    np.testing.assert_array_equal(got.v_out, want.v_out)
    np.testing.assert_array_equal(got.v_WP_W, want.v_WP_W)
    np.testing.assert_array_equal(got.w_out, want.w_out)
