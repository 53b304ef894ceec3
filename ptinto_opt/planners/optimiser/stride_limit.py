"""The kinematic stride limit of PTinto's alternating-tripod gait on flat ground: the
largest steady stride Table I allows, one NLP solved with Ipopt and verified with the
closed-form inverse geometry (definition and method: docs/optimiser.md).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics
from ptinto_opt.robot.geometry import (
    PTINTO,
    RobotGeometry,
    admissible,
    angles_from_feet_local,
    feet_local,
    rest_angles,
)
from ptinto_opt.robot.model import RobotModel, default_model

N_LEGS = 6


@dataclass(frozen=True)
class StrideLimit:
    """The kinematic stride limit and where it is reached (local frame, SI units).

    Attributes:
        stride_m: the limit s [m] (verified at ``fine_step_m``).
        body_height_m: h, body centre above the foot centres [m].
        margin_rad: angle safety margin used on each side of Table I [rad].
        x_start_m: per leg, local x where stance starts (x_j + s) [m].
        x_end_m: per leg, local x where stance ends (x_j) [m].
        y_m: per leg, local y of the segment [m].
        angles_start_rad: per leg (A1, A2, A3) at x_start [rad].
        angles_end_rad: per leg (A1, A2, A3) at x_end [rad].
        angle_range_rad: per leg and angle, (min, max) over the segment [rad].
        leg_range_m: per leg, length of its admissible x-interval at (h, y_j) containing
            its segment [m]; equals ``stride_m`` for the legs that bind.
        binding_legs: 1-based legs whose admissible interval is the stride (1e-6 m).
        nlp_stride_m: the stride found by Ipopt on the sampled problem [m].
        samples: points per segment in the NLP.
        fine_step_m: spacing of the verification [m].
        solver: stats of the multi-start (statuses, objectives, iterations, time).
    """

    stride_m: float
    body_height_m: float
    margin_rad: float
    x_start_m: tuple[float, ...]
    x_end_m: tuple[float, ...]
    y_m: tuple[float, ...]
    angles_start_rad: tuple[tuple[float, float, float], ...]
    angles_end_rad: tuple[tuple[float, float, float], ...]
    angle_range_rad: tuple[tuple[tuple[float, float], ...], ...]
    leg_range_m: tuple[float, ...]
    binding_legs: tuple[int, ...]
    nlp_stride_m: float
    samples: int
    fine_step_m: float
    solver: Mapping[str, object] = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready dict, with degree copies of the angles."""
        d = asdict(self)
        d["solver"] = dict(self.solver)
        for key in ("angles_start_rad", "angles_end_rad", "angle_range_rad", "margin_rad"):
            d[key.replace("_rad", "_deg")] = np.degrees(np.asarray(d[key])).tolist()
        return d


# ------------------------------------------------------------------ numpy checks
def leg_angles_on_line(j: int, x: np.ndarray, y: float, h: float,
                       geo: RobotGeometry = PTINTO) -> np.ndarray:
    """Angles of leg ``j`` (0-based) with its foot at local (x, y, -h), shape (n, 3) [rad].

    Closed-form inverse geometry; NaN where unreachable.
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    feet = np.broadcast_to(feet_local(rest_angles(geo), geo), (x.size, N_LEGS, 3)).copy()
    feet[:, j, 0] = x
    feet[:, j, 1] = y
    feet[:, j, 2] = -h
    return angles_from_feet_local(feet, geo)[:, j, :]


def leg_ok_on_line(j: int, x: np.ndarray, y: float, h: float, geo: RobotGeometry = PTINTO,
                   margin: float = 0.0) -> np.ndarray:
    """Whether leg ``j``'s foot at local (x, y, -h) is admissible (Table I less ``margin``)."""
    return admissible(leg_angles_on_line(j, x, y, h, geo), geo, margin)


def leg_runs_on_line(j: int, y: float, h: float, geo: RobotGeometry = PTINTO,
                     margin: float = 0.0, step: float = 1e-3) -> list[tuple[float, float]]:
    """Admissible x-runs of leg ``j`` on the line (y, -h), ends found to ``step`` [m].

    Scans the leg's whole reach; each run is (first, last) admissible scan point.
    """
    reach = geo.femur + geo.tibia
    x0 = geo.v1_local[j, 0]
    xs = np.arange(x0 - reach, x0 + reach + step, step)
    ok = leg_ok_on_line(j, xs, y, h, geo, margin).astype(np.int8)
    d = np.diff(np.concatenate([[0], ok, [0]]))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1
    return [(float(xs[a]), float(xs[b])) for a, b in zip(starts, ends, strict=True)]


def _bisect(j: int, good: float, bad: float, y: float, h: float, geo: RobotGeometry,
            margin: float, tol: float = 1e-10) -> float:
    """The admissible end of [good, bad] where leg j's admissibility changes."""
    while abs(bad - good) > tol:
        mid = 0.5 * (good + bad)
        if leg_ok_on_line(j, np.array([mid]), y, h, geo, margin)[0]:
            good = mid
        else:
            bad = mid
    return good


def leg_interval(j: int, y: float, h: float, near: tuple[float, float],
                 geo: RobotGeometry = PTINTO, margin: float = 0.0,
                 step: float = 1e-3) -> tuple[float, float] | None:
    """Admissible x-interval of leg ``j`` on the line (y, -h) that best overlaps ``near``.

    Ends refined by bisection to 1e-10 m (both ends admissible). None if none exists.
    """
    runs = leg_runs_on_line(j, y, h, geo, margin, step)
    if not runs:
        return None
    a, b = near

    def overlap(r: tuple[float, float]) -> float:
        return min(b, r[1]) - max(a, r[0])

    lo, hi = max(runs, key=overlap)
    lo = _bisect(j, lo, lo - step, y, h, geo, margin)
    hi = _bisect(j, hi, hi + step, y, h, geo, margin)
    return lo, hi


def max_leg_range(j: int, h: float, geo: RobotGeometry = PTINTO, margin: float = 0.0,
                  y_step: float = 1e-3, x_step: float = 1e-3, y_span: float = 0.9,
                  y_centre: float | None = None) -> tuple[float, float]:
    """Brute force: the longest admissible x-run of leg ``j`` at height h over y.

    Scans y within ``y_span`` [m] of ``y_centre`` (default the rest foot's y) and x over the
    leg's reach, both on grids. Returns (length [m], its y [m]); the length is a grid
    length, short of the true one by at most about ``x_step`` (and the y-grid's loss).
    """
    if y_centre is None:
        y_centre = float(feet_local(rest_angles(geo), geo)[j, 1])
    ys = np.arange(y_centre - y_span, y_centre + y_span + y_step / 2, y_step)
    reach = geo.femur + geo.tibia
    x0 = geo.v1_local[j, 0]
    xs = np.arange(x0 - reach, x0 + reach + x_step, x_step)
    best, best_y = 0.0, float(y_centre)
    chunk = max(1, 200_000 // xs.size)
    for c in range(0, ys.size, chunk):
        yc = ys[c:c + chunk]
        feet = np.broadcast_to(feet_local(rest_angles(geo), geo),
                               (yc.size, xs.size, N_LEGS, 3)).copy()
        feet[..., j, 0] = xs[None, :]
        feet[..., j, 1] = yc[:, None]
        feet[..., j, 2] = -h
        a = angles_from_feet_local(feet, geo)[..., j, :]
        ok = admissible(a, geo, margin).astype(np.int8)
        d = np.diff(np.pad(ok, ((0, 0), (1, 1))), axis=1)
        for r in range(yc.size):
            starts = np.flatnonzero(d[r] == 1)
            if starts.size:
                length = float(((np.flatnonzero(d[r] == -1) - 1 - starts) * x_step).max())
                if length > best:
                    best, best_y = length, float(yc[r])
    return best, best_y


# ----------------------------------------------------------------------- the NLP
def _build_nlp(kin: SymbolicKinematics, samples: int, lo: np.ndarray, hi: np.ndarray):
    """The sampled NLP: w = [s, h, x(6), y(6), angles (6 legs x 3 x N, column-major)]."""
    n = samples
    s, h = ca.SX.sym("s"), ca.SX.sym("h")
    x, y = ca.SX.sym("x", N_LEGS), ca.SX.sym("y", N_LEGS)
    tau = ca.DM(np.linspace(0.0, 1.0, n)).T  # 1 x N, 0 at stance start
    angles, g = [], []
    for j in range(N_LEGS):
        a = ca.SX.sym(f"a{j}", 3, n)
        feet = kin.leg_foot_local(j).map(n)(a)
        target = ca.vertcat(x[j] + s * (1 - tau), y[j] * ca.DM.ones(1, n), -h * ca.DM.ones(1, n))
        g.append(ca.vec(feet - target))
        angles.append(ca.vec(a))
    w = ca.vertcat(s, h, x, y, *angles)
    nlp = {"x": w, "f": -s, "g": ca.vertcat(*g)}
    opts = {"print_time": False,
            "ipopt": {"print_level": 0, "sb": "yes", "tol": 1e-10, "acceptable_tol": 1e-8,
                      "constr_viol_tol": 1e-10, "max_iter": 500}}
    solver = ca.nlpsol("stride_limit", "ipopt", nlp, opts)
    a_lo = np.tile(lo, N_LEGS * n)
    a_hi = np.tile(hi, N_LEGS * n)
    lbw = np.concatenate([[0.0, 0.0], np.full(12, -np.inf), a_lo])
    ubw = np.concatenate([[10.0, 10.0], np.full(12, np.inf), a_hi])
    return solver, lbw, ubw, int(g[0].numel()) * N_LEGS


def _initial_guess(geo: RobotGeometry, samples: int, h0: float, s0: float, dy: float,
                   lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A start: each foot's segment centred on its rest x, y moved outward by dy."""
    rest = feet_local(rest_angles(geo), geo)
    outward = np.sign(rest[:, 1])
    x = rest[:, 0] - s0 / 2
    y = rest[:, 1] + outward * dy
    tau = np.linspace(0.0, 1.0, samples)
    angles = []
    for j in range(N_LEGS):
        a = np.array([leg_angles_on_line(j, np.array([x[j] + s0 * (1 - t)]), y[j], h0, geo)[0]
                      for t in tau])
        a = np.where(np.isnan(a), np.asarray(geo.rest_angles), a)
        angles.append(np.clip(a, lo, hi).reshape(-1))  # (N, 3) row-major = vec of 3 x N
    return np.concatenate([[s0, h0], x, y, *angles])


def kinematic_stride_limit(geo: RobotGeometry = PTINTO, samples: int = 21,
                           margin: float = 0.0, fine_step: float = 1e-3,
                           starts: tuple[tuple[float, float], ...] | None = None,
                           robot: RobotModel | None = None) -> StrideLimit:
    """The kinematic stride limit (see the module docstring for the definition).

    Args:
        geo: the robot geometry (the model is built from it unless ``robot`` is given).
        samples: points per leg segment in the NLP.
        margin: angle safety margin on each side of Table I [rad].
        fine_step: spacing of the closed-form verification [m].
        starts: NLP starts as (h0 [m], dy [m], lateral offset outward of the rest foot);
            default a few heights around the rest height.
        robot: the model to take the kinematics from.
    """
    if robot is None:
        robot = default_model() if geo == PTINTO else RobotModel(urdf_path=None, geo=geo)
    kin = SymbolicKinematics(robot)
    lo = np.asarray(geo.angle_min) + margin
    hi = np.asarray(geo.angle_max) - margin
    if np.any(lo > hi):
        raise ValueError(f"margin {margin} rad leaves no admissible angle")
    solver, lbw, ubw, ng = _build_nlp(kin, samples, lo, hi)
    if starts is None:
        h_rest = geo.body_height
        starts = tuple((h_rest + dh, dy) for dh in (-0.1, 0.0, 0.1) for dy in (0.0, -0.15))

    t0 = time.perf_counter()
    runs = []
    for h0, dy in starts:
        w0 = _initial_guess(geo, samples, h0, 0.2, dy, lo, hi)
        sol = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=np.zeros(ng), ubg=np.zeros(ng))
        st = solver.stats()
        w = np.array(sol["x"]).ravel()
        viol = float(np.abs(np.array(sol["g"])).max())
        runs.append({"h0": h0, "dy": dy, "status": st["return_status"],
                     "success": bool(st["success"]), "iterations": int(st["iter_count"]),
                     "stride": float(w[0]), "height": float(w[1]), "max_residual": viol,
                     "w": w})
    wall = time.perf_counter() - t0
    good = [r for r in runs if r["success"] and r["max_residual"] < 1e-6]
    if not good:
        raise RuntimeError(f"no start converged: {[r['status'] for r in runs]}")
    best = max(good, key=lambda r: r["stride"])
    w = best["w"]
    s_nlp, h = float(w[0]), float(w[1])
    x, y = w[2:8], w[8:14]

    # Verification with the closed form: each leg's admissible run used, then shrink.
    intervals = []
    for j in range(N_LEGS):
        iv = leg_interval(j, float(y[j]), h, (float(x[j]), float(x[j] + s_nlp)), geo, margin,
                          fine_step)
        if iv is None:
            raise RuntimeError(f"leg {j + 1}: no admissible point on its line")
        intervals.append(iv)
    ranges = np.array([b - a for a, b in intervals])
    s = float(min(s_nlp, ranges.min()))
    x_end = np.empty(N_LEGS)
    for j, (a, b) in enumerate(intervals):
        centre = x[j] + s_nlp / 2
        x_end[j] = float(np.clip(centre - s / 2, a, b - s))

    angles_start, angles_end, angle_range = [], [], []
    for j in range(N_LEGS):
        n = int(np.ceil(s / fine_step)) + 1
        xs = x_end[j] + np.linspace(0.0, s, n)
        if not leg_ok_on_line(j, xs, float(y[j]), h, geo, margin).all():
            raise RuntimeError(f"leg {j + 1}: verification failed after shrinking")
        a = leg_angles_on_line(j, xs, float(y[j]), h, geo)
        angles_end.append(tuple(float(v) for v in a[0]))
        angles_start.append(tuple(float(v) for v in a[-1]))
        angle_range.append(tuple((float(a[:, k].min()), float(a[:, k].max())) for k in range(3)))

    stats = {
        "solver": "ipopt",
        "starts": [{k: v for k, v in r.items() if k != "w"} for r in runs],
        "best_start": runs.index(best),
        "wall_time_s": wall,
        "shrunk_by_m": s_nlp - s,
    }
    return StrideLimit(
        stride_m=s,
        body_height_m=h,
        margin_rad=float(margin),
        x_start_m=tuple(float(v + s) for v in x_end),
        x_end_m=tuple(float(v) for v in x_end),
        y_m=tuple(float(v) for v in y),
        angles_start_rad=tuple(angles_start),
        angles_end_rad=tuple(angles_end),
        angle_range_rad=tuple(angle_range),
        leg_range_m=tuple(float(v) for v in ranges),
        binding_legs=tuple(j + 1 for j in range(N_LEGS) if ranges[j] - s < 1e-6),
        nlp_stride_m=s_nlp,
        samples=samples,
        fine_step_m=fine_step,
        solver=stats,
    )
