"""The paper's stepwise walking method (PTINTO.md section 4; paper section 4).

One pace is five sections (raise, progress, lower, adapt angles, relocate height) of
elementary steps of at most ``Step`` = 1 cm or ``Deg`` = 1 deg, steered by the paper's
vectors ``Supp``, ``Adv`` and ``GoUp``: :class:`Walker` holds the state and the sections;
:mod:`.walk` drives it pace by pace.
"""

from __future__ import annotations

import math

import numpy as np

from ptinto_opt.robot.frames import axis_angle_rot, quat_from_rot, rot_z, to_local, to_world
from ptinto_opt.robot.geometry import (
    DEG_STEP,
    STEP,
    RobotGeometry,
    admissible,
    angles_from_feet_local,
    rest_angles,
)
from ptinto_opt.robot.trajectory import Trajectory
from ptinto_opt.statics.start import StartPose
from ptinto_opt.terrain.ground import Terrain, rest_feet_world

_E_Z = np.array([0.0, 0.0, 1.0])  # global vertical
_X_HAT = np.array([1.0, 0.0, 0.0])  # local forward axis x of eq. (11)
GROUND_TOL = 1e-9  # [m] rounding slack of the foot-against-Floor comparisons
_BATCH_FIRST = 8  # steps evaluated at once after an event...
_BATCH_MAX = 256  # ...doubling up to this while no event happens
_MAX_SECTION_STEPS = 100_000  # safety net; no section of the method comes close


def _first(mask: np.ndarray) -> int:
    """Index of the first True of a 1-d mask, or its length when there is none."""
    idx = np.flatnonzero(mask)
    return int(idx[0]) if len(idx) else len(mask)


class Walker:
    """The robot's current state, its recorded rows, and the five sections as methods.

    :func:`~.walk.walk_stepwise` drives it pace by pace; tests drive single sections from
    hand-built states. The state (``pos``, ``rot``, ``feet``, ``angles``, ``supp``) is the
    last recorded row; ``feet`` are world positions, the source of truth for supported
    feet, whose local positions are always derived from them (eq. 6), so they never drift.
    ``heading`` [rad] is the run's heading (PTINTO.md section 7): the start's plus every
    turn a ``rotate`` made; the adapt-angles section keeps it, and removes any other yaw
    (a partial turn leaves a little), so a straight run is exactly section 4's.

    ``Supp`` (1 leaned on the ground, 0 lifted), ``Adv`` (+1 forward, -1 backward, 0
    motionless, in the progress) and ``GoUp`` (+1 up, -1 down, 0 motionless, in the raise
    and the lower) steer the legs. Every step starts from an admissible position and is
    accepted only if the result is admissible; otherwise the section's rule says which
    legs stop (their entry of ``GoUp``/``Adv`` becomes 0) or whether the section ends.

    Between two events (a leg becoming inadmissible, a foot touching or hitting the
    ground, the lift reached) every step of a section repeats the same move, so the next
    K steps are closed-form (``f_k = f_0 + k * Step * v``): a batch of K steps is
    evaluated at once, the steps before the first event accepted, the section's rule
    applied to the event step, and so on. The result is step for step the paper's
    sequence; only the bookkeeping is batched.
    """

    def __init__(self, terrain: Terrain, geo: RobotGeometry, start_xy: tuple[float, float],
                 floor_z: float, heading: float = 0.0, pose: StartPose | None = None
                 ) -> None:
        self.terrain = terrain
        self.geo = geo
        self.floor = terrain.floor
        self.pace = 1
        self.heading = float(heading)
        if pose is not None:  # the start pose of PTINTO.md section 9 (or the rest pose)
            self.pos, self.rot = np.array(pose.body_pos), np.array(pose.body_rot)
            self.feet, self.angles = np.array(pose.feet), np.array(pose.angles)
        else:
            # Rest pose (PTINTO.md sections 2, 7): B = Rz(heading), body H above the
            # floor, angles (0, 75, 75).
            self.pos = np.array([start_xy[0], start_xy[1], floor_z + geo.body_height])
            self.rot = rot_z(heading)
            self.feet = rest_feet_world(start_xy, floor_z, geo, heading)
            self.angles = rest_angles(geo)
        self.supp = np.ones(6, dtype=bool)
        self._rows: list[tuple] = []
        self.record("raise", self.pos[None], self.rot, self.feet[None], self.angles[None],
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
        self.record(section, self.pos[None], self.rot, self.feet[None], self.angles[None],
                     np.array(supp, dtype=bool))

    # --- bookkeeping -------------------------------------------------------------------

    def local(self) -> np.ndarray:
        """Local foot positions f = B^T (F - Ol) (eq. 6), shape (6, 3)."""
        return to_local(self.pos, self.rot, self.feet)

    def record(self, section: str, pos: np.ndarray, rot: np.ndarray, feet: np.ndarray,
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
        """World feet F = Ol + B f (eq. 6) for a batch; supported feet keep their exact
        world position."""
        feet = to_world(pos, self.rot, f)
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
        z_loc = to_local(None, self.rot, _E_Z)  # the global vertical in local axes, eq. (9)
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
            f[:, supp] = to_local(pos, self.rot, self.feet[supp][None])
            ang, ok = self._angles(f)
            bad = ~ok & (GoUp != 0)
            event = bad.any(axis=1)
            e = _first(event)
            n, finished = e, False
            feet = self._world(pos, f, supp)
            if lift is not None:
                # Documented deviation: end as soon as every swing foot is >= lift higher.
                high = np.all(feet[:, is_swing, 2] >= z_start + lift - GROUND_TOL, axis=1)
                m = _first(high)
                if m < e:
                    n, finished = m + 1, True
            self.record("raise", pos[:n], self.rot, feet[:n], ang[:n], supp)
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
            f[:, supp] = to_local(pos, self.rot, self.feet[supp][None])
            ang, ok = self._angles(f)
            bad = ~ok & (Adv != 0)
            feet = self._world(pos, f, supp)
            sw = feet[:, is_swing]
            # F_z(j) < Floor(F(j)): the raised foot hits the front of a block (or the floor).
            under = sw[..., 2] < self.floor(sw) - GROUND_TOL
            stance_bad = bad[:, supp].any(axis=1)
            swing_bad = bad[:, is_swing].any(axis=1)
            e = _first(stance_bad | swing_bad | under.any(axis=1))
            self.record("progress", pos[:e], self.rot, feet[:e], ang[:e], supp)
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

    def lower(self) -> tuple[int, int | None]:
        """Bring the swing feet down; returns (accepted steps, blocked leg or None)."""
        Supp = self.supp.astype(int)  # as the raise left it: swing 0, stance 1
        supp = Supp == 1
        # GoUp: lifted -1 (go down), leaned +1 (shrink, so the body comes down).
        GoUp = np.where(supp, 1, -1)
        body_down = True  # until a supported leg is blocked
        z_loc = to_local(None, self.rot, _E_Z)  # global vertical in local axes, eq. (13)
        steps, batch = 0, _BATCH_FIRST
        while not supp.all() and steps < _MAX_SECTION_STEPS:
            free = ~supp
            k = np.arange(1.0, batch + 1.0)[:, None]
            # eq. (14) with the body coming down: Ol_z,f = Ol_z,i - Step.
            pos = self.pos - (STEP * body_down) * k * _E_Z
            # eq. (13): f(j)_f = f(j)_i + GoUp(j) * Step * z.
            f = self.local()[None] + (k[:, :, None] * STEP) * (GoUp[:, None] * z_loc)
            # Supported feet stay where they are in the world.
            f[:, supp] = to_local(pos, self.rot, self.feet[supp][None])
            ang, ok = self._angles(f)
            feet = self._world(pos, f, supp)
            floor_free = self.floor(feet[:, free])
            # F_z(j) <= Z_G = Floor(F(j)): the lifted foot reaches the ground.
            touch = feet[:, free, 2] <= floor_free + GROUND_TOL
            supp_bad = (~ok[:, supp] & (GoUp[supp] != 0)).any(axis=1)
            free_bad = ~ok[:, free]
            e = _first(supp_bad | touch.any(axis=1) | free_bad.any(axis=1))
            self.record("lower", pos[:e], self.rot, feet[:e], ang[:e], supp)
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
            f_e = to_local(pos_e, self.rot, feet_e)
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
            self.record("lower", pos_e[None], self.rot, feet_e[None], ang_e[None], supp)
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
        # eq. (16) with a heading (PTINTO.md section 7): X = N_z h - (h . N) Z normalised,
        # h the run's heading's horizontal unit vector; at heading 0, (N_z, 0, -N_x).
        h = np.array([math.cos(self.heading), math.sin(self.heading), 0.0])
        x_vec = n_vec[2] * h - float(h @ n_vec) * _E_Z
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
        # fixed in the world: f = B_k^T (F - Ol).
        f = to_local(self.pos, rot, self.feet[None])
        ang, ok = self._angles(f)
        # The first inadmissible turn leaves the robot where it was and ends the section.
        e = _first(~ok.all(axis=1))
        pos = np.broadcast_to(self.pos, (e, 3)).copy()
        feet_rows = np.broadcast_to(self.feet, (e, 6, 3)).copy()
        self.record("angles", pos, rot[:e], feet_rows, ang[:e], self.supp)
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
        f = to_local(pos, self.rot, self.feet[None])
        ang, ok = self._angles(f)
        e = _first(~ok.all(axis=1))
        feet_rows = np.broadcast_to(self.feet, (e, 6, 3)).copy()
        self.record("height", pos[:e], self.rot, feet_rows, ang[:e], self.supp)
        return e
