"""Passability: a proven bound on how high a wall PTinto can step onto (docs/passability.md).

When a foot first reaches a band of block rows, every other foot is still before it and a
support of invariant 5 stands there, now or one state earlier. :func:`span_bound` bounds
how far a foot can then be above supported feet, over every body orientation and leg
configuration (a branch and bound on the sphere of world-up directions with Lipschitz
slack: a guaranteed upper bound); :func:`impassable_ahead` finds the first band between
the robot and its goal that no admissible motion (PTINTO.md section 5) can step onto.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ptinto_opt.robot.geometry import DEG_STEP, PTINTO, STEP, TRIPODS, RobotGeometry
from ptinto_opt.terrain.ground import BLOCK, Terrain

# The invariants' tolerances the proof absorbs (PTINTO.md section 5, ptinto_opt.verify.checker):
# Floor 0.1 mm for the raised and each supported foot, direct geometry 0.1 mm for each, and
# B orthonormal to 1e-6 and angles to 1e-9 deg (a few micrometres at 2 m): 0.5 mm in all.
SLACK = 5e-4  # [m]
MOVE_TOL = 1e-6  # [m] and [rad], invariant 6
GAP = 1e-3  # [m] the branch and bound stops when its bound is within this of a value attained
SPREAD_QUANTUM = 1e-3  # [m] spreads are rounded up to whole mm before the (cached) bound
_MAX_CELLS = 2_000_000  # cells per level; beyond it the (still sound) bound is returned


def _sinusoid_max(p: np.ndarray, q: np.ndarray, x0: float, x1: float) -> np.ndarray:
    """max of p sin x + q cos x over x in [x0, x1] (x1 - x0 < 2 pi), elementwise."""
    ends = np.maximum(p * math.sin(x0) + q * math.cos(x0), p * math.sin(x1) + q * math.cos(x1))
    # The unconstrained maximum hypot(p, q) is at x = atan2(p, q) (mod 2 pi).
    inside = np.mod(np.arctan2(p, q) - x0, 2 * np.pi) <= x1 - x0
    return np.where(inside, np.hypot(p, q), ends)


def _planar_support(a: np.ndarray, b: np.ndarray, geo: RobotGeometry) -> np.ndarray:
    """max of a u + b w over the leg plane's foot positions (u, w) relative to V1, A2 and A3
    in Table I (u = L1 sin A2 + L2 sin(A3 - A2), w = L1 cos A2 - L2 cos(A3 - A2)).

    In (A2, A3 - A2) the objective is a sum of one sinusoid of each, so its gradient
    vanishes only where both links are parallel to (a, b), and so to each other: the knee
    straight or folded (A3 = 180 or 0 deg), outside Table I. So the maximum is on an edge,
    where the objective is one sinusoid of the free angle: exact, no sampling.
    """
    if not 0.0 < geo.angle_min[2] <= geo.angle_max[2] < math.pi:
        raise ValueError("a knee that straightens or folds (A3 = 180 or 0 deg) is not covered")
    l1, l2 = geo.femur, geo.tibia
    a2lo, a3lo = geo.angle_min[1], geo.angle_min[2]
    a2hi, a3hi = geo.angle_max[1], geo.angle_max[2]
    best = np.full(np.shape(a), -np.inf)
    for al in (a2lo, a2hi):  # A2 fixed, A3 free
        fixed = l1 * (a * math.sin(al) + b * math.cos(al))
        best = np.maximum(best, fixed + _sinusoid_max(
            l2 * (a * math.cos(al) - b * math.sin(al)),
            l2 * (-a * math.sin(al) - b * math.cos(al)), a3lo, a3hi))
    for ga in (a3lo, a3hi):  # A3 fixed, A2 free
        best = np.maximum(best, _sinusoid_max(
            l1 * a - l2 * (a * math.cos(ga) + b * math.sin(ga)),
            l1 * b + l2 * (a * math.sin(ga) - b * math.cos(ga)), a2lo, a2hi))
    return best


def _highest(n: np.ndarray, geo: RobotGeometry) -> np.ndarray:
    """max of n . p over each leg's workspace W_j (p its local foot centre), (N, 6)."""
    az = np.asarray(geo.edge_azimuths)
    lim = np.array([geo.angle_min[0], geo.angle_max[0]])
    v1 = geo.v1_local
    out = np.empty((len(n), 6))
    for j in range(6):
        psi0, psi1 = np.sort(az[j] + geo.a1_sign[j] * lim)
        # n . u(psi) = n_x cos psi + n_y sin psi over the arc A1 sweeps; for fixed (u, w)
        # the height is linear in it, so its maximum is at one end of that range.
        c_hi = _sinusoid_max(n[:, 1], n[:, 0], psi0, psi1)
        c_lo = -_sinusoid_max(-n[:, 1], -n[:, 0], psi0, psi1)
        out[:, j] = n @ v1[j] + np.maximum(_planar_support(c_hi, n[:, 2], geo),
                                           _planar_support(c_lo, n[:, 2], geo))
    return out


def leg_height_range(n: np.ndarray, geo: RobotGeometry = PTINTO
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The range [lo, hi] of n . p over each leg's workspace (angles in Table I), for unit
    vectors n (..., 3) in the body frame: with n = B^T e_z, the height of each foot above
    the body centre can be anything in it [m], each (..., 6). Exact (closed form)."""
    n = np.asarray(n, dtype=float)
    flat = n.reshape(-1, 3)
    hi, lo = _highest(flat, geo), -_highest(-flat, geo)
    return lo.reshape(n.shape[:-1] + (6,)), hi.reshape(n.shape[:-1] + (6,))


@lru_cache(maxsize=8)
def level_leg_span(geo: RobotGeometry = PTINTO) -> float:
    """The least vertical span of a leg's workspace, the body level [m] (``geo``'s constant)."""
    lo, hi = leg_height_range(np.array([0.0, 0.0, 1.0]), geo)
    return float(np.min(hi - lo))


def support_sets() -> tuple[tuple[int, tuple[int, ...]], ...]:
    """(raised leg i, supported legs J) pairs that every crossing state contains (0-based).

    A foot off the ground leaves three or more supported others (invariant 5): exactly
    three form a tripod, which is the one without i; more contain four of the other five.
    """
    sets = []
    for i in range(6):
        others = [j for j in range(6) if j != i]
        sets.append((i, next(t for t in TRIPODS if i not in t)))
        sets.extend((i, tuple(j for j in others if j != k)) for k in others)
    return tuple(sets)


_SETS = support_sets()
_RAISED = np.array([i for i, _ in _SETS])
_MEMBER = np.array([[j in s for j in range(6)] for _, s in _SETS])  # (sets, 6)

# The cube's six faces: n = normalise(s e_k + u e_(k+1) + v e_(k+2)), u, v in [-1, 1].
_FACE_AXIS = np.array([0, 0, 1, 1, 2, 2])
_FACE_SIGN = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])


def _directions(face: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    x = np.zeros((len(face), 3))
    rows = np.arange(len(face))
    k = _FACE_AXIS[face]
    x[rows, k] = _FACE_SIGN[face]
    x[rows, (k + 1) % 3] = u
    x[rows, (k + 2) % 3] = v
    return x / np.linalg.norm(x, axis=1, keepdims=True)


_Objective = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class _Max:
    upper: float  # a guaranteed upper bound of the maximum
    attained: float  # the value at ``normal`` (a feasible point): the maximum is >= this
    normal: tuple[float, float, float]
    column: int


def _maximise(objective: _Objective, lipschitz: float, limit: float, max_tilt: float,
              start: int = 8, max_depth: int = 18) -> _Max:
    """max over unit n at most ``max_tilt`` [rad] from e_z with g(n) <= limit (every
    column) of f(n).

    ``objective(n)`` gives f and g, each (N, columns), both ``lipschitz``-Lipschitz in n.
    Branch and bound on the cube map: a square of half side h on a face maps into the
    ball of chord radius rho = h sqrt 2 about its centre's direction (radial projection
    onto the unit ball is 1-Lipschitz), so over it f <= f(c) + L rho, and no point of it is
    feasible when g(c) > limit + L rho or c is more than the tilt cap plus the square's
    angular radius 2 asin(rho / 2) from e_z (the triangle inequality on the sphere). A
    square is split while its bound exceeds the best value attained at a feasible centre
    by more than GAP.
    """
    best = _Max(-np.inf, -np.inf, (0.0, 0.0, 1.0), -1)

    def attain(n: np.ndarray, f: np.ndarray, g: np.ndarray) -> None:
        nonlocal best
        ok = (g <= limit) & (n[:, 2:] >= math.cos(max_tilt))
        if ok.any():
            row, col = divmod(int(np.argmax(np.where(ok, f, -np.inf))), f.shape[1])
            if f[row, col] > best.attained:
                best = _Max(-np.inf, float(f[row, col]), tuple(n[row].tolist()), col)

    level = np.array([[0.0, 0.0, 1.0]])  # always within a tilt cap: a first value
    attain(level, *objective(level))
    side = (np.arange(start) + 0.5) / start * 2 - 1
    uu, vv = np.meshgrid(side, side, indexing="ij")
    face = np.repeat(np.arange(6), start * start)
    u, v = np.tile(uu.ravel(), 6), np.tile(vv.ravel(), 6)
    h = 1.0 / start
    done = -np.inf  # the largest bound of the squares dropped as within GAP
    for depth in range(max_depth + 1):
        n = _directions(face, u, v)
        rho = h * math.sqrt(2.0)
        f, g = objective(n)
        attain(n, f, g)
        slack = lipschitz * rho
        radius = 2 * math.asin(min(rho / 2, 1.0))  # the square's angular radius
        near = np.arccos(np.clip(n[:, 2:], -1.0, 1.0)) <= max_tilt + radius
        maybe = (g <= limit + slack) & near
        upper = np.where(maybe, f + slack, -np.inf).max(axis=1)
        keep = upper > best.attained + GAP
        if (~keep).any():
            done = max(done, float(upper[~keep].max()))
        if not keep.any() or depth == max_depth or 4 * keep.sum() > _MAX_CELLS:
            rest = float(upper[keep].max()) if keep.any() else -np.inf
            return _Max(max(done, rest, best.attained), best.attained, best.normal,
                        best.column)
        h /= 2
        face = np.repeat(face[keep], 4)
        u = (u[keep, None] + h * np.array([-1.0, -1.0, 1.0, 1.0])).ravel()
        v = (v[keep, None] + h * np.array([-1.0, 1.0, -1.0, 1.0])).ravel()
    raise AssertionError("unreachable")


@lru_cache(maxsize=8)
def foot_radius(geo: RobotGeometry = PTINTO, samples: int = 2**16) -> float:
    """A guaranteed upper bound of a foot centre's distance from the body centre [m].

    |p|^2 = R^2 + u^2 + 2 R u cos A1 + (z_V1 + w)^2 <= |(u, w) - c|^2 for one of
    c = (-+R, -z_V1), and the farthest point of the leg plane's workspace from c is the
    largest h(d) - d . c over unit d (h: :func:`_planar_support`), sampled at ``samples``
    directions, plus its Lipschitz constant (at most L1 + L2 + |c|) times pi / samples.
    """
    phi = (np.arange(samples) + 0.5) * (2 * np.pi / samples)
    d = np.stack([np.cos(phi), np.sin(phi)], axis=1)
    h = _planar_support(d[:, 0], d[:, 1], geo)
    best = 0.0
    for c in ((-geo.edge_radius, -geo.v1_z), (geo.edge_radius, -geo.v1_z)):
        lipschitz = geo.femur + geo.tibia + math.hypot(*c)
        best = max(best, float((h - d @ np.array(c)).max()) + lipschitz * np.pi / samples)
    return best


@dataclass(frozen=True)
class SpanBound:
    """The bound of one state (docs/passability.md): with the world-up direction n = B^T e_z
    in the body frame, the most min over j of ``n . (p_i - p_j)``, i a raised leg and j the
    legs of a support set J of :func:`support_sets`, their heights within ``spread`` [m].

    ``max_tilt``: the tilt (angle of Lz from Z) assumed at most [rad], None: any; ``upper``:
    the guaranteed bound [m]; ``attained``: a value some configuration reaches [m] (the
    true maximum lies between), with its ``normal`` n, ``raised`` i and ``supported`` J.
    """

    spread: float
    max_tilt: float | None
    upper: float
    attained: float
    normal: tuple[float, float, float]
    raised: int
    supported: tuple[int, ...]


def span_bound(spread: float = 0.0, max_tilt: float | None = None,
               geo: RobotGeometry = PTINTO) -> SpanBound:
    """The single-state bound for supported feet within ``spread`` [m] of one height and a
    body tilt of at most ``max_tilt`` [rad] (None: any orientation).

    ``spread`` is rounded up to whole mm (the bound grows with it, so this stays sound) and
    the result cached: the first call for a spread takes under a second, later ones
    nothing.
    """
    if not spread >= 0:
        raise ValueError(f"spread must be at least 0, got {spread}")
    key = math.inf if math.isinf(spread) else math.ceil(spread / SPREAD_QUANTUM)
    tilt = None if max_tilt is None else float(max_tilt)
    return _span_bound(key, tilt, geo)


@lru_cache(maxsize=256)
def _span_bound(key: float, max_tilt: float | None, geo: RobotGeometry) -> SpanBound:
    spread = key * SPREAD_QUANTUM

    def objective(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = leg_height_range(n, geo)
        top_lo = np.where(_MEMBER[None], lo[:, None, :], -np.inf).max(axis=2)
        low_hi = np.where(_MEMBER[None], hi[:, None, :], np.inf).min(axis=2)
        # The supported feet all at the highest of their lowest heights (the raised foot
        # is measured from the highest supported one), possible when every one of them
        # reaches within the spread below it.
        return hi[:, _RAISED] - top_lo, top_lo - low_hi

    tilt = math.pi if max_tilt is None else min(max(max_tilt, 0.0), math.pi)
    found = _maximise(objective, 2 * foot_radius(geo), spread, tilt)
    raised, supported = _SETS[found.column]
    return SpanBound(spread, max_tilt, found.upper, found.attained, found.normal, raised,
                     supported)


def turn_allowance(max_tilt: float | None = None, geo: RobotGeometry = PTINTO) -> float:
    """What one state's move can add to a foot's height over feet supported one state
    earlier [m]: the body's rise (Step) and its turn (Deg) times the foot's distance; a
    tilt cap bounds the change of n by 2 sin(max_tilt) too (docs/passability.md, step 4)."""
    turn = 2 * math.sin((DEG_STEP + MOVE_TOL) / 2)
    if max_tilt is not None:
        turn = min(turn, 2 * math.sin(min(max(max_tilt, 0.0), math.pi / 2)))
    return STEP + MOVE_TOL + foot_radius(geo) * turn


def climb_bound(spread: float = 0.0, max_tilt: float | None = None,
                geo: RobotGeometry = PTINTO) -> float:
    """The most any admissible motion can have a foot's Floor above the highest supported
    foot's Floor at the state it first reaches a band, for supported feet on ground of
    heights within ``spread`` [m] (docs/passability.md): a band whose every block is more
    than this above the highest ground before it cannot be stepped onto."""
    return (span_bound(spread + SLACK, max_tilt, geo).upper + turn_allowance(max_tilt, geo)
            + SLACK)


def max_foot_move(geo: RobotGeometry = PTINTO) -> float:
    """The most a foot centre moves in the world in one state [m] (invariant 6): the body's
    Step, the foot's local move Step + |f| Deg, and the body's turn of it, |f| Deg."""
    r = foot_radius(geo)
    turn = DEG_STEP + MOVE_TOL
    return STEP + MOVE_TOL + (STEP + r * turn + MOVE_TOL) + r * 2 * math.sin(turn / 2)


@dataclass(frozen=True)
class Proof:
    """Block rows, all columns, that no admissible motion over the grid's width can step
    onto (docs/passability.md). Lengths in m.

    rows: [first, last] (0-based, inclusive): the proof's row and the rows after it at
    least as high; x_range: [start, end) along x; columns: the grid's, all in the band;
    t_band: the lowest block top of the first row; g_min, g_max: the ground before it
    (the floor Z = 0 beside the grid included); needed: t_band - g_max, the least a foot
    reaching the band stands above the highest supported foot; bound: the most possible
    (:func:`climb_bound`); max_tilt: the tilt premise [rad] (None: the invariants alone);
    reason: one line for the user.
    """

    rows: tuple[int, int]
    x_range: tuple[float, float]
    columns: int
    t_band: float
    g_min: float
    g_max: float
    needed: float
    bound: float
    max_tilt: float | None
    reason: str


def impassable_ahead(terrain: Terrain, body_xy: tuple[float, float],
                     goal_x: float | None = None, *, feet: np.ndarray | None = None,
                     max_tilt: float | None = None, geo: RobotGeometry = PTINTO
                     ) -> Proof | None:
    """The first band of block rows between the robot and a line goal that no admissible
    motion over the grid's width can step onto, or None when the bound proves none.

    A row counts when every footprint lies before it now (``feet``: the world feet, (6,
    2+); without them every point within a foot's reach of ``body_xy``) and reaching
    ``goal_x`` (None: the terrain's) needs a foot in it: the goal lies at least a foot's
    reach beyond the row's start. A call costs a few array operations once the bound for
    spread 0 is cached (about 0.2 s, once per process); a row whose wall beats that
    bound computes the one for its ground's spread too.

    Args:
        max_tilt: a premise the proof then rests on besides the invariants [rad]: the body
            never tilts more (None: any tilt, the invariants alone).
    """
    goal = terrain.goal_x if goal_x is None else float(goal_x)
    heights = terrain.heights
    rows, cols = heights.shape
    reach = foot_radius(geo)
    # Every point of a foot now: its centre within reach of the body, or the given feet.
    front = (float(np.max(np.asarray(feet, dtype=float)[:, 0])) if feet is not None
             else float(body_xy[0]) + reach) + geo.foot_half_width
    # The ground before row r: rows 0..r-1 and the floor Z = 0 beside and behind the grid
    # (a foot may stand there), so g_min <= 0 <= g_max.
    lowest = np.minimum.accumulate(np.r_[0.0, heights.min(axis=1)])
    highest = np.maximum.accumulate(np.r_[0.0, heights.max(axis=1)])
    if max_foot_move(geo) >= BLOCK:
        return None  # a foot could step over a whole row between two states
    # Every bound is at least the level body's vertical leg span, which a real pose
    # attains: walls no higher than that above their ground need no bound computed.
    if float(np.max(heights.min(axis=1) - highest[:-1])) <= level_leg_span(geo):
        return None
    least = climb_bound(0.0, max_tilt, geo)  # the bound grows with the spread
    for r0 in range(rows):
        x0 = r0 * BLOCK
        if front >= x0 - MOVE_TOL:
            continue  # a foot may already touch it
        if x0 + reach > goal:
            break  # the goal can be reached with every foot before it
        t_band = float(heights[r0].min())
        g_min, g_max = float(lowest[r0]), float(highest[r0])
        needed = t_band - g_max
        if needed <= least or needed <= (bound := climb_bound(g_max - g_min, max_tilt, geo)):
            continue
        r1 = r0
        while r1 + 1 < rows and heights[r1 + 1].min() >= t_band:
            r1 += 1
        return Proof((r0, r1), (x0, (r1 + 1) * BLOCK), cols, t_band, g_min, g_max, needed,
                     bound, max_tilt,
                     _reason(r0, r1, cols, t_band, g_min, g_max, bound, max_tilt))
    return None


def _reason(r0: int, r1: int, cols: int, t_band: float, g_min: float, g_max: float,
            bound: float, max_tilt: float | None) -> str:
    which, verb = (f"row {r0}", "is") if r0 == r1 else (f"rows {r0}-{r1}", "are")
    ground = (f"{100 * g_max:.0f} cm" if g_min == g_max
              else f"{100 * g_min:.0f}-{100 * g_max:.0f} cm")
    tilt = ("at any body tilt" if max_tilt is None
            else f"with the body tilted at most {math.degrees(max_tilt):g} deg (assumed)")
    return (f"impassable: {which} (x {r0 * BLOCK:.2f}-{(r1 + 1) * BLOCK:.2f} m, all {cols} "
            f"columns) {verb} at least {100 * t_band:.0f} cm high, "
            f"{100 * (t_band - g_max):.0f} cm above the ground before them ({ground}), and "
            f"no foot can reach more than {100 * bound:.1f} cm above three supported feet "
            f"{tilt} (docs/passability.md): no motion over the grid steps onto them")
