"""Routes around what the robot cannot climb (issue 12): the coarse route a walker
follows, and the benchmark's reference shortest clear path (docs/routes.md)."""

from __future__ import annotations

from .plan import RouteParams, plan_route
from .reference import shortest_clear_length
from .route import Route

__all__ = ["Route", "RouteParams", "plan_route", "shortest_clear_length"]
