"""The loads of PTINTO.md section 8: gravity on the body, femurs, tibias and an optional
payload, the friction coefficient, and the centre of mass they give.

The masses come from :class:`~ptinto_opt.robot.geometry.RobotGeometry` (the URDF is generated
from the same record); the payload and mu from the run's options.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ptinto_opt.errors import LoadError
from ptinto_opt.robot.geometry import PTINTO, RobotGeometry

GRAVITY = 9.81  # [m/s^2] along -Z
MAX_PAYLOAD_KG = 1000.0  # a documented sanity limit: over 4 times the robot's own mass
PAYLOAD_BOX_M = 2.0  # |x|, |y|, |z| of the payload's local point at most this [m]
MAX_MU = 10.0  # a friction coefficient beyond this is a typo, not a ground


@dataclass(frozen=True)
class Loads:
    """What the statics of one run needs besides the states.

    Attributes:
        body_mass, femur_mass, tibia_mass: [kg] (body at its centre, femur and tibia
            uniform, so their weights act at their middles).
        payload_kg: [kg] at ``payload_at`` (local frame [m]).
        mu: friction coefficient of the pyramid |f_x|, |f_y| <= mu f_z.
        g: gravity [m/s^2].
    """

    body_mass: float = PTINTO.body_mass
    femur_mass: float = PTINTO.femur_mass
    tibia_mass: float = PTINTO.tibia_mass
    payload_kg: float = 0.0
    payload_at: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mu: float = 0.5
    g: float = GRAVITY

    @classmethod
    def of(cls, geo: RobotGeometry = PTINTO, payload_kg: float = 0.0,
           payload_at: tuple[float, float, float] | None = None, mu: float = 0.5) -> Loads:
        """The loads of robot ``geo`` with a payload and mu, checked (:class:`LoadError`)."""
        at = (0.0, 0.0, 0.0) if payload_at is None else tuple(float(v) for v in payload_at)
        check_loads(payload_kg, at, mu)
        return cls(geo.body_mass, geo.femur_mass, geo.tibia_mass, float(payload_kg), at,
                   float(mu))

    @property
    def robot_mass(self) -> float:
        return self.body_mass + 6 * (self.femur_mass + self.tibia_mass)

    @property
    def total_mass(self) -> float:
        """m_total: the robot and the payload [kg]."""
        return self.robot_mass + self.payload_kg

    @property
    def weight(self) -> float:
        """m_total g [N]."""
        return self.total_mass * self.g

    def com_local(self, pts) -> np.ndarray:
        """Centre of mass in the local frame from the leg points (..., 6, 3), (..., 3) [m];
        with no payload, the robot's (``ptinto_opt.robot.model.com_from_points``)."""
        moment = pts.mass_moment(self.femur_mass, self.tibia_mass)
        if self.payload_kg:
            moment = moment + self.payload_kg * np.asarray(self.payload_at)
        return moment / self.total_mass

    def summary(self) -> dict:
        """The summary.json fields that say which loads a run's statics used."""
        return {"payload_kg": self.payload_kg, "payload_at_m": list(self.payload_at),
                "mu": self.mu}


DEFAULT_LOADS = Loads()  # PTinto's masses, no payload, mu 0.5


def check_loads(payload_kg: float, payload_at: tuple[float, ...], mu: float) -> None:
    """Raise :class:`LoadError` (one line) unless the values are physical and sane."""
    if not (isinstance(payload_kg, (int, float)) and math.isfinite(payload_kg)
            and 0.0 <= payload_kg <= MAX_PAYLOAD_KG):
        raise LoadError(f"--payload-kg must be a number from 0 to {MAX_PAYLOAD_KG:g} kg, "
                        f"got {payload_kg}")
    if len(payload_at) != 3 or not all(
            math.isfinite(v) and abs(v) <= PAYLOAD_BOX_M for v in payload_at):
        raise LoadError(f"--payload-at-m must be three finite local coordinates X,Y,Z within "
                        f"+-{PAYLOAD_BOX_M:g} m, got {','.join(str(v) for v in payload_at)}")
    if not (math.isfinite(mu) and 0.0 < mu <= MAX_MU):
        raise LoadError(f"--mu must be a friction coefficient above 0 and at most "
                        f"{MAX_MU:g}, got {mu}")


def loads_from_summary(record: dict, geo: RobotGeometry = PTINTO, source: str = "summary"
                       ) -> Loads | None:
    """The loads a summary.json record names, or None when it has no statics fields."""
    if "mu" not in record and "payload_kg" not in record:
        return None
    try:
        at = record.get("payload_at_m") or (0.0, 0.0, 0.0)
        return Loads.of(geo, float(record.get("payload_kg", 0.0)),
                        tuple(float(v) for v in at), float(record.get("mu", 0.5)))
    except (TypeError, ValueError, LoadError) as exc:
        raise LoadError(f"{source}: bad payload_kg, payload_at_m or mu ({exc})") from None
