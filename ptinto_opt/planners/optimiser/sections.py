"""Section stages: the paper's five movement sections as pieces of an NLP. Each builder
declares its end-pose variables with their rules, constrains angles and stability (and, in
a solid problem, each obstacle slot's tibia clearance) at path samples, records how its end
decodes into a Knot, and returns the end pose, so stages chain by construction
(:mod:`.section_problem` makes one section a problem alone).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ptinto_opt.planners.optimiser.densify import Knot
from ptinto_opt.planners.optimiser.legik import LegInverse
from ptinto_opt.planners.optimiser.obstacles import clearance_function, obstacle_parameters
from ptinto_opt.planners.optimiser.setting import PaceSetting
from ptinto_opt.planners.optimiser.solvers import NLPBuilder, Problem, Solution
from ptinto_opt.planners.optimiser.statics_terms import PaceStatics
from ptinto_opt.planners.optimiser.support import polygon_margins
from ptinto_opt.planners.optimiser.swing_sets import ALL_LEGS
from ptinto_opt.planners.optimiser.symbolic import SymbolicKinematics, rot_rpy
from ptinto_opt.planners.optimiser.variables import (
    ATTITUDE,
    POINT,
    SCALAR,
    YAW,
    Param,
    Var,
    ground_points,
    heights,
    points,
)
from ptinto_opt.robot.geometry import PTINTO

SECTION_KINDS = ("raise", "progress", "lower", "angles", "height")
START_BODY = "start/body"  # the parameter of the start's body centre


def landing_group(stage: str) -> str:
    """The name of a progress stage's landing points."""
    return f"{stage}/landing_xy"

GROUP_KINDS = ("angles", "stability", "force", "solid")


@dataclass(frozen=True)
class Pose:
    """A symbolic robot pose: body centre [m], roll, pitch and yaw [rad] (B = Rz Ry Rx),
    feet (3x6 world) [m]."""

    body: ca.SX
    roll: ca.SX
    pitch: ca.SX
    feet: ca.SX
    yaw: ca.SX | float  # 0.0 where the formulation has no heading

    @property
    def rot(self) -> ca.SX:
        return rot_rpy(self.roll, self.pitch, self.yaw)

    @property
    def attitude(self) -> ca.SX:
        """(roll, pitch), and the yaw where it is not the constant 0."""
        if isinstance(self.yaw, float):
            return ca.vertcat(self.roll, self.pitch)
        return ca.vertcat(self.roll, self.pitch, self.yaw)


@dataclass(frozen=True)
class Group:
    """A constraint group's rules: the 18 angles in Table I (``kind`` "angles"), the
    stability margins (``"stability"``), the hip and knee actuator forces (``"force"``) or
    the obstacle slots' tibia clearances (``"solid"``) of one sample; ``lookahead``: a
    look-ahead's."""

    kind: str
    lookahead: bool

    def __post_init__(self) -> None:
        if self.kind not in GROUP_KINDS:
            raise ValueError(f"unknown constraint group kind {self.kind!r}")


@dataclass(frozen=True)
class Stage:
    """A declared stage: its section, and its end knot from the solution and the start."""

    section: str
    decode: Callable[[Knot, Solution, PaceSetting], Knot]


class StageContext:
    """What every stage needs: the NLP being declared, kinematics, sample count; it
    collects the stages declared, in order.

    Every path sample is constrained through one function of the pose,
    :attr:`sample_function` (its angles and stability margins), and with
    ``obstacle_slots`` through :attr:`clearance_function` (each slot's tibia clearance
    from its box: slots, legs and boxes declared as parameters).
    """

    def __init__(self, nlp: NLPBuilder, kin: SymbolicKinematics, ik: LegInverse,
                 samples: int, statics: bool = False, heading: bool = False,
                 turning: bool = False, obstacle_slots: int = 0, sharpness: float = 300.0):
        self.nlp = nlp
        self.heading = heading or turning  # the start's yaw a parameter, not 0
        self.turning = turning  # the progress stage turns the body about its Lz
        self.kin = kin
        self.ik = ik
        self.samples = samples
        self.stages: list[Stage] = []
        # The 18 angles at the latest constrained sample: after a stage, its end angles.
        self.last_angles: ca.SX | None = None
        self.sample_function = _sample_function(kin, ik, self.heading)
        self._polygon_functions: dict[int, ca.Function] = {}  # by corners, beyond three
        self.statics = (PaceStatics(nlp, kin, ik, polygon_margins, self.heading)
                        if statics else None)
        self.obstacle_slots = obstacle_slots
        self.boxes: ca.SX | None = None
        if obstacle_slots:
            self.boxes = obstacle_parameters(nlp, obstacle_slots)
            self.clearance_function = clearance_function(ik, self.heading, obstacle_slots,
                                                          sharpness)

    def constrain_pose(self, name: str, pose: Pose, support: ca.SX, look: bool = False,
                       supported: tuple[int, ...] = ALL_LEGS) -> ca.SX:
        """Angle-range and stability constraints of one path sample (and in the statics
        variant its actuator forces); returns its angles.

        ``support`` is the 3xk world positions (columns) of the k feet (3 to 5) whose
        polygon, taken in that order, the CoM keeps inside (:func:`polygon_margins`);
        ``supported``: the legs standing (they carry the weight); ``look``: a sample of
        the look-ahead (its constraints may be dropped per solve).
        """
        rp = pose.attitude
        if self.statics is None:
            ang, margins = self.pose_function(support.shape[1])(pose.body, rp, pose.feet,
                                                                support[:2, :])
        else:
            ang, margins, forces = self.statics.sample(pose.body, rp, pose.feet,
                                                       support[:2, :], supported, look)
            # Left out of the fast solver's Hessian, as the margins are.
            self.nlp.constrain(f"{name}/force", forces, Group("force", look),
                               in_hessian=False)
        if self.boxes is not None:
            clear = self.clearance_function(pose.body, rp, pose.feet, self.boxes)
            # Curvature left out like the stability margins': a switched-off slot's row
            # would cost the fast Hessian as much as a used one's.
            self.nlp.constrain(f"{name}/solid", clear, Group("solid", look), in_hessian=False)
        self.last_angles = ang
        self.nlp.constrain(f"{name}/angles", ang, Group("angles", look))
        # Their curvature (the CoM's second derivatives through every leg's inverse
        # geometry) is most of the Hessian's code and is left out of the fast solver's:
        # the solve converges to the same tolerances without it.
        self.nlp.constrain(f"{name}/stability", margins, Group("stability", look),
                           in_hessian=False)
        return ang

    def pose_function(self, corners: int) -> ca.Function:
        """The function of one sample's angles and stability margins whose support polygon
        has ``corners`` corners (:attr:`sample_function` for a tripod's triangle)."""
        if corners == 3:
            return self.sample_function
        if corners not in self._polygon_functions:
            self._polygon_functions[corners] = _sample_function(self.kin, self.ik,
                                                                self.heading, corners)
        return self._polygon_functions[corners]

    def log_start(self, start: Pose) -> None:
        """The start pose (six feet down) is the first sample of the pace's work."""
        if self.statics is not None:
            self.statics.sample(start.body, start.attitude, start.feet,
                                start.feet[:2, :3], ALL_LEGS, False)

    def start_pose(self) -> Pose:
        """The start pose as parameters (``start/body``, ``start/roll_pitch``,
        ``start/yaw``, ``start/feet`` (18, world, leg-major)), set from the setting's start
        knot."""
        nlp = self.nlp
        body = nlp.parameter(START_BODY, 3, Param(POINT, lambda s: s.start.body))
        rp = nlp.parameter("start/roll_pitch", 2,
                           Param(ATTITUDE, lambda s: [s.start.roll, s.start.pitch]))
        feet = nlp.parameter("start/feet", 18, Param(points(tuple(range(6))),
                                                    lambda s: s.start.feet))
        yaw = (nlp.parameter("start/yaw", 1, Param(YAW, lambda s: s.start.yaw))
               if self.heading else 0.0)
        return Pose(body, rp[0], rp[1], ca.reshape(feet, 3, 6), yaw)

    def landing_tops(self, swing: tuple[int, ...]) -> ca.SX:
        """The swing feet's landing block tops, ``land/top`` (a parameter) [m]."""
        return self.nlp.parameter("land/top", len(swing), Param(
            heights(swing), lambda s: [ld.top for ld in s.landings]))


def _sample_function(kin: SymbolicKinematics, ik: LegInverse, heading: bool,
                     corners: int = 3) -> ca.Function:
    """(body [m] (3), roll-pitch [rad] (2; and yaw (3) with a ``heading``), feet 3x6 world
    [m], support 2xk world [m], k = ``corners``) -> (18 angles [rad], k stability margins
    [m]) of one pose."""
    body, rp = ca.SX.sym("body", 3), ca.SX.sym("rp", 2 + heading)
    feet, support = ca.SX.sym("feet", 3, 6), ca.SX.sym("support", 2, corners)
    rot, ang = ik.pose_angles(body, rp, feet)
    com = body + ca.mtimes(rot, kin.com_local(ang))
    name = "pose_sample" if corners == 3 else f"pose_sample_{corners}"
    return ca.Function(name, [body, rp, feet, support],
                       [ang, polygon_margins(com[:2], support)])


def mid_range_cost(angles: ca.SX, geo=PTINTO) -> ca.SX:
    """Sum of squared distances of the 18 angles from mid-range, in half-ranges."""
    mid = np.tile(geo.mid_angles, 6)
    half = np.tile(geo.half_range, 6)
    return ca.sumsqr((angles - mid) / half)


def _lerp(a, b, t: float):
    return a + t * (b - a)


def linear_stage(ctx: StageContext, name: str, start: Pose, body_end: ca.SX,
                 feet_end: ca.SX, support: ca.SX, supported: tuple[int, ...],
                 look: bool = False, yaw_end: ca.SX | None = None) -> Pose:
    """Straight-line body and feet from ``start`` to the end, standing on the legs
    ``supported``; roll and pitch kept, the yaw linear to ``yaw_end`` (None: kept)
    (``look``: a look-ahead stage)."""
    turn = yaw_end is not None
    end = Pose(body_end, start.roll, start.pitch, feet_end, yaw_end if turn else start.yaw)
    for k in range(1, ctx.samples + 1):
        t = k / ctx.samples
        sample = Pose(_lerp(start.body, body_end, t), start.roll, start.pitch,
                      _lerp(start.feet, feet_end, t),
                      _lerp(start.yaw, yaw_end, t) if turn else start.yaw)
        ctx.constrain_pose(f"{name}/{k}", sample, support, look, supported)
    return end


def _stance(swing: tuple[int, ...]) -> tuple[int, ...]:
    return tuple(j for j in ALL_LEGS if j not in swing)


def _with_swing(feet: ca.SX, swing: tuple[int, ...], columns: list[ca.SX]) -> ca.SX:
    cols = [feet[:, j] for j in range(6)]
    for j, c in zip(swing, columns, strict=True):
        cols[j] = c
    return ca.horzcat(*cols)


def ahead(s: PaceSetting) -> np.ndarray:
    """The initial guess of a body position after the start: ``guess_advance`` along the
    pace's direction."""
    d = s.direction
    return s.start.body + [s.guess_advance * d[0], s.guess_advance * d[1], 0]


def _swing_feet(prev: Knot, swing: tuple[int, ...], axes: slice, values) -> np.ndarray:
    feet = prev.feet.copy()
    feet[list(swing), axes] = np.reshape(values, (len(swing), -1))
    return feet


def raise_stage(ctx: StageContext, name: str, start: Pose, swing: tuple[int, ...],
                support: ca.SX) -> tuple[Pose, ca.SX, ca.SX]:
    """Raise: the swing feet go straight up to heights ``lift_z`` while the body moves.

    Variables: ``{name}/body`` (3) [m], ``{name}/lift_z`` (one per swing foot) world
    heights [m], bounded from each landing's least swing height up by ``max_swing_rise``.
    """
    body = ctx.nlp.variable(f"{name}/body", 3, Var(POINT, lambda s: s.start.body))
    lift = ctx.nlp.variable(f"{name}/lift_z", len(swing), Var(
        heights(swing), lambda s: [ld.min_lift_z + 0.02 for ld in s.landings],  # inside
        lambda s: ([ld.min_lift_z for ld in s.landings],
                   [ld.min_lift_z + s.limits.max_swing_rise for ld in s.landings])))
    cols = [ca.vertcat(start.feet[0, j], start.feet[1, j], lift[i])
            for i, j in enumerate(swing)]
    end = linear_stage(ctx, name, start, body, _with_swing(start.feet, swing, cols), support,
                       _stance(swing))
    ctx.stages.append(Stage("raise", lambda k, sol, s: Knot(
        sol[f"{name}/body"], k.roll, k.pitch,
        _swing_feet(k, swing, slice(2, 3), sol[f"{name}/lift_z"]), k.yaw)))
    return end, body, lift


def progress_stage(ctx: StageContext, name: str, start: Pose, swing: tuple[int, ...],
                   support: ca.SX) -> tuple[Pose, ca.SX, ca.SX]:
    """Progress: the body moves, the swing feet travel level to above their landing; in
    a turning context the body also yaws, linearly, to ``{name}/yaw``.

    Variables: ``{name}/body`` (3) [m], ``{name}/landing_xy`` (2 per swing foot) [m],
    bounded by the landing boxes; turning: ``{name}/yaw`` [rad], bounded per solve
    between the start's yaw and the pace's turn target.
    """
    body = ctx.nlp.variable(f"{name}/body", 3, Var(POINT, ahead))
    land = ctx.nlp.variable(landing_group(name), 2 * len(swing), Var(
        ground_points(swing), lambda s: np.clip(s.guessed_landing().ravel(), *s.boxes()),
        lambda s: s.boxes()))
    cols = [ca.vertcat(land[2 * i], land[2 * i + 1], start.feet[2, j])
            for i, j in enumerate(swing)]
    yaw = None
    if ctx.turning:
        yaw = ctx.nlp.variable(f"{name}/yaw", 1, Var(
            YAW, lambda s: [s.yaw_guess()], lambda s: s.yaw_bounds()))
    end = linear_stage(ctx, name, start, body, _with_swing(start.feet, swing, cols), support,
                       _stance(swing), yaw_end=yaw)

    def decode(k: Knot, sol: Solution, s: PaceSetting) -> Knot:
        yaw_end = float(sol[f"{name}/yaw"][0]) if ctx.turning else k.yaw
        return Knot(sol[f"{name}/body"], k.roll, k.pitch,
                    _swing_feet(k, swing, slice(0, 2), sol[landing_group(name)]), yaw_end)

    ctx.stages.append(Stage("progress", decode))
    return end, body, land


def lower_stage(ctx: StageContext, name: str, start: Pose, swing: tuple[int, ...],
                support: ca.SX, top: ca.SX) -> tuple[Pose, ca.SX]:
    """Lower: the swing feet go straight down onto their block tops ``top`` (a parameter).

    Variables: ``{name}/body`` (3) [m]; with a heading, bounded by the pace's body box.
    """
    body = ctx.nlp.variable(f"{name}/body", 3, Var(
        POINT, ahead, (lambda s: s.body_bounds()) if ctx.heading else None))
    cols = [ca.vertcat(start.feet[0, j], start.feet[1, j], top[i]) for i, j in enumerate(swing)]
    end = linear_stage(ctx, name, start, body, _with_swing(start.feet, swing, cols), support,
                       _stance(swing))
    ctx.stages.append(Stage("lower", lambda k, sol, s: Knot(
        sol[f"{name}/body"], k.roll, k.pitch,
        _swing_feet(k, swing, slice(2, 3), [ld.top for ld in s.landings]), k.yaw)))
    return end, body


def angles_stage(ctx: StageContext, name: str, start: Pose, support: ca.SX
                 ) -> tuple[Pose, ca.SX]:
    """Adapt angles: the body turns about its centre to a new roll and pitch, feet fixed.

    Variables: ``{name}/roll_pitch`` (2) [rad], bounded by ``max_tilt``.
    """
    rp = ctx.nlp.variable(f"{name}/roll_pitch", 2, Var(
        ATTITUDE, lambda s: [s.start.roll, s.start.pitch],
        lambda s: (-s.limits.max_tilt, s.limits.max_tilt)))
    n = max(1, ctx.samples // 2)
    for k in range(1, n + 1):
        t = k / n
        sample = Pose(start.body, _lerp(start.roll, rp[0], t), _lerp(start.pitch, rp[1], t),
                      start.feet, start.yaw)
        ctx.constrain_pose(f"{name}/{k}", sample, support)

    def decode(k: Knot, sol: Solution, s: PaceSetting) -> Knot:
        v = sol[f"{name}/roll_pitch"]
        return Knot(k.body, float(v[0]), float(v[1]), k.feet, k.yaw)

    ctx.stages.append(Stage("angles", decode))
    return Pose(start.body, rp[0], rp[1], start.feet, start.yaw), rp


def height_stage(ctx: StageContext, name: str, start: Pose, support: ca.SX
                 ) -> tuple[Pose, ca.SX]:
    """Relocate height: the body moves along its own z axis (Lz), feet fixed.

    Variables: ``{name}/dz`` (1) [m], bounded by ``max_height_move``.
    """
    dz = ctx.nlp.variable(f"{name}/dz", 1, Var(
        SCALAR, lambda s: 0.0, lambda s: (-s.limits.max_height_move, s.limits.max_height_move)))
    body_end = start.body + dz * start.rot[:, 2]
    n = max(1, ctx.samples // 2)
    for k in range(1, n + 1):
        t = k / n
        sample = Pose(_lerp(start.body, body_end, t), start.roll, start.pitch, start.feet,
                      start.yaw)
        ctx.constrain_pose(f"{name}/{k}", sample, support)
    ctx.stages.append(Stage("height", lambda k, sol, s: Knot(
        k.body + float(sol[f"{name}/dz"][0]) * k.rot[:, 2], k.roll, k.pitch, k.feet,
        k.yaw)))
    return Pose(body_end, start.roll, start.pitch, start.feet, start.yaw), dz


def set_limits(problem: Problem, angle_margin: float, stability_margin: float,
               lookahead: bool = True, max_force: float | None = None, geo=PTINTO,
               obstacle_margin: float = 0.0, obstacles: np.ndarray | None = None) -> None:
    """Per-solve bounds of every constraint group declared by the stages: angles inside
    Table I by ``angle_margin``, stability margins of at least ``stability_margin``,
    actuator forces within +-``max_force`` (None: free), clearances of at least
    ``obstacle_margin`` in the slots ``obstacles`` says are used (the others unbounded, so
    the method drops them); the look-ahead's unbounded unless ``lookahead``."""
    lo = np.tile(np.asarray(geo.angle_min) + angle_margin, 6)
    hi = np.tile(np.asarray(geo.angle_max) - angle_margin, 6)
    force = np.inf if max_force is None else max_force
    bounds = {"angles": (lo, hi), "stability": (stability_margin, np.inf),
              "force": (-force, force)}
    if obstacles is not None:
        bounds["solid"] = (np.where(obstacles, obstacle_margin, -np.inf), np.inf)
    for name, rule in problem.g_rules.items():
        if rule.lookahead and not lookahead:
            problem.bound_constraint(name, -np.inf, np.inf)
        else:
            problem.bound_constraint(name, *bounds[rule.kind])
