"""Pictures of PTINTO.md section 8's statics: ground-force arrows at the feet in the views,
``forces.png`` (one run's actuator loads and cumulative work along the run) and
``compare_forces.png`` (the compared runs' largest loads and work)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from ptinto_opt.robot.trajectory import STEPS_PER_SECOND, Trajectory  # noqa: E402
from ptinto_opt.statics.work import recorded_step_work  # noqa: E402
from ptinto_opt.viz.draw import PLANES  # noqa: E402
from ptinto_opt.viz.output import save_figure  # noqa: E402

ARROW_M_PER_N = 0.5 / 1000.0  # a ground force's arrow: 0.5 m per 1000 N
ARROW_COLOUR = "#8b0000"  # dark red: the hip actuators are red
LEG_COLOURS = plt.get_cmap("tab10").colors[:6]


def draw_force_arrows(ax, plane: str, feet: np.ndarray, forces: np.ndarray,
                      supp: np.ndarray) -> None:
    """The ground force on each supported foot as an arrow from its centre, projected on
    ``plane`` (one of :data:`~ptinto_opt.viz.draw.PLANES`; :data:`ARROW_M_PER_N`); in the
    top view, where the forces point mostly up, each arrow shows the horizontal part and
    a label f_z."""
    i, j = PLANES[plane]
    on = np.flatnonzero(supp)
    if not len(on):
        return
    ax.quiver(feet[on, i], feet[on, j], forces[on, i] * ARROW_M_PER_N,
              forces[on, j] * ARROW_M_PER_N, angles="xy", scale_units="xy", scale=1.0,
              color=ARROW_COLOUR, width=0.006, zorder=12)
    if plane == "top":
        for k in on:
            ax.annotate(f"{forces[k, 2]:.0f} N", feet[k, :2], xytext=(6, -12),
                        textcoords="offset points", fontsize=7, color=ARROW_COLOUR,
                        zorder=12)


def draw_force_arrows_3d(ax, feet: np.ndarray, forces: np.ndarray, supp: np.ndarray
                         ) -> None:
    """The ground force on each supported foot as a 3-D arrow from its centre."""
    on = np.flatnonzero(supp)
    if len(on):
        f = forces[on] * ARROW_M_PER_N
        ax.quiver(feet[on, 0], feet[on, 1], feet[on, 2], f[:, 0], f[:, 1], f[:, 2],
                  color=ARROW_COLOUR, linewidth=2.2, arrow_length_ratio=0.15, zorder=20)


def force_handle() -> Line2D:
    """The legend entry of the force arrows."""
    return Line2D([], [], color=ARROW_COLOUR, lw=2.0, marker=">", ms=6,
                  label=f"ground force on a foot, {1000 * ARROW_M_PER_N:.1f} m per 1000 N "
                        "(top: horizontal part, f_z)")


def cumulative_work(traj: Trajectory) -> np.ndarray:
    """Actuator work done up to each row [J], (N,), from the recorded loads."""
    return np.concatenate([[0.0], np.cumsum(recorded_step_work(traj))])


def plot_forces(traj: Trajectory, out: Path, title: str = "") -> Path:
    """``forces.png``: each leg's hip and knee actuator forces and A1 torque, and the
    cumulative actuator work, against time."""
    t = np.arange(len(traj)) / STEPS_PER_SECOND
    fig, axes = plt.subplots(4, 1, figsize=(12, 11), sharex=True, layout="constrained")
    try:
        series = [(traj.hip_force, "hip actuator force [N]", "+: pushes its ends apart"),
                  (traj.knee_force, "knee actuator force [N]", "+: pushes its ends apart"),
                  (traj.a1_torque, "A1 motor torque [N m]", "+: towards +A1")]
        for ax, (values, label, sign) in zip(axes, series, strict=False):
            for leg in range(6):
                ax.plot(t, values[:, leg], color=LEG_COLOURS[leg], lw=0.9,
                        label=f"leg {leg + 1}")
            ax.axhline(0.0, color="k", lw=0.6)
            peak = float(np.abs(values).max())
            ax.set_ylabel(label)
            ax.set_title(f"{label.split(' [')[0]}: largest |value| {peak:.0f} ({sign})",
                         fontsize=9)
            ax.grid(True, lw=0.3, alpha=0.5)
        axes[0].legend(fontsize=8, ncol=6, loc="upper right")
        work = cumulative_work(traj)
        axes[3].plot(t, work / 1000.0, color="k", lw=1.4)
        axes[3].set_ylabel("cumulative work [kJ]")
        axes[3].set_title(f"actuator work (sum of |F_mean dl| and |tau_mean dA1|): "
                          f"{work[-1]:.0f} J in all", fontsize=9)
        axes[3].set_xlabel(f"time t [s]  (row / {STEPS_PER_SECOND:g})")
        axes[3].grid(True, lw=0.3, alpha=0.5)
        fig.suptitle(title or "Actuator loads along the run (PTINTO.md section 8)")
        return save_figure(fig, out)
    finally:
        plt.close(fig)


def plot_compare_forces(runs: dict[str, Trajectory], colours: dict, out: Path,
                        cost_of_transport: dict[str, float | None] | None = None) -> Path:
    """``compare_forces.png``: for each run the largest hip and knee force and A1 torque
    over the six legs, and the cumulative work, against time; the work's legend names
    each run's cost of transport where ``cost_of_transport`` gives it."""
    cot = cost_of_transport or {}
    fig, axes = plt.subplots(4, 1, figsize=(12, 11), sharex=True, layout="constrained")
    try:
        rows = [("hip_force", "largest |hip force| [N]"),
                ("knee_force", "largest |knee force| [N]"),
                ("a1_torque", "largest |A1 torque| [N m]")]
        for name, traj in runs.items():
            t = np.arange(len(traj)) / STEPS_PER_SECOND
            for ax, (field, _) in zip(axes, rows, strict=False):
                values = np.abs(getattr(traj, field)).max(axis=1)
                ax.plot(t, values, color=colours[name], lw=1.0,
                        label=f"{name}: peak {values.max():.0f}")
            work = cumulative_work(traj)
            of = "" if name not in cot else (
                ", cost of transport -" if cot[name] is None else
                f", cost of transport {cot[name]:.3f}")
            axes[3].plot(t, work / 1000.0, color=colours[name], lw=1.4,
                         label=f"{name}: {work[-1] / 1000:.2f} kJ{of}")
        for ax, (_, label) in zip(axes, [*rows, (None, "cumulative work [kJ]")],
                                  strict=True):
            ax.set_ylabel(label)
            ax.legend(fontsize=8)
            ax.grid(True, lw=0.3, alpha=0.5)
        axes[3].set_xlabel(f"time t [s]  (row / {STEPS_PER_SECOND:g})")
        fig.suptitle("Actuator loads and work (PTINTO.md section 8), the largest of the six "
                     "legs at each state")
        return save_figure(fig, out)
    finally:
        plt.close(fig)
