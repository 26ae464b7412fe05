"""The training curve as a PNG: loss and per-block validation scores per epoch (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

from .corrosion_data import KIND_RUST_FREE


def _as_dict(rep) -> dict:
    return rep if isinstance(rep, dict) else rep.__dict__


def plot_history(history, path, title: str = "") -> Path:
    """Draw ``history`` (``EpochReport`` objects or their dicts) into ``path``; returns the path.

    Left: the mean training loss. Right: the validation IoU of every rust block and of all blocks
    pooled; the rust-free blocks' fraction of pixels called rust on a second axis [%]. The kept
    (best-score) epoch is marked.

    Raises:
        ValueError: an empty history.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hist = [_as_dict(h) for h in history]
    if not hist:
        raise ValueError("no epochs to plot")
    ep = [h["epoch"] for h in hist]
    best = max(hist, key=lambda h: h["score"])["epoch"]
    fig, (ax_l, ax_v) = plt.subplots(1, 2, figsize=(11, 4), dpi=100)
    ax_l.plot(ep, [h["loss"] for h in hist], "k-", lw=1.5)
    ax_l.set_xlabel("epoch")
    ax_l.set_ylabel("training loss")
    ax_l.axvline(best, color="g", ls=":", lw=1)
    ax_l.grid(alpha=0.3)
    ax_v.plot(ep, [h["val_iou"] or 0.0 for h in hist], "k-", lw=2, label="pooled")
    ax_f = ax_v.twinx()
    for k, blk in enumerate(hist[0]["blocks"]):
        if blk["kind"] == KIND_RUST_FREE:
            ax_f.plot(
                ep,
                [100.0 * (h["blocks"][k]["predicted_fraction"] or 0.0) for h in hist],
                "r--",
                lw=1,
                label=f"{blk['block']} called rust [%]",
            )
        else:
            ax_v.plot(ep, [h["blocks"][k]["iou"] or 0.0 for h in hist], lw=1, label=blk["block"])
    ax_f.axhline(0.1, color="r", ls=":", lw=0.8, label="0.1 % (goal)")
    ax_v.axvline(best, color="g", ls=":", lw=1, label=f"kept epoch {best}")
    ax_v.set_ylim(0, 1)
    ax_v.set_xlabel("epoch")
    ax_v.set_ylabel("validation IoU (320x256, threshold, region filter)")
    ax_f.set_ylabel("rust-free block: pixels called rust [%]", color="r")
    ax_f.set_ylim(0, max(0.5, max(ax_f.get_ylim())))
    ax_v.grid(alpha=0.3)
    lines = ax_v.get_legend_handles_labels()
    lines_f = ax_f.get_legend_handles_labels()
    ax_v.legend(lines[0] + lines_f[0], lines[1] + lines_f[1], fontsize=7, loc="lower right")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
