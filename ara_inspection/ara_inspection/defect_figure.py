"""The corrosion map as a figure: the structure from above and its walls unfolded, each defect
outlined with its id and area, the known rust (when the structure is simulated) dashed, and the
robot's trajectory; plus the demo's hook that fetches the inspector's latched map.

The structure is any object with ``surfaces``, each with ``name``, ``normal``, ``outer``, ``holes``,
``rust`` (patches with ``ring``), ``to_world(uv)`` and ``to_local(points)`` (an ara_sim ``World``
has them); no ara_sim import here.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .defect_export import defects_from_msg, write_defect_files

HORIZONTAL_COS = math.cos(math.radians(30.0))


def _closed(a: np.ndarray) -> np.ndarray:
    return np.vstack([a, a[:1]]) if len(a) else a


def to_world(defects: list[dict], T_world_map: np.ndarray | None) -> list[dict]:
    """The defects with outline and centroid in the world frame (``T_world_map``: map -> world)."""
    if T_world_map is None:
        return defects
    R, t = T_world_map[:3, :3], T_world_map[:3, 3]
    out = []
    for d in defects:
        e = dict(d)
        e["outline"] = (np.asarray(d["outline"], float).reshape(-1, 3) @ R.T + t).tolist()
        e["centroid"] = (R @ np.asarray(d["centroid"], float) + t).tolist()
        e["normal"] = (R @ np.asarray(d.get("normal", [0, 0, 1]), float)).tolist()
        out.append(e)
    return out


def defect_figure(
    path: str | Path, world, defects: list[dict], trajectory: np.ndarray | None = None, title: str = ""
) -> Path:
    """Write the figure (PNG) of ``defects`` (world frame) on ``world``; returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    walls = [s for s in world.surfaces if abs(float(s.normal[2])) < HORIZONTAL_COS]
    n = 1 + len(walls)
    fig, axes = plt.subplots(
        1,
        n,
        figsize=(6.5 + 3.6 * len(walls), 5.6),
        squeeze=False,
        gridspec_kw={"width_ratios": [1.8] + [1.0] * len(walls)},
    )
    top = axes[0][0]
    for s in world.surfaces:
        ring = _closed(s.to_world(s.outer))
        horizontal = abs(float(s.normal[2])) >= HORIZONTAL_COS
        if horizontal:
            top.fill(ring[:, 0], ring[:, 1], color="#e4d9a8", alpha=0.6, zorder=1)
        top.plot(
            ring[:, 0],
            ring[:, 1],
            color="#8a7b3a" if horizontal else "#555555",
            lw=1.0 if horizontal else 2.5,
            zorder=2,
        )
        for h in s.holes:
            hr = _closed(s.to_world(h))
            top.fill(hr[:, 0], hr[:, 1], color="white", zorder=2)
        if horizontal:
            for p in s.rust:
                r = _closed(s.to_world(p.ring))
                top.plot(r[:, 0], r[:, 1], ls="--", color="#7a3b10", lw=1.0, zorder=3)
    placed = {id(s): [] for s in walls}
    for d in defects:
        nrm = np.asarray(d.get("normal", [0, 0, 1]), float)
        ol = np.asarray(d["outline"], float).reshape(-1, 3)
        if len(ol) < 3:
            continue
        label = f"#{d['id']} {d['area_cm2']:.0f} cm²"
        if abs(nrm[2]) >= HORIZONTAL_COS or not walls:
            r = _closed(ol)
            top.fill(r[:, 0], r[:, 1], color="red", alpha=0.25, zorder=4)
            top.plot(r[:, 0], r[:, 1], color="red", lw=1.4, zorder=5)
            c = d["centroid"]
            top.annotate(
                label,
                (c[0], c[1]),
                fontsize=7,
                color="darkred",
                zorder=6,
                ha="center",
                xytext=(0, 9),
                textcoords="offset points",
            )
        else:
            # the wall it lies on: the one whose plane is nearest to the outline
            best = min(walls, key=lambda s: float(np.abs(s.to_local(ol)[:, 2]).mean()))
            placed[id(best)].append((d, label))
    if trajectory is not None and len(trajectory):
        tr = np.asarray(trajectory, float)
        top.plot(tr[:, 0], tr[:, 1], color="tab:blue", lw=1.5, zorder=7, label="base trajectory")
        top.plot(tr[:1, 0], tr[:1, 1], "o", color="tab:blue", ms=4, zorder=7)
        top.legend(loc="lower left", fontsize=7)
    top.set_aspect("equal")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.set_title("from above (walls as thick lines)", fontsize=9)
    for ax, s in zip(axes[0][1:], walls):
        # Unfolded as seen from the robot's side (looking along -normal): across = to the right, up = z.
        n = np.asarray(s.normal, float)
        right = np.cross(-n, [0.0, 0.0, 1.0])
        right /= np.linalg.norm(right) or 1.0

        def view(uv, s=s, right=right):
            p = s.to_world(np.asarray(uv, float)[:, :2])
            return p @ right, p[:, 2]

        for ring, kw in [(s.outer, dict(color="#8a7b3a", lw=1.0))]:
            x, y = view(_closed(ring))
            ax.fill(x, y, color="#e4d9a8", alpha=0.6)
            ax.plot(x, y, **kw)
        for h in s.holes:
            ax.fill(*view(_closed(h)), color="white")
        for p in s.rust:
            ax.plot(*view(_closed(p.ring)), ls="--", color="#7a3b10", lw=1.0)
        for d, label in placed[id(s)]:
            x, y = view(_closed(s.to_local(np.asarray(d["outline"], float))[:, :2]))
            ax.fill(x, y, color="red", alpha=0.25)
            ax.plot(x, y, color="red", lw=1.4)
            cx, cy = view(s.to_local(np.asarray(d["centroid"], float))[:, :2])
            ax.annotate(
                label,
                (cx[0], cy[0]),
                fontsize=7,
                color="darkred",
                ha="center",
                xytext=(0, 9),
                textcoords="offset points",
            )
        ax.set_aspect("equal")
        ax.set_xlabel("across the wall, seen from the robot [m]")
        ax.set_ylabel("z [m]")
        ax.set_title(f"wall '{s.name}' unfolded", fontsize=9)
    total = sum(d["area_cm2"] for d in defects)
    fig.suptitle(title or f"corrosion map: {len(defects)} defects, {total:.0f} cm² (dashed: painted rust)", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def demo_defect_outputs(out: Path, world, msg, trajectory: np.ndarray | None = None) -> tuple[list[str], dict]:
    """The mission demo's hook: from the inspector's ``ara_msgs/DefectMap`` ``msg`` (None when none
    arrived), write ``defects.geojson``/``.csv`` and ``defect_map.png`` into ``out``; returns (files,
    the report's ``defect_map`` entry)."""
    if msg is None:
        return [], {"available": False, "why": "no defect_map message from the inspector"}
    T = getattr(world, "T_world_start", None)  # the inspector's map frame is odometry's: the start pose
    defects = to_world(defects_from_msg(msg), T)
    meta = dict(inspected_area_m2=msg.inspected_area_m2, frames_used=msg.frames_used, frames_refused=msg.frames_refused)
    gj, cs = write_defect_files(defects, out, frame_id="world", **meta)
    png = defect_figure(out / "defect_map.png", world, defects, trajectory)
    entry = {
        "available": True,
        "frame": "world",
        **meta,
        "count": len(defects),
        "total_area_cm2": round(sum(d["area_cm2"] for d in defects), 1),
        "defects": [
            {
                "id": d["id"],
                "surface": d["surface"],
                "area_cm2": round(d["area_cm2"], 1),
                "centroid_m": [round(v, 3) for v in d["centroid"]],
                "views": d["views"],
                "first_seen_s": round(d["first_seen"], 2),
                "last_seen_s": round(d["last_seen"], 2),
                "mean_probability": round(d["mean_probability"], 3),
            }
            for d in defects
        ],
    }
    return [str(png), str(gj), str(cs)], entry


def defect_lines(entry: dict) -> list[str]:
    """The summary lines of the merged defects (the demo prints them after its summary)."""
    if not entry.get("available"):
        return [f"defect map: {entry.get('why', 'none')}"]
    lines = [
        f"defect map: {entry['count']} defects, {entry['total_area_cm2']} cm2 on "
        f"{entry['inspected_area_m2']:.2f} m2 inspected ({entry['frames_used']} frames used, "
        f"{entry['frames_refused']} refused)"
    ]
    for d in entry["defects"]:
        c = d["centroid_m"]
        lines.append(
            f"  #{d['id']:<3d} {d['surface']:10s} {d['area_cm2']:7.1f} cm2 at ({c[0]:.3f}, {c[1]:.3f}, "
            f"{c[2]:.3f}) m, {d['views']} views, p {d['mean_probability']:.2f}"
        )
    return lines
