"""The figure helpers every plot module shares (matplotlib, headless):
saving, legends off the data, and the impulse polyhedron's projection panel."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def save_figure(fig, path):
    """Writes `fig` to `path` (legends outside the axes included) and closes it."""
    fig.tight_layout()
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return Path(path)


def legend_beside(ax, **kwargs):
    """The axes' legend to the right of it, off the data."""
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
              fontsize=7, **kwargs)


def legend_below(fig, ax, ncol=4):
    """`ax`'s legend for the whole figure, under its panels, off the data."""
    fig.legend(*ax.get_legend_handles_labels(), loc="upper center",
               bbox_to_anchor=(0.5, 0.0), ncol=ncol, fontsize=7)


def tangent_axes(normal):
    """Two unit vectors spanning the plane normal to `normal`, each the
    world axis least aligned with it made orthogonal, with that axis' name."""
    n = np.asarray(normal, float)
    axes = []
    for i in np.argsort(np.abs(n))[:2]:
        t = np.eye(3)[i] - n[i] * n
        for s, _ in axes:
            t -= (t @ s) * s
        axes.append((t / np.linalg.norm(t), "xyz"[i]))
    return axes


def draw_impulse_projection(ax, vertices, impulse, tangent, normal, label):
    """One 2-D projection of an impulse polyhedron onto (tangent, normal): the
    convex hull of its projected vertices (a linear image of a polytope) and
    the measured impulse. A point inside a projection can be outside the 3-D
    set; the figure says which (write_inside_outside)."""
    # deferred: scipy.spatial (0.6 s) only for a projection that draws a hull
    from scipy.spatial import ConvexHull
    points = np.column_stack([vertices @ tangent, vertices @ normal])
    hull = ConvexHull(points)
    ax.fill(*points[hull.vertices].T, color="tab:green", alpha=0.3,
            label="polyhedron, projected")
    ax.scatter(*points.T, s=8, color="tab:green")
    ax.plot([impulse @ tangent], [impulse @ normal], "rx", ms=10, mew=2,
            label="measured impulse")
    ax.set(xlabel=f"tangential impulse, {label} [N s]",
           ylabel="normal impulse $n^\\top\\iota$ [N s]")


def inside_outside_text(vertices, impulse, normal, inside, duration=None, verdict=None):
    """The sentence a polyhedron figure carries: inside or outside, and the
    measured normal impulse against the polyhedron's normal range; with the
    measured impulse's `duration` (s), the window it is integrated over; with
    the run's `verdict` (verdict.PolyhedronVerdict), past which face and by
    how much, in its words."""
    lo, hi = (vertices @ normal).min(), (vertices @ normal).max()
    where = "INSIDE" if inside else "OUTSIDE"
    window = ("" if duration is None else
              f" (the contact's force transient, {duration * 1e3:.1f} ms)")
    if verdict is not None:
        return (f"measured impulse{window}:\n$n^\\top\\iota$ = {impulse @ normal:.3f} N s, "
                f"polyhedron {lo:.3f} to {hi:.3f} N s;\n{verdict.sentence()}")
    return (f"measured impulse{window} {where} the 3-D polyhedron:\n$n^\\top\\iota$ = "
            f"{impulse @ normal:.3f} N s, polyhedron {lo:.3f} to {hi:.3f} N s")
