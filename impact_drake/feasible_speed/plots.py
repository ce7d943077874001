"""The feasible-speed figures: every form's model speed per posture, sorted,
with the simulated safe speed; and the optimised form's limit along the
self-motion (--optimize-posture)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from impact_drake.figures import legend_beside, save_figure  # noqa: E402
from impact_drake.feasible_speed.study import study_posture_table  # noqa: E402

_STYLES = {"frictionless_normal": ("tab:gray", "^"), "robust": ("tab:blue", "o"),
           "lambda": ("tab:orange", "s"), "predicted": ("tab:green", "D"),
           "calibrated": ("tab:purple", "v")}


def PlotFeasibleSpeeds(study: dict, path: str | Path) -> Path:
    """feasible_speed.png: speed [m/s] per posture (sorted by the simulated
    safe speed), one marker series per form, the simulated safe speed as a
    black line; a form above the line is unsafe there."""
    rows = study_posture_table(study)
    x = range(1, len(rows) + 1)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    # The forms of the study's rows (the calibrated one with a set).
    for form in (f for f in _STYLES if rows and f in rows[0]):
        color, marker = _STYLES[form]
        ax.plot(x, [r[form] for r in rows], marker=marker, linestyle="none", color=color,
                label=form)
    safe = [r["simulated_safe_speed"] for r in rows]
    if any(s is not None for s in safe):
        ax.plot(x, [float("nan") if s is None else s for s in safe], color="black",
                linewidth=2, label="simulated safe speed")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("posture (sorted by the simulated safe speed)")
    ax.set_ylabel("contact speed [m/s]")
    ax.set_title(f"Feasible contact speed per form over {len(rows)} tool-horizontal postures"
                 + ("\n(a form above the black line is unsafe at that posture)"
                    if any(s is not None for s in safe) else ""))
    ax.grid(True, alpha=0.3)
    legend_beside(ax)
    return save_figure(fig, path)


def PlotPostureProfile(study: dict, path: str | Path) -> Path:
    """posture_profile.png: the optimised form's model limit [m/s] along the
    self-motion's swivel angle [deg], one line per branch (gaps where a
    posture is infeasible), the scenario's and the optimised posture marked,
    and the optimised posture's simulated safe contact speeds."""
    block = study["optimized_posture"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for profile in block["search"]["profiles"]:
        speeds = [float("nan") if s is None else s for s in profile["speed"]]
        ax.plot(profile["swivel_deg"], speeds, linewidth=1.5,
                label=f"branch {profile['branch']}")
    ax.plot([block["scenario_swivel_deg"]], [block["scenario_speed"]], "ks",
            label="scenario's posture")
    ax.plot([block["swivel_deg"]], [block["speed"]], "r*", markersize=12,
            label="optimised posture")
    for key, linestyle, name in (("simulated_safe_speed", "--", "closed loop"),
                                 ("reference_safe_speed", ":", "reference")):
        oracle = block.get(key)
        if oracle and oracle.get("contact_velocity") is not None:
            ax.axhline(oracle["contact_velocity"], color="tab:red",
                       linestyle=linestyle, label=f"safe contact speed, {name} (optimised)")
    ax.set_xlabel("elbow swivel angle [deg]")
    ax.set_ylabel(f"{block['form']} model limit [m/s]")
    ax.set_title(f"The {block['form']} limit along the self-motion at the contact point")
    ax.grid(True, alpha=0.3)
    legend_beside(ax)
    return save_figure(fig, path)
