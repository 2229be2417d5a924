"""Figures of a run: the paper's Fig. 2 and 3, a top view, the task error and clearances.

Matplotlib is imported lazily (with the Agg backend), so the core never needs it.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import DependencyError
from .geometry.obstacles import Obstacle, ScannedObstacle
from .sim.result import SimulationResult


def pyplot():
    """matplotlib.pyplot with the Agg backend, or a DependencyError with the install hint."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover
        raise DependencyError("plots need matplotlib: pip install matplotlib") from exc
    return plt


def clip_caption(peak: float) -> str:
    """The note of a torque plot whose axis is clipped: the peak to three significant digits (0.26, not 0)."""
    return f"clipped: peak |tau| = {peak:.3g} N m"


def _torques(result: SimulationResult, cols: Sequence[int], labels: Sequence[str], title: str, path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    for c, label in zip(cols, labels, strict=True):
        ax.plot(result.t, result.tau[:, c], label=label, lw=1.2)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("torque [N m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    peak = np.max(np.abs(result.tau[:, cols]))
    typical = np.percentile(np.abs(result.tau[:, cols]), 99)
    if peak > 5 * typical > 0:  # short repulsion spikes: show the bulk, say where the peak is
        ax.set_ylim(-2 * typical, 2 * typical)
        ax.text(0.99, 0.02, clip_caption(peak), transform=ax.transAxes, ha="right", fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def wheel_torques(result: SimulationResult, path: str | Path) -> Path:
    """Fig. 2: tau_r and tau_l against t."""
    return _torques(result, (0, 1), (r"$\tau_r$ (right)", r"$\tau_l$ (left)"), "Wheel torques (paper Fig. 2)", Path(path))


def link_torques(result: SimulationResult, path: str | Path) -> Path:
    """Fig. 3: the joint torques (tau_1, tau_2, tau_3 for the paper robot) against t."""
    cols = tuple(range(2, result.tau.shape[1]))
    if len(cols) == 3 and tuple(result.tau_names[2:]) in ((), ("theta1", "theta2", "theta3")):
        return _torques(result, cols, (r"$\tau_1$", r"$\tau_2$", r"$\tau_3$"), "Link torques (paper Fig. 3)", Path(path))
    labels = result.tau_names[2:] if len(result.tau_names) == result.tau.shape[1] else tuple(f"tau{c}" for c in cols)
    return _torques(result, cols, labels, "Joint efforts [N m, or N for prismatic joints]", Path(path))


#: up to this many obstacles the top view's legend names each; more are listed by kind, with their count
NAMED_OBSTACLES = 6


def _draw_obstacle(ax, obs: Obstacle, label: str | None, named: bool) -> None:
    """``label``: the legend's entry for this obstacle (None: none, another of its kind has it); ``named``: it is its name."""
    if isinstance(obs, ScannedObstacle):
        outline = None if label is None else f"{obs.source.name or label if named else label} (unseen outline)"
        _draw_obstacle_outline(ax, obs.source, seen=False, label=outline)
        ax.scatter(obs.points[:, 0], obs.points[:, 1], s=2, c="crimson", label=None if label is None else f"{label}: seen points", zorder=3)
        return
    _draw_obstacle_outline(ax, obs, seen=True, label=label)


def obstacle_labels(obstacles: Sequence[Obstacle]) -> list[str | None]:
    """Each obstacle's legend entry: its name when there are few, else one entry per kind ("box (12)") on its first."""
    if len(obstacles) <= NAMED_OBSTACLES:
        return [o.name or f"obstacles[{i}]" for i, o in enumerate(obstacles)]
    kinds = [f"scanned {type(o.source).__name__.lower()}" if isinstance(o, ScannedObstacle) else type(o).__name__.lower() for o in obstacles]
    counts = Counter(kinds)
    seen: set[str] = set()
    out: list[str | None] = []
    for k in kinds:
        out.append(None if k in seen else f"{k} ({counts[k]})")
        seen.add(k)
    return out


def _draw_obstacle_outline(ax, obs: Obstacle, seen: bool, label: str | None) -> None:
    import matplotlib.patches as mp

    style: dict[str, Any] = dict(fc="0.6" if seen else "none", ec="0.3", lw=1.0, ls="-" if seen else "--", alpha=0.8)
    outline = obs.drawing().outline
    if len(outline) >= 3:
        ax.add_patch(mp.Polygon(outline, closed=True, label=label, **style))
    else:
        ax.plot(outline[:, 0], outline[:, 1], color="0.3", lw=2.0, label=label)


def top_view(
    result: SimulationResult, obstacles: Sequence[Obstacle], path: str | Path,
    ee_row: int | None = 0, base_row: int | None = 3, title: str = "Top view",
) -> Path:  # fmt: skip
    """The paths of the end effector (rows ``ee_row``, +1 of X), of the base point (``base_row``, +1) and of P."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 6), constrained_layout=True)
    for obs, label in zip(obstacles, obstacle_labels(obstacles), strict=True):
        _draw_obstacle(ax, obs, label, named=len(obstacles) <= NAMED_OBSTACLES)
    P = result.q[:, :2]
    if ee_row is not None:
        ax.plot(result.X[:, ee_row], result.X[:, ee_row + 1], color="tab:orange", lw=1.5, label="end effector")
    if base_row is not None:
        ax.plot(result.X[:, base_row], result.X[:, base_row + 1], color="tab:blue", lw=1.5, label="base output point")
    ax.plot(P[:, 0], P[:, 1], color="tab:blue", lw=0.8, ls=":", label="axle midpoint P")
    ax.plot(*P[0], "o", color="tab:blue", ms=6, label="start")
    if result.X_d is not None:
        if ee_row is not None:
            ax.plot(*result.X_d[ee_row : ee_row + 2], "*", color="tab:orange", ms=12, label="goal of the end effector")
        if base_row is not None:
            ax.plot(*result.X_d[base_row : base_row + 2], "*", color="tab:blue", ms=12, label="goal of base")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (world)")
    ax.set_ylabel("y [m] (world)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.legend(fontsize=7, loc="outside right upper")  # beside the axes: it hides nothing of the scene
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)


#: how many obstacles the clearance plot and the terminal summary name one by one (the nearest); all are in summary.json
NEAREST = 5


def nearest_obstacles(clearance: np.ndarray, n: int = NEAREST) -> list[int]:
    """The columns of ``clearance`` (steps, obstacles) [m] to show one by one, nearest first.

    All of them if there are at most ``n``; else the ``n`` whose least clearance over the run is smallest
    (a NaN column counts as far).
    """
    if clearance.ndim != 2 or clearance.shape[1] <= n:
        return list(range(clearance.shape[1] if clearance.ndim == 2 else 0))
    least = np.nan_to_num(np.min(clearance, axis=0) if len(clearance) else np.zeros(clearance.shape[1]), nan=np.inf)
    return [int(i) for i in np.argsort(least, kind="stable")[:n]]


def task_error_and_clearance(result: SimulationResult, path: str | Path) -> Path:
    """|X - X_d|, the clearance (per obstacle, or the least and the nearest few) and sigma_min(J) against t."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True, constrained_layout=True)
    axes[0].semilogy(result.t, result.task_error, color="k")
    axes[0].axhline(0.01, color="tab:green", ls="--", lw=0.8, label="1 cm")
    axes[0].set_ylabel(r"$\|X - X_d\|$ [m]")
    axes[0].legend()
    shown = nearest_obstacles(result.clearance)
    if len(shown) < len(result.obstacle_names):  # many: the least over all of them, and the nearest few
        axes[1].plot(result.t, np.min(result.clearance, axis=1), color="k", lw=1.5, label=f"least over all {len(result.obstacle_names)}")
    for i in shown:
        axes[1].plot(result.t, result.clearance[:, i], lw=0.9 if len(shown) < len(result.obstacle_names) else 1.5,
                     label=result.obstacle_names[i])  # fmt: skip
    axes[1].axhline(0.0, color="r", lw=0.8)
    axes[1].set_ylabel("clearance [m]")
    if result.obstacle_names:
        axes[1].legend()
        top = np.percentile(result.clearance[:, shown], 95)  # the curves drawn, not the far obstacles
        axes[1].set_ylim(-0.05, max(top, 0.5))
    axes[2].semilogy(result.t, result.sigma_min, color="tab:purple")
    axes[2].set_ylabel(r"$\sigma_{min}(J)$")
    axes[2].set_xlabel("time t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title("Task error, clearance and conditioning")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
