"""The kinematic stride limit: admissible at fine sampling, and (locally) maximal."""

from __future__ import annotations

import numpy as np
import pytest

from ptinto_opt.planners.optimiser.stride_limit import (
    StrideLimit,
    kinematic_stride_limit,
    leg_runs_on_line,
    max_leg_range,
)
from ptinto_opt.robot.geometry import DEG, PTINTO, admissible, angles_from_feet_local


@pytest.fixture(scope="module")
def lim() -> StrideLimit:
    return kinematic_stride_limit(PTINTO)


def _segments(lim: StrideLimit, step: float) -> np.ndarray:
    """Feet of all six legs along their stance segments, shape (n, 6, 3) [m]."""
    n = int(np.ceil(lim.stride_m / step)) + 1
    tau = np.linspace(0.0, 1.0, n)[:, None]
    x = np.asarray(lim.x_start_m)[None, :] * (1 - tau) + np.asarray(lim.x_end_m)[None, :] * tau
    feet = np.empty((n, 6, 3))
    feet[..., 0] = x
    feet[..., 1] = np.asarray(lim.y_m)[None, :]
    feet[..., 2] = -lim.body_height_m
    return feet


def _check_admissible(lim: StrideLimit, margin: float = 0.0) -> None:
    feet = _segments(lim, 0.5e-3)
    angles = angles_from_feet_local(feet)
    assert admissible(angles, margin=margin).all()
    np.testing.assert_allclose(angles[0], lim.angles_start_rad, atol=1e-9)
    np.testing.assert_allclose(angles[-1], lim.angles_end_rad, atol=1e-9)


def test_limit_segments_admissible_at_fine_sampling(lim):
    assert lim.stride_m == pytest.approx(np.subtract(lim.x_start_m, lim.x_end_m), abs=1e-12)
    _check_admissible(lim)
    assert all(r["success"] for r in lim.solver["starts"])
    # Every start finds the same optimum; the verification barely shrinks it.
    strides = [r["stride"] for r in lim.solver["starts"]]
    assert max(strides) - min(strides) < 1e-7
    assert 0.0 <= lim.nlp_stride_m - lim.stride_m < 1e-6


def test_limit_values(lim):
    """The reconstructed robot: about 93.1 cm at a body height of about 110.5 cm."""
    assert lim.stride_m == pytest.approx(0.9314, abs=2e-4)
    assert lim.body_height_m == pytest.approx(1.1052, abs=2e-4)
    assert lim.binding_legs == (1, 3, 4, 6)


def test_the_searchs_pace_reach_is_at_least_the_stride_limit(lim):
    """The search's estimate of the paces left never counts more than it takes."""
    from ptinto_opt.planners.optimiser.params import PACE_REACH

    assert lim.stride_m <= PACE_REACH < lim.stride_m + 0.01


def test_two_percent_longer_is_infeasible_for_a_binding_leg(lim):
    """At the found height, leg 1 has no admissible x-run 2% longer, whatever its y."""
    h = lim.body_height_m
    coarse, y = max_leg_range(0, h, y_step=4e-3, x_step=2e-3, y_span=0.4)
    fine, _ = max_leg_range(0, h, y_step=2e-4, x_step=2e-4, y_span=6e-3, y_centre=y)
    assert fine == pytest.approx(lim.stride_m, abs=1.5e-3)
    assert max(coarse, fine) + 5e-3 < 1.02 * lim.stride_m


def test_other_heights_are_no_better(lim):
    """1 cm above or below the found height, leg 1's best range is shorter."""
    for dh in (-0.01, 0.01):
        best, _ = max_leg_range(0, lim.body_height_m + dh, y_step=4e-3, x_step=2e-3,
                                y_span=0.4)
        assert best + 6e-3 < lim.stride_m


def test_margin_shrinks_the_limit(lim):
    m = kinematic_stride_limit(PTINTO, margin=1 * DEG)
    assert m.stride_m < lim.stride_m - 0.02
    _check_admissible(m, margin=1 * DEG)
    assert not admissible(angles_from_feet_local(_segments(lim, 1e-3)), margin=1 * DEG).all()


def test_middle_leg_line_can_split_in_two():
    """The admissible x-set of a middle leg is not always one interval (module docstring)."""
    runs = leg_runs_on_line(1, 0.74, 1.10)
    assert len(runs) == 2 and all(b - a < 0.05 for a, b in runs)
    assert len(leg_runs_on_line(0, 0.5862, 1.1052)) == 1
