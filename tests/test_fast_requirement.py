"""The compiled spin update of `fast_requirement` gives the Python loop's bits (results, errors).

`fast_requirement` runs each spin update's face solve, rebound and convergence test in one
numba kernel (`pingpong.strike._contact.spin_update_kernel`, on the scalar rebound of
`face_kernel`, `along_kernel` and `mirror_kernel`), and the shootings and spin updates
together in one more (`pingpong.strike._requirement_kernel.requirement_kernel`). The reference
below is the implementation they replaced, kept verbatim: `_reference_requirement` with its
`paddle_motion` glue and the array-based Gauss-Newton kernels. Bit-equality matters as for
the flight kernels (tests/test_kernels.py): the closed loop amplifies a rounding difference
into another plan.
The racket law's norm and dots run BLAS ddot in both (numpy's and numba's OpenBLAS builds).
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from collections.abc import Callable

import numba
import numpy as np

from pingpong.ball import (
    NET_HEIGHT,
    BallParams,
    FlightEvents,
    ShootingError,
    ShootingOptions,
    fly_to_events,
    rebound_kernel,
    shoot_events,
)
from pingpong.strike import (
    FastRequirement,
    ReturnShootingParams,
    StrikeError,
    StrikingParams,
    fast_requirement,
)
from pingpong.strike._contact import (
    _MAX_FACE_TURN,
    COS_MAX_FACE_TURN,
    FACE_RULES,
    along_kernel,
    mirror_kernel,
    paddle_motion,
    racket_law,
)
from pingpong.strike._requirement import (
    _SPIN_UPDATE_STEP,
    _SPIN_UPDATES,
    _compiled_loop,
    _drag_free_guess,
    _return_flights,
    _spin_loop,
    _target_xy,
)

# Recorded calls of the rally scenario (5 balls): p_WS, v_in, w_in, v_out_guess; target
# (0, 0.8), default ball, striking and shooting parameters.
RECORDED = [
    ([0.28589197873439365, -1.4499999718126682, 0.38328298188102566],
     [0.3369230278075867, -2.7907640285005066, 0.03851655747310789],
     [44.25920441856629, 5.34331996857167, 0.0],
     None),
    ([0.552276821390861, -1.7999999899544556, 0.4019815497842239],
     [0.8032198268143571, -3.3372033206261262, 0.2984675305463671],
     [96.52694522428969, 41.01941999912353, 5.931282706322086],
     [-1.1024406927416335, 5.382178637442572, 1.5715604540311672]),
    ([0.7260519704418912, -1.149999886285813, 0.4180543788271812],
     [1.085421946340434, -1.8925059767904642, -1.2992257130337372],
     [45.36631014667092, 23.541348146965603, 6.670458715559266],
     [-0.7697767209505451, 5.161968730068327, 1.0106076939983528]),
    ([0.7199697359998253, -1.1499999765115172, 0.4488121608007081],
     [1.1764946356271566, -1.9564729250841397, -0.9598103723577762],
     [10.172998999362576, 25.137253164553144, 9.652332762300926],
     [-1.9177348136148686, 5.255791362912335, 1.0818330106267497]),
    ([0.710725737462065, -1.2999999639336588, 0.3877965105735762],
     [0.9564660581552688, -2.031356941550433, -1.4808391097996687],
     [16.709266186171185, 11.633754340858275, -6.4013837300392975],
     [-1.8457465505540103, 5.302360468383155, 1.3623719627247444]),
    ([0.17188371635243266, -1.249999909728403, 0.39601668339893925],
     [-0.20544967765256988, -3.027924731820898, -0.3863579751759016],
     [83.3069521664747, -3.0467440527333953, -10.767134495292309],
     [-0.3768282755642833, 4.7560274420649025, 1.3734247853599544]),
    ([0.09678754976830287, -1.3999995375494392, 0.3364910118048778],
     [-0.3955054059249914, -2.8345356963549353, -1.365048619432667],
     [106.00995373539732, -13.030302912315342, -20.389818711217096],
     [-0.2131493440228524, 4.889187343721875, 1.620003709364215]),
    ([-0.5919381876099209, -1.1499996826580217, 0.19662838741553793],
     [-0.20654425221605438, -1.886628468662967, -1.841496030663459],
     [70.50075103025534, -10.74350096978899, -26.54823961862069],
     [1.4138196485478123, 4.316324312042783, 2.134837292423752]),
    ([-0.6448756671486902, -1.0999996931664113, 0.22914123939951425],
     [-0.3186281652228207, -1.8647022199756904, -1.6976806412548802],
     [70.721456717873, -8.827751142246612, -36.58080106747211],
     [1.2412203680895353, 4.316656420925092, 2.3681201675295]),
    ([-0.6499135196552782, -1.199999652884216, 0.1207056115942892],
     [-0.29735249561536836, -1.7703866606570065, -2.2378079027359816],
     [67.05685446936734, -9.069330463506482, -33.73695064029232],
     [1.2403664860023966, 4.310977505339622, 2.3732126491757737]),
    ([-0.2732240695300711, -1.3999999983036817, 0.39733056010832146],
     [-0.8742897475280684, -2.906799652092079, 0.7909328160725081],
     [93.84208860768462, -37.42224061467853, 8.267514829744554],
     [0.6616838892123911, 4.711539915518221, 1.3621138381534719]),
    ([-0.36239630323600536, -1.699999913182519, 0.40812351338252184],
     [-0.7719028577018462, -2.76875355367578, -0.598974444976705],
     [97.9367567413298, -28.353115273204818, 7.357174975700334],
     [0.8645492745381224, 5.36856284604391, 1.491855204111895]),
]
TARGET = [0.0, 0.8, 0.0]


@numba.njit(cache=True, nogil=True)
def _ref_rebound_velocity(v_in, w_in, n, v_P, ball):
    return rebound_kernel(v_in, w_in, n, v_P, ball[0], ball[1], ball[2])[0]


@numba.njit("float64[::1](float64[::1], float64[::1], float64[::1], float64[::1], float64[::1], "
            "UniTuple(float64, 3), float64)", cache=True, nogil=True)
def _ref_mirror_kernel(v_in, w_in, n, v_out, v_P, ball, h):
    Jp = np.empty((3, 3))
    for _ in range(6):
        f0 = _ref_rebound_velocity(v_in, w_in, n, v_P, ball) - v_out
        if np.max(np.abs(f0)) < 1e-4:
            break
        for k in range(3):
            dv = v_P.copy()
            dv[k] += h
            Jp[:, k] = (_ref_rebound_velocity(v_in, w_in, n, dv, ball) - v_out - f0) / h
        v_P = v_P - np.linalg.lstsq(Jp, f0)[0]  # (SVD: never singular)
    return v_P


@numba.njit(cache=True, nogil=True)
def _ref_along_residual(x, v_in, w_in, v_out, ball):
    n = x[:3] / math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
    f = np.empty(4)
    f[:3] = _ref_rebound_velocity(v_in, w_in, n, x[3] * n, ball) - v_out
    f[3] = x[0] ** 2 + x[1] ** 2 + x[2] ** 2 - 1.0
    return f


@numba.njit("Tuple((boolean, float64[::1], float64[::1]))(float64[::1], float64[::1], "
            "float64[::1], float64[::1], float64, UniTuple(float64, 3), float64, float64)",
            cache=True, nogil=True)
def _ref_along_kernel(v_in, w_in, v_out, n0, s0, ball, h, cos_max):
    x = np.array([n0[0], n0[1], n0[2], s0])
    J = np.empty((4, 4))
    for _ in range(12):
        f0 = _ref_along_residual(x, v_in, w_in, v_out, ball)
        if np.max(np.abs(f0)) < 1e-5:
            n = x[:3] / math.sqrt(x[0] ** 2 + x[1] ** 2 + x[2] ** 2)
            return n[0] * n0[0] + n[1] * n0[1] + n[2] * n0[2] >= cos_max, n, x[3] * n
        for k in range(4):
            xk = x.copy()
            xk[k] += h
            J[:, k] = (_ref_along_residual(xk, v_in, w_in, v_out, ball) - f0) / h
        x = x - np.linalg.lstsq(J, f0)[0]
    return False, n0, s0 * n0


def _ref_ball(ball_params):
    return (float(ball_params.paddle_restitution), float(ball_params.paddle_friction),
            float(ball_params.radius))


def _ref_vec(a):
    return np.array(a, dtype=float, order="C").reshape(3)


def _mirror_velocity_by(kernel):
    """The mirror face's paddle-velocity solve on ``kernel`` (old or new), numpy arguments."""
    def solve(v_in, w_in, n, v_out, v_P, ball_params, h):
        return kernel(_ref_vec(v_in), _ref_vec(w_in), _ref_vec(n), _ref_vec(v_out),
                      _ref_vec(v_P), _ref_ball(ball_params), float(h))
    return solve


def _along_normal_by(kernel, cos_max):
    """The along-normal face solve on ``kernel`` (old or new): (n, v_P) or None."""
    def solve(v_in, w_in, v_out, n0, s0, ball_params, h):
        found, n, v_P = kernel(_ref_vec(v_in), _ref_vec(w_in), _ref_vec(v_out), _ref_vec(n0),
                               float(s0), _ref_ball(ball_params), float(h), cos_max)
        return (n, v_P) if found else None
    return solve


_ref_mirror_velocity = _mirror_velocity_by(_ref_mirror_kernel)
_ref_along_normal = _along_normal_by(_ref_along_kernel, math.cos(_MAX_FACE_TURN))
_mirror_velocity = _mirror_velocity_by(mirror_kernel)
_along_normal = _along_normal_by(along_kernel, COS_MAX_FACE_TURN)


def _ref_paddle_motion(v_in, w_in, v_out, ball_params, rule, h=1e-4):
    if rule not in FACE_RULES:
        raise ValueError(f"striking.face_rule: must be one of {FACE_RULES}, got {rule!r}")
    n, speed = racket_law(v_in, v_out, ball_params.paddle_restitution)
    if ball_params.paddle_friction <= 0.0:
        return n, speed * n
    if rule == "along_normal":
        found = _ref_along_normal(v_in, w_in, v_out, n, speed, ball_params, h)
        if found is not None:
            return found
    return n, _ref_mirror_velocity(v_in, w_in, n, v_out, speed * n, ball_params, h)


def _ref_fast_shoot(p_WS, w_out, v, aim, ball_params, params, shooting, max_step):
    options = ShootingOptions(fd_step=shooting.fd_step, max_iterations=shooting.max_iterations,
                              tolerance=0.5 * params.landing_tolerance, retries=4,
                              max_step=max_step)
    what = f"to {aim[:2]} from p_WS={np.round(p_WS, 3)}"
    try:
        result = shoot_events(p_WS, w_out, v, aim, ball_params, shooting.step, params.horizon,
                              options)
    except ShootingError as err:
        raise StrikeError(f"shooting {what}: {err}") from err
    miss = float(np.max(np.abs(result.residual)))
    if not result.converged and miss > params.landing_tolerance:
        raise StrikeError(f"shooting missed the target {what} by {miss:.4f} m")
    return result.v


def _ref_vec3(a):
    return np.ascontiguousarray(a, dtype=float).reshape(3)


def _ref_spin_settled(w_new, w_out):
    return all((abs(a - b) <= 0.5 + 1e-5 * abs(b) and math.isfinite(b)) or a == b
               for a, b in zip(w_new.tolist(), w_out.tolist(), strict=True))


def _ref_flights(p_WS, w_out, V, ball_params, step, horizon, newton_iterations) -> FlightEvents:
    X0 = np.empty((V.shape[0], 9))
    X0[:, :3], X0[:, 3:6], X0[:, 6:] = p_WS, V, w_out
    return fly_to_events(X0, ball_params, step, horizon, newton_iterations)


def _reference_requirement(p_WS, v_in, w_in, target_W, ball_params, params, v_out_guess=None,
                           shooting=None) -> FastRequirement:
    """`fast_requirement` before the spin-update kernel (verbatim)."""
    shooting = shooting or ReturnShootingParams()
    target = _target_xy(target_W)
    z_aim = NET_HEIGHT + ball_params.radius + params.net_clearance
    aim = np.array([target[0], target[1], z_aim])
    v = (_drag_free_guess(p_WS, target, z_aim, ball_params) if v_out_guess is None
         else np.array(v_out_guess, dtype=float))
    w_out = np.array(w_in, dtype=float)
    rebound = (_ref_vec3(v_in), _ref_vec3(w_in), float(ball_params.paddle_restitution),
               float(ball_params.paddle_friction), float(ball_params.radius))
    for outer in range(_SPIN_UPDATES + 1):
        v = _ref_fast_shoot(p_WS, w_out, v, aim, ball_params, params, shooting,
                            math.inf if outer == 0 else _SPIN_UPDATE_STEP)
        n, v_P = _ref_paddle_motion(v_in, w_in, v, ball_params, params.face_rule,
                                    shooting.fd_step)
        w_new = rebound_kernel(rebound[0], rebound[1], _ref_vec3(n), _ref_vec3(v_P),
                               *rebound[2:])[1]
        if _ref_spin_settled(w_new, w_out):
            break
        w_out = w_new
    events = _ref_flights(p_WS, w_out, v[None], ball_params, shooting.step, params.horizon, 0)
    margin = float((events.z_net[0] - z_aim) + params.net_clearance)
    if not margin >= params.min_net_margin:
        raise StrikeError(f"net_margin {margin:.4f} m is below min_net_margin "
                          f"{params.min_net_margin} m")
    v_command = v_P - np.asarray(params.paddle_velocity_bias, dtype=float)
    return FastRequirement(v, n, v_command, events.p_land[0], margin, v_P, w_new)


def _bits(function: Callable, *args: object) -> tuple:
    """("ok", each output's bytes) or ("error", type name, message) of function(*args)."""
    try:
        out = function(*args)
    except (ShootingError, StrikeError, ValueError) as err:
        return ("error", type(err).__name__, str(err))
    if out is None or isinstance(out, np.ndarray):
        return ("ok", None if out is None else out.tobytes())
    if dataclasses.is_dataclass(out):
        out = [getattr(out, f.name) for f in dataclasses.fields(out)]
    return ("ok", *(np.asarray(x).tobytes() for x in out))


def test_recorded_rally_calls_give_the_reference_bits() -> None:
    """On recorded calls (and each without its warm start) the results are the reference's."""
    args = (BallParams(), StrikingParams())
    for p_WS, v_in, w_in, guess in RECORDED:
        for g in (guess, None):
            call = (np.array(p_WS), np.array(v_in), np.array(w_in), TARGET, *args,
                    None if g is None else np.array(g), ReturnShootingParams())
            want = _bits(_reference_requirement, *call)
            assert want[0] == "ok"
            assert _bits(fast_requirement, *call) == want


def test_the_compiled_loop_gives_the_python_loops_bits() -> None:
    """The shootings and spin updates in one kernel call (`requirement_kernel`) are those of
    the Python loop, on every recorded call it takes (all of them: none falls back)."""
    ball, params, shooting = BallParams(), StrikingParams(), ReturnShootingParams()
    flown = 0
    for p_WS, v_in, w_in, guess in RECORDED:
        target = _target_xy(TARGET)
        z_aim = NET_HEIGHT + ball.radius + params.net_clearance
        aim = np.array([target[0], target[1], z_aim])
        v = (_drag_free_guess(np.array(p_WS), target, z_aim, ball) if guess is None
             else np.array(guess))
        call = (np.array(p_WS), np.array(v_in), np.array(w_in), v, aim, ball, params, shooting)
        compiled = _compiled_loop(*call)
        assert compiled is not None
        got, landing = compiled
        want = _spin_loop(*call)
        assert [a.tobytes() for a in got] == [np.asarray(b, float).tobytes() for b in want]
        # Where the kernel flew the margin's flight, it is the flight fast_requirement flies.
        flight = _return_flights(call[0], got[4], got[0][None], ball, shooting.step,
                                 params.horizon, 0)
        if np.isfinite(landing).all():
            assert landing[:3].tobytes() == flight.p_land[0].tobytes()
            assert landing[3] == flight.z_net[0]
            flown += 1
    assert flown > len(RECORDED) // 2


def _random_call(rng: np.random.Generator) -> tuple:
    """fast_requirement's arguments near a recorded call (a third far from it)."""
    p_WS, v_in, w_in, guess = RECORDED[rng.integers(len(RECORDED))]
    wild = rng.random() < 0.3
    scale = 1.0 if wild else 0.2
    ball, params = BallParams(), StrikingParams()
    u = rng.random()
    if u < 0.1:
        ball = dataclasses.replace(ball, paddle_friction=0.0)
    elif u < 0.25:
        ball = dataclasses.replace(ball, paddle_friction=float(rng.uniform(0.0, 1.5)))
    if rng.random() < 0.2:
        params = dataclasses.replace(params, face_rule="mirror")
    if rng.random() < 0.1:
        params = dataclasses.replace(params, min_net_margin=float(rng.uniform(0.0, 0.4)))
    if rng.random() < 0.02:
        params = dataclasses.replace(params, face_rule="bogus")
    target = ([rng.uniform(-0.8, 0.8), rng.uniform(-0.2, 1.5), 0.0] if wild
              else [rng.uniform(-0.5, 0.5), rng.uniform(0.3, 1.2), 0.0])
    guess = [0.0, 5.0, 1.5] if guess is None else guess
    return (np.array(p_WS) + rng.normal(0.0, 0.2 * scale, 3),
            np.array(v_in) + rng.normal(0.0, scale, 3),
            np.array(w_in) + rng.normal(0.0, 100.0, 3) * rng.choice([0.1, 1.0, 3.0]),
            target, ball, params,
            None if rng.random() < 0.3 else np.array(guess) + rng.normal(0.0, 0.5 * scale, 3),
            ReturnShootingParams(fd_step=float(rng.choice([1e-3, 1e-4]))))


def test_random_calls_give_the_reference_bits_and_errors() -> None:
    """Perturbed calls: the same bits, or the same error type and message."""
    rng = np.random.default_rng(3)
    kinds = Counter()
    for _ in range(400):
        call = _random_call(rng)
        want = _bits(_reference_requirement, *call)
        assert _bits(fast_requirement, *call) == want, call
        kinds[want[0] if want[0] == "ok" else want[2].split()[0]] += 1
    assert kinds["ok"] >= 150, kinds
    assert kinds["shooting"] >= 20 and kinds["net_margin"] >= 5, kinds
    assert kinds["striking.face_rule:"] >= 1 and kinds["target_W"] >= 1, kinds


def test_face_solves_give_the_reference_bits() -> None:
    """paddle_motion and the along / mirror solves on random returns: the reference's bits."""
    rng = np.random.default_rng(8)
    found = Counter()
    for k in range(2000):
        v_in = np.array([rng.normal(0.0, 0.5), rng.uniform(-7.0, -3.0), rng.normal(0.0, 1.0)])
        w_in = rng.normal(0.0, 300.0 if k % 4 == 0 else 100.0, 3)
        v_out = np.array([rng.normal(0.0, 0.7), rng.uniform(4.0, 8.0), rng.uniform(0.5, 2.5)])
        ball = (BallParams() if k % 5 else
                dataclasses.replace(BallParams(), paddle_friction=float(rng.uniform(0.0, 2.0))))
        h = float(rng.choice([1e-4, 1e-3]))
        for rule in ("mirror", "along_normal", "bogus"):
            assert (_bits(paddle_motion, v_in, w_in, v_out, ball, rule, h)
                    == _bits(_ref_paddle_motion, v_in, w_in, v_out, ball, rule, h))
        n0, s0 = racket_law(v_in, v_out, ball.paddle_restitution)
        args = (v_in, w_in, n0, v_out, s0 * n0, ball, h)
        assert _bits(_mirror_velocity, *args) == _bits(_ref_mirror_velocity, *args)
        args = (v_in, w_in, v_out, n0, s0, ball, h)
        want = _bits(_ref_along_normal, *args)
        assert _bits(_along_normal, *args) == want
        found[len(want) > 2] += 1
    assert found[True] >= 1900 and found[False] >= 1  # (the turn bound, or no convergence)
