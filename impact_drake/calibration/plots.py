"""The learning run's figure (`learning.png`): each hit's contact speed with its
model limit and the closed-loop oracle's safe speed, and each hit's largest
bound ratio."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from impact_drake.figures import legend_beside, save_figure  # noqa: E402

_STYLES = {"robust": ("tab:blue", "o", "calibration impact (robust rows)"),
           "calibrated": ("tab:purple", "s", "calibrated form"),
           "predicted": ("tab:green", "D", "predicted set (after a mismatch)")}


def PlotLearning(learning: dict, path: str | Path) -> Path:
    """learning.png: top, the contact speed per hit by form, the model limit
    it ran with (dashes) and the oracle's safe contact speed (black line);
    bottom, the largest bound ratio per hit against 1 (a hit above it broke a
    bound); a hollow marker is a hit outside its calibrated set."""
    hits = learning["hits"]
    x = list(range(1, len(hits) + 1))
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for form, (color, marker, label) in _STYLES.items():
        chosen = [(i, h) for i, h in zip(x, hits) if h["form"] == form]
        if not chosen:
            continue
        faces = ["none" if h["inside_set"] is False else color for _, h in chosen]
        for axis, key in ((top, "contact_speed"), (bottom, "largest_bound_ratio")):
            axis.scatter([i for i, _ in chosen], [h[key] for _, h in chosen], marker=marker,
                         facecolors=faces, edgecolors=color, label=label, zorder=3)
    limits = [(i, h["model_limit"]) for i, h in zip(x, hits) if h["model_limit"] is not None]
    if limits:
        top.plot(*zip(*limits), linestyle="--", color="tab:purple", label="model limit it ran with")
    oracle = learning.get("oracle_safe_contact_speed")
    if oracle is not None:
        top.axhline(oracle, color="black", label="closed-loop oracle's safe speed")
    top.set_ylabel("contact speed, m/s")
    top.set_title("Learning online: the same spot, hit by hit")
    legend_beside(top)
    bottom.axhline(1.0, color="tab:red", linestyle=":", label="bound")
    bottom.set_ylabel("largest bound ratio")
    bottom.set_xlabel("hit")
    bottom.xaxis.set_major_locator(MaxNLocator(integer=True))
    legend_beside(bottom)
    return save_figure(fig, path)
