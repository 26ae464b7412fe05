"""Figures of a world: its surfaces (with holes), rust and markers, and a trajectory over them.

Used by ``ara-sim plot`` and by the mission demo for "the trajectory on the structure". 3-D axes
(matplotlib ``mplot3d``): the structure's surfaces are not all horizontal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ara_sim.world import World


def draw_world(ax, world: World, alpha: float = 0.35) -> None:
    """Draw every surface of ``world`` on a matplotlib 3-D axis: steel faces, holes, rust, markers."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    for s in world.surfaces:
        outer = s.to_world(s.outer)
        face = Poly3DCollection(
            [outer], facecolor=np.array(s.colour) / 255.0, edgecolor="k", linewidths=0.6, alpha=alpha
        )
        ax.add_collection3d(face)
        for h in s.holes:
            ring = s.to_world(np.vstack([h, h[:1]]))
            ax.plot(ring[:, 0], ring[:, 1], ring[:, 2], color="k", linewidth=0.8)
        for patch in s.rust:
            ring = s.to_world(patch.ring)
            ax.add_collection3d(Poly3DCollection([ring], facecolor=np.array(patch.colour) / 255.0, alpha=0.8))
    for m in world.markers:
        c = m.corners_world()
        ax.add_collection3d(Poly3DCollection([c], facecolor="0.1", edgecolor="w", alpha=0.9))
        p = m.T_world_marker[:3, 3] + 0.03 * m.T_world_marker[:3, 2]
        ax.text(p[0], p[1], p[2], str(m.id), fontsize=7)
    pts = np.vstack([s.to_world(s.outer) for s in world.surfaces])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(hi - lo) / 2
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def plot_world(world: World, path: str | Path, trajectory: np.ndarray | None = None, title: str | None = None) -> Path:
    """Save a PNG of ``world`` with an optional base trajectory ((N, 3) world positions [m])."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    draw_world(ax, world)
    start = world.T_world_start[:3, 3]
    ax.scatter(*start, color="tab:green", s=30, label="start")
    if trajectory is not None and len(trajectory):
        t = np.asarray(trajectory, dtype=float).reshape(-1, 3)
        ax.plot(t[:, 0], t[:, 1], t[:, 2], color="tab:blue", linewidth=2, label="base")
        ax.scatter(*t[-1], color="tab:red", s=30, label="end")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or f"world '{world.name}'")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path
