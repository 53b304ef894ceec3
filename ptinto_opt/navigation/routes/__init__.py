"""Routes around what the robot cannot climb: the coarse route a walker
follows, and the benchmark's reference shortest clear path (docs/routes.md)."""

from __future__ import annotations

from ptinto_opt.navigation.routes.plan import RouteParams, plan_route
from ptinto_opt.navigation.routes.reference import shortest_clear_length
from ptinto_opt.navigation.routes.route import Route

__all__ = ["Route", "RouteParams", "plan_route", "shortest_clear_length"]
