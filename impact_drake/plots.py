"""PNG plots of a simulation run (matplotlib, headless)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def _mark_impact(ax, impact_time):
    if impact_time is not None:
        ax.axvline(impact_time, color="k", ls="--", lw=1, label="impact detected")


def plot_contact_force(result, path):
    fig, ax = plt.subplots(figsize=(7, 3.5))
    f = result.contact_force_W
    for i, axis in enumerate("xyz"):
        ax.plot(result.times, f[i], label=f"$f_{axis}$")
    ax.plot(result.times, np.linalg.norm(f, axis=0), "k", lw=1.5, label=r"$\|f\|$")
    _mark_impact(ax, result.impact_time)
    ax.set(xlabel="time [s]", ylabel="force on the tool [N]",
           title="Contact force (world)")
    ax.legend(loc="upper right", fontsize=8)
    _zoom_on_impact(ax, result)
    return _save(fig, path)


def _zoom_on_impact(ax, result, before=0.05, after=0.15):
    if result.impact_time is not None:
        ax.set_xlim(max(result.times[0], result.impact_time - before),
                    min(result.times[-1], result.impact_time + after))


def plot_tool_normal_velocity(result, path):
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(result.times, result.tool_normal_velocity, label=r"$n^\top v_{tool}$")
    _mark_impact(ax, result.impact_time)
    ax.axhline(0.0, color="gray", lw=0.8)
    ax.set(xlabel="time [s]", ylabel="velocity along wall normal [m/s]",
           title="Tool-tip velocity along the wall normal (negative: approaching)")
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_joint_velocities(result, path):
    fig, ax = plt.subplots(figsize=(7, 4))
    for i in range(result.v.shape[0]):
        ax.plot(result.times, result.v[i], label=f"joint {i + 1}")
    _mark_impact(ax, result.impact_time)
    ax.set(xlabel="time [s]", ylabel="joint velocity [rad/s]", title="Joint velocities")
    ax.legend(fontsize=7, ncol=4)
    return _save(fig, path)


def WriteSimulationPlots(result, out_dir, name):
    """Writes the standard plots; returns their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return [
        plot_contact_force(result, out_dir / f"{name}.contact_force.png"),
        plot_tool_normal_velocity(result, out_dir / f"{name}.tool_normal_velocity.png"),
        plot_joint_velocities(result, out_dir / f"{name}.joint_velocities.png"),
    ]
