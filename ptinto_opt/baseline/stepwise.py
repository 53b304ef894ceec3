"""The paper's stepwise walking method (PTINTO.md section 4; paper section 4).

One pace is five sections, each a sequence of elementary steps of at most ``Step`` = 1 cm
or ``Deg`` = 1 deg:

1. raise the swing tripod        (paper 4.1, eqs. 9-10)
2. progress on the stance feet   (paper 4.2, eqs. 11-12)
3. bring the swing feet down     (paper 4.3, eqs. 13-14)
4. adapt the body's angles       (paper 4.4, eqs. 15-25)
5. relocate the body's height    (paper 4.5, eqs. 26-28)

The legs are steered by the paper's three vectors of six entries: ``Supp`` (1 leaned on
the ground, 0 lifted), ``Adv`` (+1 forward, -1 backward, 0 motionless, in the progress)
and ``GoUp`` (+1 up, -1 down, 0 motionless, in the raise and the lower). Every step starts
from an admissible position and is accepted only if the result is admissible; otherwise
the section's rule says which legs stop (their entry of ``GoUp``/``Adv`` becomes 0) or
whether the section ends.

Implementation notes:

- Supported feet keep their world position as the source of truth; their local position
  is always derived from it (``f = (F - Ol) B``, eq. 6), so they never drift.
- Between two events (a leg becoming inadmissible, a foot touching or hitting the ground,
  the lift reached) every step of a section repeats the same move, so the positions of
  the next K steps are closed-form (``f_k = f_0 + k * Step * v``). The code evaluates a
  batch of K steps in one vectorised call, accepts the steps before the first event,
  applies the section's rule to the event step (which only sets entries of ``GoUp`` or
  ``Adv`` to 0, or ends the section) and carries on from there. The result is step for
  step the paper's sequence; only the bookkeeping is batched.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from ..geometry import (
    DEG_STEP,
    PTINTO,
    STEP,
    TRIPODS,
    RobotGeometry,
    admissible,
    angles_from_feet_local,
    rest_angles,
)
from ..ground import Terrain, check_start, line_goal, rest_feet_world
from ..run import RunResult
from ..trajectory import Trajectory, axis_angle_rot, quat_from_rot

# The literal method stretches the stance legs to the end of their range in the raise and
# then creeps forward by a few cm per pace (4 cm on flat ground, 1-3 cm on rough ground),
# so a goal 5 m ahead takes 126 paces on flat ground and more on rough ground; with the
# lift deviation a pace is up to ~30 cm. 400 paces (~1 s of compute) lets the literal
# baseline creep 5 m at 1.25 cm per pace, while still bounding a run that makes no headway.
DEFAULT_MAX_PACES = 400

_E_Z = np.array([0.0, 0.0, 1.0])  # global vertical
_X_HAT = np.array([1.0, 0.0, 0.0])  # local forward axis x of eq. (11)
_GROUND_TOL = 1e-9  # [m] rounding slack of the foot-against-Floor comparisons
_BATCH_FIRST = 8  # steps evaluated at once after an event...
_BATCH_MAX = 256  # ...doubling up to this while no event happens
_MAX_SECTION_STEPS = 100_000  # safety net; no section of the method comes close


def _first(mask: np.ndarray) -> int:
    """Index of the first True of a 1-d mask, or its length when there is none."""
    idx = np.flatnonzero(mask)
    return int(idx[0]) if len(idx) else len(mask)


class Walker:
    """The robot's current state, its recorded rows, and the five sections as methods.

    :func:`walk_stepwise` drives it pace by pace; tests drive single sections from
    hand-built states. The state (``pos``, ``rot``, ``feet``, ``angles``, ``supp``) is the
    last recorded row; ``feet`` are world positions.
    """

    def __init__(self, terrain: Terrain, geo: RobotGeometry, start_xy: tuple[float, float],
                 floor_z: float) -> None:
        self.terrain = terrain
        self.geo = geo
        self.floor = terrain.floor
        self.pace = 1
        # Rest pose (PTINTO.md section 2): B = I, body H above the floor, angles (0,75,75).
        self.pos = np.array([start_xy[0], start_xy[1], floor_z + geo.body_height])
        self.rot = np.eye(3)
        self.feet = rest_feet_world(start_xy, floor_z, geo)
        self.angles = rest_angles(geo)
        self.supp = np.ones(6, dtype=bool)
        self._rows: list[tuple] = []
        self._record("raise", self.pos[None], self.rot, self.feet[None], self.angles[None],
                     self.supp)

    def restart_from(self, pos: np.ndarray, rot: np.ndarray, feet: np.ndarray,
                     supp: np.ndarray, section: str = "raise") -> None:
        """Forget the recorded rows and start again from the given state (world feet);
        the angles come from the inverse geometry. For hand-built cases."""
        self._rows = []
        self.pos = np.array(pos, dtype=float)
        self.rot = np.array(rot, dtype=float)
        self.feet = np.array(feet, dtype=float)
        self.angles = angles_from_feet_local(self.local(), self.geo)
        self._record(section, self.pos[None], self.rot, self.feet[None], self.angles[None],
                     np.array(supp, dtype=bool))

    # --- bookkeeping -------------------------------------------------------------------

    def local(self) -> np.ndarray:
        """Local foot positions f = (F - Ol) B (eq. 6), shape (6, 3)."""
        return (self.feet - self.pos) @ self.rot

    def _record(self, section: str, pos: np.ndarray, rot: np.ndarray, feet: np.ndarray,
                angles: np.ndarray, supp: np.ndarray) -> None:
        """Append n accepted steps (pos (n,3), rot (3,3) or (n,3,3), feet and angles
        (n,6,3), supp (6,)) and make the last one the current state."""
        n = len(pos)
        if n == 0:
            return
        rot = np.broadcast_to(rot, (n, 3, 3))
        self._rows.append((self.pace, section, pos, rot, feet, angles,
                           np.broadcast_to(supp, (n, 6))))
        self.pos = pos[-1].copy()
        self.rot = rot[-1].copy()
        self.feet = feet[-1].copy()
        self.angles = angles[-1].copy()
        self.supp = np.array(supp, dtype=bool)

    def trajectory(self) -> Trajectory:
        rows = self._rows
        return Trajectory(
            pace=np.concatenate([np.full(len(r[2]), r[0], dtype=int) for r in rows]),
            section=np.concatenate([np.full(len(r[2]), r[1], dtype=object) for r in rows]),
            body_pos=np.concatenate([r[2] for r in rows]),
            body_rot=np.concatenate([r[3] for r in rows]),
            angles=np.concatenate([r[5] for r in rows]),
            feet_world=np.concatenate([r[4] for r in rows]),
            supp=np.concatenate([r[6] for r in rows]),
        )

    def _world(self, pos: np.ndarray, f: np.ndarray, supp: np.ndarray) -> np.ndarray:
        """World feet F = Ol + f B^T (eq. 6) for a batch; supported feet keep their exact
        world position."""
        feet = pos[:, None, :] + f @ self.rot.T
        feet[:, supp] = self.feet[supp]
        return feet

    def _angles(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse geometry of every leg of a batch, and whether each is admissible."""
        ang = angles_from_feet_local(f, self.geo)
        return ang, admissible(ang, self.geo)

    # --- 1. raise (paper 4.1) ----------------------------------------------------------

    def raise_feet(self, swing: tuple[int, ...], lift: float | None) -> int:
        """Raise the swing tripod; returns the number of accepted steps."""
        is_swing = np.zeros(6, dtype=bool)
        is_swing[list(swing)] = True
        # Supp: swing 0, stance 1; the swing feet are lifted from the first step on.
        Supp = np.where(is_swing, 0, 1)
        supp = Supp == 1
        # GoUp: swing +1 (the raised legs shrink), stance -1 (the leaned legs stretch out).
        GoUp = np.where(is_swing, 1, -1)
        z_loc = self.rot.T @ _E_Z  # the global vertical Z in local axes, z of eq. (9)
        z_start = self.feet[is_swing, 2].copy()
        steps, batch = 0, _BATCH_FIRST
        while np.any(GoUp != 0) and steps < _MAX_SECTION_STEPS:
            body_up = bool(np.any(GoUp[supp] != 0))  # eq. (10) only while stance legs move
            k = np.arange(1.0, batch + 1.0)[:, None]
            # eq. (10): Ol_z,f = Ol_z,i + Step (the stance feet stay put in the world).
            pos = self.pos + (STEP * body_up) * k * _E_Z
            # eq. (9): f(j)_f = f(j)_i + GoUp(j) * Step * z, for every foot with GoUp != 0.
            f = self.local()[None] + (k[:, :, None] * STEP) * (GoUp[:, None] * z_loc)
            # Stance feet: eq. (9) with GoUp = -1 together with eq. (10) keeps them fixed
            # in the world; derive their local position from the world one (no drift).
            f[:, supp] = (self.feet[supp][None] - pos[:, None, :]) @ self.rot
            ang, ok = self._angles(f)
            bad = ~ok & (GoUp != 0)
            event = bad.any(axis=1)
            e = _first(event)
            n, finished = e, False
            feet = self._world(pos, f, supp)
            if lift is not None:
                # Documented deviation: end as soon as every swing foot is >= lift higher.
                high = np.all(feet[:, is_swing, 2] >= z_start + lift - _GROUND_TOL, axis=1)
                m = _first(high)
                if m < e:
                    n, finished = m + 1, True
            self._record("raise", pos[:n], self.rot, feet[:n], ang[:n], supp)
            steps += n
            if finished:
                break
            if e == batch:
                batch = min(2 * batch, _BATCH_MAX)
                continue
            batch = _BATCH_FIRST
            if bad[e, supp].any():
                # A leaned leg cannot take its angles: revert the stance moves of this step
                # and stop every stance leg and the body's lift (GoUp = 0); swing legs go on.
                GoUp[supp] = 0
            # A raised leg cannot take its angles: revert it, GoUp(j) = 0 (motionless in
            # the local system until the end of the section).
            GoUp[bad[e] & is_swing] = 0
            # The step is then redone with the new GoUp: the other legs' moves are the same.
        return steps

    # --- 2. progress (paper 4.2) -------------------------------------------------------

    def progress(self, swing: tuple[int, ...]) -> tuple[int, int | None, str]:
        """Move the body forward on the stance feet.

        Returns (accepted steps, leg that ended the section or None, cause) with cause
        ``stance`` (a leaned leg out of range), ``block`` (a swing foot would go below
        Floor) or ``limit`` (the safety net).
        """
        is_swing = np.zeros(6, dtype=bool)
        is_swing[list(swing)] = True
        Supp = self.supp.astype(int)  # as the raise left it: swing 0, stance 1
        supp = Supp == 1
        # Adv: swing +1 (forward), stance -1 (backward with regard to the body).
        Adv = np.where(is_swing, 1, -1)
        lx = self.rot[:, 0]  # Lx in the global system
        steps, batch = 0, _BATCH_FIRST
        while np.any(Adv != 0) and steps < _MAX_SECTION_STEPS:
            k = np.arange(1.0, batch + 1.0)[:, None]
            # eq. (12): Ol_f = Ol_i + Step * Lx.
            pos = self.pos + (STEP * k) * lx
            # eq. (11): f(j)_f = f(j)_i + Adv(j) * Step * x.
            f = self.local()[None] + (k[:, :, None] * STEP) * (Adv[:, None] * _X_HAT)
            # Stance feet (Adv = -1 with the body moving Step along Lx) stay in the world.
            f[:, supp] = (self.feet[supp][None] - pos[:, None, :]) @ self.rot
            ang, ok = self._angles(f)
            bad = ~ok & (Adv != 0)
            feet = self._world(pos, f, supp)
            sw = feet[:, is_swing]
            # F_z(j) < Floor(F(j)): the raised foot hits the front of a block (or the floor).
            under = sw[..., 2] < self.floor(sw) - _GROUND_TOL
            stance_bad = bad[:, supp].any(axis=1)
            swing_bad = bad[:, is_swing].any(axis=1)
            e = _first(stance_bad | swing_bad | under.any(axis=1))
            self._record("progress", pos[:e], self.rot, feet[:e], ang[:e], supp)
            steps += e
            if e == batch:
                batch = min(2 * batch, _BATCH_MAX)
                continue
            batch = _BATCH_FIRST
            if stance_bad[e]:
                # A leaned leg cannot take its angles: return all feet and stop the robot.
                return steps, int(np.flatnonzero(bad[e] & supp)[0]), "stance"
            if swing_bad[e]:
                # A raised leg cannot take its angles: return it, Adv(j) = 0; its foot keeps
                # its local position and travels with the body. Redo the step.
                Adv[bad[e] & is_swing] = 0
                continue
            # Some raised foot would be under the ground: discard all new positions, stop.
            leg = int(np.flatnonzero(is_swing)[np.flatnonzero(under[e])[0]])
            return steps, leg, "block"
        return steps, None, "limit"

    # --- 3. lower (paper 4.3) ----------------------------------------------------------

    def lower(self, swing: tuple[int, ...]) -> tuple[int, int | None]:
        """Bring the swing feet down; returns (accepted steps, blocked leg or None)."""
        Supp = self.supp.astype(int)  # as the raise left it: swing 0, stance 1
        supp = Supp == 1
        # GoUp: lifted -1 (go down), leaned +1 (shrink, so the body comes down).
        GoUp = np.where(supp, 1, -1)
        body_down = True  # until a supported leg is blocked
        z_loc = self.rot.T @ _E_Z  # global vertical in local axes, z of eq. (13)
        steps, batch = 0, _BATCH_FIRST
        while not supp.all() and steps < _MAX_SECTION_STEPS:
            free = ~supp
            k = np.arange(1.0, batch + 1.0)[:, None]
            # eq. (14) with the body coming down: Ol_z,f = Ol_z,i - Step.
            pos = self.pos - (STEP * body_down) * k * _E_Z
            # eq. (13): f(j)_f = f(j)_i + GoUp(j) * Step * z.
            f = self.local()[None] + (k[:, :, None] * STEP) * (GoUp[:, None] * z_loc)
            # Supported feet stay where they are in the world.
            f[:, supp] = (self.feet[supp][None] - pos[:, None, :]) @ self.rot
            ang, ok = self._angles(f)
            feet = self._world(pos, f, supp)
            floor_free = self.floor(feet[:, free])
            # F_z(j) <= Z_G = Floor(F(j)): the lifted foot reaches the ground.
            touch = feet[:, free, 2] <= floor_free + _GROUND_TOL
            supp_bad = (~ok[:, supp] & (GoUp[supp] != 0)).any(axis=1)
            free_bad = ~ok[:, free]
            e = _first(supp_bad | touch.any(axis=1) | free_bad.any(axis=1))
            self._record("lower", pos[:e], self.rot, feet[:e], ang[:e], supp)
            steps += e
            if e == batch:
                batch = min(2 * batch, _BATCH_MAX)
                continue
            batch = _BATCH_FIRST
            if supp_bad[e]:
                # A leaned leg cannot take its angles: keep it, change no other supporting
                # leg and stop the body's descent for the rest of the section (GoUp = 0);
                # the lifted legs go on. Redo the step.
                body_down = False
                GoUp[supp] = 0
                continue
            # The step is accepted; lifted feet that reach the ground get its height
            # F_z = Floor and become leaned (Supp = 1).
            free_idx = np.flatnonzero(free)
            land = free_idx[touch[e]]
            pos_e, feet_e, ang_e = pos[e], feet[e].copy(), ang[e].copy()
            feet_e[land, 2] = floor_free[e, touch[e]]
            f_e = (feet_e - pos_e) @ self.rot
            ang_land, ok_land = self._angles(f_e)
            ang_e[land] = ang_land[land]
            if body_down and not ok_land[land].all():
                # A landed foot is a supported leg: if it cannot follow the body's descent
                # (it would have to shrink past its range), it is a supported leg blocked:
                # stop the body and the supported legs as above, and redo the step.
                body_down = False
                GoUp[supp] = 0
                continue
            ok_e = ok[e].copy()
            ok_e[land] = ok_land[land]
            stuck = free & ~ok_e
            if stuck.any():
                # A lifted leg went down without support and exhausted its range: blocked.
                return steps, int(np.flatnonzero(stuck)[0])
            Supp[land] = 1
            supp = Supp == 1
            # From now on a landed foot shrinks with the stance legs while the body comes
            # down (GoUp = +1), so it stays where it landed.
            GoUp[land] = 1 if body_down else 0
            self._record("lower", pos_e[None], self.rot, feet_e[None], ang_e[None], supp)
            steps += 1
        return steps, None

    # --- 4. adapt angles (paper 4.4) ---------------------------------------------------

    def adapt_angles(self, tripod: tuple[int, ...]) -> int:
        """Turn the body parallel to the plane of the next stance tripod; returns steps."""
        a, b, c = tripod
        feet = self.feet
        # eq. (15): N = (F(b) - F(a)) x (F(c) - F(a)) normalised (made to point up).
        n_vec = np.cross(feet[b] - feet[a], feet[c] - feet[a])
        n_vec /= np.linalg.norm(n_vec)
        if n_vec[2] < 0:
            n_vec = -n_vec
        # eq. (16): X = (N_z, 0, -N_x) normalised, in the global XZ plane.
        x_vec = np.array([n_vec[2], 0.0, -n_vec[0]])
        x_vec /= np.linalg.norm(x_vec)
        # eq. (17): Y = N x X;  eq. (18): B' = {X, Y, N}.
        y_vec = np.cross(n_vec, x_vec)
        b_new = np.column_stack([x_vec, y_vec, n_vec])
        # eq. (19): M = B^T B', the rotation from B to B' (B' = B M).
        m = self.rot.T @ b_new
        # eqs. (20)-(21): t1..t4 are the unit quaternion of M; theta and the axis E.
        q = quat_from_rot(m)
        theta = 2.0 * math.acos(min(1.0, float(q[0])))
        if theta < 1e-12:
            return 0
        axis = q[1:] / math.sin(theta / 2.0)
        axis /= np.linalg.norm(axis)
        # theta in the smallest number of equal turns of at most Deg.
        n = math.ceil(theta / DEG_STEP)
        phis = theta * np.arange(1.0, n + 1.0) / n
        # eqs. (22)-(23): Q = (cos(phi/2), sin(phi/2) E) turns the basis about E; taken
        # from the section's start each time (no accumulated rounding): B_k = B R(E, phi_k).
        rot = self.rot @ axis_angle_rot(axis, phis)
        # eqs. (24)-(25): the feet turn by -phi about E in the local frame, i.e. they stay
        # fixed in the world: f = (F - Ol) B_k.
        f = (self.feet - self.pos)[None] @ rot
        ang, ok = self._angles(f)
        # The first inadmissible turn leaves the robot where it was and ends the section.
        e = _first(~ok.all(axis=1))
        pos = np.broadcast_to(self.pos, (e, 3)).copy()
        feet_rows = np.broadcast_to(self.feet, (e, 6, 3)).copy()
        self._record("angles", pos, rot[:e], feet_rows, ang[:e], self.supp)
        return e

    # --- 5. relocate height (paper 4.5) ------------------------------------------------

    def relocate_height(self) -> int:
        """Move the body along Lz until the mean local foot z is -H; returns steps."""
        f0 = self.local()
        # eq. (26) (sign fixed, PTINTO.md section 4): d = mean(f_z) - (-H).
        d = float(f0[:, 2].mean()) + self.geo.body_height
        if abs(d) < 1e-12:
            return 0
        n = math.ceil(abs(d) / STEP)  # d in the smallest number of equal moves <= Step
        s = d * np.arange(1.0, n + 1.0) / n
        lz = self.rot[:, 2]
        # eq. (28): Ol_f = Ol_i + s * Lz;  eq. (27): every f_z decreases by the same s.
        pos = self.pos + s[:, None] * lz
        f = (self.feet[None] - pos[:, None, :]) @ self.rot
        ang, ok = self._angles(f)
        e = _first(~ok.all(axis=1))
        feet_rows = np.broadcast_to(self.feet, (e, 6, 3)).copy()
        self._record("height", pos[:e], self.rot, feet_rows, ang[:e], self.supp)
        return e


def walk_stepwise(terrain: Terrain, start_xy: tuple[float, float] | None = None,
                  goal_x: float | None = None, max_paces: int = DEFAULT_MAX_PACES,
                  lift: float | None = None, geo: RobotGeometry = PTINTO,
                  progress: Callable[[int], None] | None = None) -> RunResult:
    """Walk with the paper's stepwise method until the goal, a block, or ``max_paces``.

    Args:
        terrain: the ground.
        start_xy: the body centre's start above the ground [m]; default ``terrain.start_xy``.
        goal_x: the goal: the body centre's x at least this [m]; default ``terrain.goal_x``.
        max_paces: paces to try at most.
        lift: None for the paper's literal method; otherwise the documented deviation: the
            raise ends as soon as every swing foot is at least ``lift`` [m] above its
            height at the start of the section.
        geo: the robot.
        progress: called with the pace number at the end of each pace.

    Returns:
        The run; a blocked run returns the trajectory up to the stop (never raises).

    Raises:
        StartError: the six rest footprints at the start are not on one height.
        GoalError: a goal at or behind the start (:func:`~ptinto_opt.ground.line_goal`).
    """
    t_start = time.perf_counter()
    start_xy = terrain.start_xy if start_xy is None else start_xy
    goal_x = line_goal(terrain, start_xy, goal_x)
    floor_z = check_start(terrain, start_xy, geo)
    walker = Walker(terrain, geo, start_xy, floor_z)
    status, reason = "paces_exhausted", ""
    pace_times: list[float] = []
    impasse: list[tuple[int, int]] = []  # consecutive paces whose progress hit a block
    paces = 0
    for pace in range(1, max_paces + 1):
        t_pace = time.perf_counter()
        paces = pace
        walker.pace = pace
        swing = TRIPODS[(pace - 1) % 2]  # first pace: {1,3,5} raised
        stop = one_pace(walker, swing, lift, impasse)
        pace_times.append(time.perf_counter() - t_pace)
        if progress is not None:
            progress(pace)
        if stop is not None:
            status, reason = "blocked", stop
            break
        x = float(walker.pos[0])
        if x >= goal_x:  # the goal is checked at the end of each pace
            status = "reached"
            reason = (f"the body centre reached x = {x:.3f} m >= goal {goal_x:.3f} m at "
                      f"the end of pace {pace}")
            break
    else:
        reason = (f"{max_paces} paces done without reaching the goal: the body centre is at "
                  f"x = {walker.pos[0]:.3f} m, goal {goal_x:.3f} m")
    traj = walker.trajectory()
    method = "baseline" if lift is None else f"baseline_lift{round(lift * 100)}"
    return RunResult(
        method=method,
        terrain=terrain.name,
        status=status,
        reason=reason,
        paces=paces,
        trajectory=traj,
        wall_time_s=time.perf_counter() - t_start,
        pace_times_s=tuple(pace_times),
        extra={"lift_cm": None if lift is None else round(lift * 100, 6)},
    )


def one_pace(walker: Walker, swing: tuple[int, ...], lift: float | None,
             impasse: list[tuple[int, int]]) -> str | None:
    """The five sections of pace ``walker.pace``; returns the blocked reason or None.

    ``impasse`` carries (pace, leg) of the consecutive paces whose progress hit a block
    before a single Step; two in a row end the run.
    """
    pace = walker.pace
    walker.raise_feet(swing, lift)
    steps, leg, cause = walker.progress(swing)
    if cause == "block" and steps == 0:
        impasse.append((pace, int(leg)))
    else:
        impasse.clear()
    if len(impasse) >= 2:
        (p0, l0), (p1, l1) = impasse[-2], impasse[-1]
        return (f"impasse at pace {p1}, section progress, leg {l1 + 1}, body x = "
                f"{walker.pos[0]:.3f} m: the raised foot of leg {l1 + 1} hit the front of "
                f"a block before the body advanced one Step (1 cm), as did leg {l0 + 1} in "
                f"pace {p0}: two consecutive paces without progress")
    _, blocked = walker.lower(swing)
    if blocked is not None:
        return lower_blocked_reason(walker, blocked)
    walker.adapt_angles(swing)  # the tripod that just swung leans in the next pace
    walker.relocate_height()
    return None


def lower_blocked_reason(walker: Walker, leg: int, where: str | None = None) -> str:
    """Why the lower of pace ``walker.pace`` stopped: lifted ``leg`` (0-based) out of range.

    ``where`` (e.g. a movement list's line) is put in brackets after the section's name.
    """
    section = "section lower" if where is None else f"section lower ({where})"
    a = np.degrees(walker.angles[leg])
    above = walker.feet[leg, 2] - float(walker.floor(walker.feet[leg]))
    return (f"blocked at pace {walker.pace}, {section}, leg {leg + 1}, body x = "
            f"{walker.pos[0]:.3f} m: the lifted leg exhausted its range (angles "
            f"{a[0]:.1f}, {a[1]:.1f}, {a[2]:.1f} deg) without reaching the ground, "
            f"its foot still {above:.3f} m above the floor")
