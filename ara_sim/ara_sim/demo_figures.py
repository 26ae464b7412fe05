"""The mission demo's figures (no rclpy of its own): the base trajectory on the structure, the
deciding assessment view (perception's own ``assess`` and plot), the inspector's overlays and its
defect map outputs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ara_common.share import package_share

from ara_sim.demo_node import DemoNode, fetch_defect_map
from ara_sim.demo_report import MissionLog


def figures(out: Path, world, mission: MissionLog, node: DemoNode | None) -> list[str]:
    """The PNG figures: trajectory on the structure, the assessment view, inspection overlays."""
    made: list[str] = []
    from ara_sim.plot import plot_world

    traj = np.array([p[1:] for p in mission.trajectory]) if mission.trajectory else None
    verdict = "success" if mission.succeeded() else "failed"
    made.append(
        str(plot_world(world, out / "trajectory.png", traj, title=f"'{world.name}': base trajectory ({verdict})"))
    )
    if node is None:
        return made
    cloud = node.decision_cloud
    if cloud is not None:
        made += assessment_figure(out / "assessment.png", cloud)
    with node.lock:
        overlays = list(node.overlays)
    if overlays:
        made += overlay_figure(out / "inspection_overlays.png", overlays, mission.t0)
    # The inspector's merged defect map: defect_map.png, defects.geojson/.csv, the report's "defects".
    from ara_inspection.defect_figure import demo_defect_outputs

    files, node.defect_map = demo_defect_outputs(out, world, fetch_defect_map(node.node), traj)
    return made + files


def assessment_figure(path: Path, cloud) -> list[str]:
    """The paper's Fig. 9 view of the deciding cloud: plane inliers, boundary points (Algorithm 1),
    candidate rectangles and the chosen foot, by perception's own ``assess`` and plot helper with
    the parameters the node ran with (package file + sim override)."""
    from ara_perception.assessment import assess
    from ara_perception.cli import plot
    from ara_perception.cloud_io import cloud_from_msg
    from ara_perception.params import load_yaml

    p = None
    for f in (
        package_share("ara_perception", "config", "surface_assessor.yaml"),
        package_share("ara_bringup", "config", "surface_assessor.yaml"),
        package_share("ara_bringup", "config", "sim", "surface_assessor.yaml"),
    ):
        if f.is_file():
            p = load_yaml(f, p)
    pts = np.asarray(cloud_from_msg(cloud).points, dtype=np.float64).reshape(-1, 3)
    a = assess(pts, p, compute_boundary=True)
    plot(a, str(path))
    return [str(path)]


def overlay_figure(path: Path, overlays: list, t0: float) -> list[str]:
    """Up to six of the inspector's defect overlays over the run, in a grid with their times."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pick = [overlays[int(i)] for i in np.linspace(0, len(overlays) - 1, min(6, len(overlays)))]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax in axes.ravel():
        ax.axis("off")
    for ax, (t, img) in zip(axes.ravel(), pick):
        ch = 3 if img.encoding in ("rgb8", "bgr8") else 1
        a = np.frombuffer(bytes(img.data), np.uint8).reshape(img.height, img.step)[:, : img.width * ch]
        a = a.reshape(img.height, img.width, ch) if ch == 3 else a.reshape(img.height, img.width)
        if img.encoding == "bgr8":
            a = a[..., ::-1]
        ax.imshow(a, cmap=None if ch == 3 else "gray")
        ax.set_title(f"t = {t - t0:.1f} s", fontsize=9)
    fig.suptitle("inspector: corrosion overlays (defect_overlay)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return [str(path)]
