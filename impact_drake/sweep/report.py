"""table.md: the sweep's results in Table I's layout, the paper's figures
beside ours, and what they say (the "Honesty" section)."""

from pathlib import Path

from impact_drake.sweep.paper import MODELS, PAPER_REDUCTION_PERCENT, paper_value
from impact_drake.sweep.records import CellRecord, SweepResults, SweepSummary

TABLE_LABELS = (("crb", "CRB (21)"), ("classical", "classical (6), normal part of ι_c"),
                ("gm", "GM (23)"))


def _cell_error(cell: CellRecord, model: str) -> float:
    return cell.predictions.calculated_impulse[model].average_error


def _table_i(cells: list[CellRecord]) -> list[str]:
    configurations = list(dict.fromkeys(c.configuration for c in cells))
    velocities = list(dict.fromkeys(c.normal_velocity for c in cells))
    lines = ["| model | config | " + " | ".join(f"{v:.2f} m/s" for v in velocities) + " |",
             "|---|---|" + "---|" * len(velocities)]
    for model, label in TABLE_LABELS:
        for name in configurations:
            row = []
            for v in velocities:
                cell = next(c for c in cells
                            if c.configuration == name and c.normal_velocity == v)
                paper = paper_value(model, name, v)
                row.append(f"{_cell_error(cell, model):.4f}" +
                           (f" ({paper:.4f})" if paper is not None else ""))
            lines.append(f"| {label} | ({name}) | " + " | ".join(row) + " |")
    return lines


def _honesty(summary: SweepSummary) -> str:
    normal = summary.normal or summary.all
    table = normal.mean_average_error
    best = normal.best_model
    names = {"crb": "CRB", "classical": "classical", "gm": "GM"}
    impulse = summary.impulse
    position = impulse.gm_to_crb_position.mean
    impulse_model = "gm" if abs(position) < abs(position - 1.0) else "crb"
    commanded = normal.commanded_change_mean_average_error
    text = [
        f"By Table I's metric the simulation supports **{names[best]}**: its mean average "
        f"error over the normal set is {table[best]:.4f} rad/s (CRB {table['crb']:.4f}, "
        f"classical {table['classical']:.4f}, GM {table['gm']:.4f}); CRB changes the "
        f"classical error by {-normal.crb_reduction_over_classical_percent:+.1f} % "
        f"(paper: -{PAPER_REDUCTION_PERCENT} %). Keeping the tangential part of ι_c (the "
        f"whole eq. 5, which the paper drops) gives the classical prediction "
        f"{table['classical_full']:.4f} rad/s, "
        f"{'lower' if table['classical_full'] < table[best] else 'higher'} than "
        f"{names[best]}'s.",
        f"The impulse tells {'the same' if impulse_model == best else 'another'} story: "
        f"the measured normal impulse is "
        f"{impulse.measured_over_calculated['gm'].mean:.2f} x the GM impulse and "
        f"{impulse.measured_over_calculated['crb'].mean:.2f} x the CRB one "
        f"(position {position:.2f} on a scale GM = 0, CRB = 1), so during the contact the "
        f"simulated arm behaves "
        + ("like a composite rigid body. " if impulse_model == "crb" else
           "like the GM model, not like a composite rigid body, consistent with Drake's "
           "joints being rigid but driven by finite PD gains (their torques clamped at "
           "the effort limits): the links move relative to each other during the "
           "contact. ")
        + f"{100 * impulse.in_polyhedron_fraction:.0f} % of the measured impulses lie "
        f"in the W_crb impulse polyhedron, {100 * impulse.in_polyhedron_gm_fraction:.0f} "
        "% in the W_gm one.",
        "The measured dq° window also contains the controller's switch from approach to "
        f"retract: the change of the desired joint velocity over the window matches dq° "
        f"with a mean average error of {commanded:.4f} rad/s, "
        + ("lower than any of the three models: the simulated PD tracks the retract "
           "command within the 20 ms window, so dq° here measures the kinematic "
           "controller more than the impact."
           if commanded < table[best] else
           f"higher than {names[best]}'s, so the impact, not the command, dominates dq°.")
        + " Measured against that command instead of dq°, the errors are " + ", ".join(
            f"{names[m]} {normal.model_errors_against_command[m]:.4f}" for m in MODELS)
        + " rad/s.",
        "Other differences from the paper: the simulated Panda has no joint elasticity, "
        "friction or sensor noise; its contact is a compliant point (Hunt-Crossley) "
        "rather than the real plate; detection is at "
        f"{1e3 * summary.contact.detection_delay.mean:+.1f} ms from the first "
        "contact sample (paper: 3-5 ms after the impact); cond(M) is "
        + ", ".join(f"{v:.0f}" for v in summary.contact.condition_number_M.values())
        + " (paper, eq. 9: 2944, 3159, 3991). The simulator was not tuned toward any model.",
    ]
    return " ".join(text)


def _normal_lines(summary: SweepSummary, normal: list[CellRecord]) -> list[str]:
    """table.md's Table I of the normal set, with the mean error reduction."""
    lines = ["## Table I: average prediction error (26), rad/s: simulation (paper)", ""]
    lines += _table_i(normal)
    s = summary.normal
    lines += [
        "",
        "Mean over the cells: " + ", ".join(
            f"{label} {s.mean_average_error[m]:.4f}" for m, label in TABLE_LABELS)
        + f"; classical with the full ι_c {s.mean_average_error['classical_full']:.4f}.",
        "",
        f"**Error reduction of CRB over classical: "
        f"{s.crb_reduction_over_classical_percent:.2f} %** (normal set; all cells "
        f"incl. tangential: {summary.all.crb_reduction_over_classical_percent:.2f} %)."
        f" Paper: {PAPER_REDUCTION_PERCENT} % stated; "
        f"{summary.paper.table_i_reduction_percent:.2f} % from its Table I cells.",
        ""]
    return lines


def _tangential_lines(summary: SweepSummary, tangential: list[CellRecord], b) -> list[str]:
    """table.md's tangential set's table (benchmark `b`'s tangential block)."""
    t = b.tangential
    lines = [
        f"## Tangential set: configuration ({t.configuration}), v_n = "
        f"{t.normal_velocity:g} m/s, average error (26), rad/s", "",
        "| v_y ref [m/s] | v_t⁻ sim [m/s] | CRB | classical | GM | classical, full ι_c |",
        "|---|---|---|---|---|---|"]
    for c in tangential:
        lines.append(
            f"| {c.tangential_velocity:.2f} | {c.mean_tangential_speed:.3f} | "
            + " | ".join(f"{_cell_error(c, m):.4f}"
                         for m in ("crb", "classical", "gm", "classical_full")) + " |")
    s = summary.tangential
    lines += ["", "Mean: " + ", ".join(
        f"{label} {s.mean_average_error[m]:.4f}" for m, label in TABLE_LABELS)
        + f"; CRB reduction over classical {s.crb_reduction_over_classical_percent:.2f}"
        " % (the paper plots this set in Fig. 4, right, without a table).", ""]
    return lines


def _variants_lines(summary: SweepSummary) -> list[str]:
    """table.md's variants table: each set's errors by state and impulse."""
    lines = ["## Variants (mean over cells, rad/s)", "",
             "| set | error of | CRB | classical | GM | classical, full ι_c |",
             "|---|---|---|---|---|---|"]
    for kind, s in (("normal", summary.normal), ("tangential", summary.tangential)):
        if s is None:
            continue
        lines.append(f"| {kind} | mean state, calculated ι | " + " | ".join(
            f"{s.mean_average_error[m]:.4f}" for m in MODELS + ("classical_full",)) + " |")
        lines.append(f"| {kind} | mean state, measured ι° (Fig. 5) | " + " | ".join(
            f"{s.mean_average_error_measured_impulse[m]:.4f}" for m in MODELS)
            + " | (= classical) |")
        lines.append(f"| {kind} | per impact, calculated ι | " + " | ".join(
            f"{s.mean_per_impact_average_error[m]:.4f}"
            for m in MODELS + ("classical_full",)) + " |")
        lines.append(f"| {kind} | commanded change (diagnostic) | "
                     f"{s.commanded_change_mean_average_error:.4f} | | | |")
    return lines


def _impulse_lines(summary: SweepSummary, b) -> list[str]:
    """table.md's impulse, contact and state section."""
    imp, contact, spread = summary.impulse, summary.contact, summary.state_spread
    lines = [
        "", "With the measured impulse ι° the classical prediction uses the whole ι°.", "",
        "## Impulse, contact and state", "",
        "- measured / calculated normal impulse: " + ", ".join(
            f"{m} {imp.measured_over_calculated[m].mean:.2f} ± "
            f"{imp.measured_over_calculated[m].std:.2f}" for m in ("crb", "gm", "classical"))
        + f"; position between GM (0) and CRB (1): {imp.gm_to_crb_position.mean:.2f}",
        f"- measured impulse inside the impulse polyhedron (W_crb, wall friction, c_r "
        f"{list(b.prediction.polyhedron_restitution)}, {b.prediction.num_generators} "
        f"generators, {b.prediction.approximation}): "
        f"{100 * imp.in_polyhedron_fraction:.1f} % of the impacts (with W_gm: "
        f"{100 * imp.in_polyhedron_gm_fraction:.1f} %)",
        f"- contact duration {1e3 * contact.duration.mean:.1f} ± "
        f"{1e3 * contact.duration.std:.1f} ms (paper: about 15 ms); detection at "
        f"{1e3 * contact.detection_delay.mean:+.1f} ± {1e3 * contact.detection_delay.std:.1f} "
        "ms from the first contact sample (paper: 3-5 ms, by the torque rule)",
        f"- simulated c_r = post / pre normal velocity at the contact's end: "
        f"{contact.restitution.mean:.2f} ± {contact.restitution.std:.2f} "
        "(includes the retract command)",
        f"- max |q̇_i| / limit_i over all runs: {contact.max_velocity_ratio:.2f}",
        "- cond(M) at the mean pre-impact state: " + ", ".join(
            f"({k}) {v:.0f}" for k, v in contact.condition_number_M.items())
        + " (paper: 2944, 3159, 3991)",
    ]
    if spread:
        lines.append(f"- spread of the pre-impact state across repetitions (mean over joints "
                     f"of the std): q {spread.q_std:.6f} rad, q̇ {spread.v_std:.4f} "
                     f"rad/s (paper: {spread.paper['q']} rad, {spread.paper['v']} rad/s)")
    return lines


def FormatTable(results: SweepResults) -> str:
    """table.md: Table I's layout with the paper's figures beside ours."""
    summary, cells, b = results.summary, results.cells, results.benchmark
    run = results.run
    where = run.scheduler or f"{run.workers} processes"
    normal = [c for c in cells if c.set == "normal"]
    tangential = [c for c in cells if c.set == "tangential"]
    lines = [
        "# The jump paper's benchmark in simulation (Table I)", "",
        f"{run.num_impacts} impacts: {len(b.configurations)} configurations x "
        f"{len(b.normal_velocities)} normal velocities + "
        f"{len(b.tangential.tangential_velocities)} tangential velocities, "
        f"{b.repetitions} repetitions each, seed {b.seed}; wall time "
        f"{run.wall_time:.1f} s on {where}. Base scenario "
        f"`{Path(b.scenario).name}`" + (
            " with " + ", ".join(f"`{o}`" for o in b.scenario_overrides)
            if b.scenario_overrides else "") + ".", "",
        f"Simulated plant: drive model `{results.models.plant_drive_model}` "
        "(reflected inertia " + ", ".join(
            f"{x:.3f}" for x in results.models.reflected_inertia) + " kg m²); "
        f"controller model `{results.models.controller_model}`.", "",
        f"Measured dq°: {results.extremum_rule}, with before = "
        f"{1e3 * b.measurement.window_before:g} ms, after = "
        f"{1e3 * b.measurement.window_after:g} ms. Each cell compares the predictions "
        "at the mean pre-impact state (q°, q̇° at the last sample before contact, mean of the "
        "repetitions) with the mean measured dq° (Sec. V). Impulses: eq. 12 with "
        f"c_r = {b.prediction.restitution:g}; the classical prediction (6) uses only "
        "the normal component of ι_c (5), as the paper's Sec. VI does.", "",
    ]
    if normal:
        lines += _normal_lines(summary, normal)
    if tangential:
        lines += _tangential_lines(summary, tangential, b)
    lines += _variants_lines(summary)
    lines += _impulse_lines(summary, b)
    inside = results.inside_polyhedron_fraction
    lines += [
        "", "## Impact-window impulse in the impulse polyhedron", "",
        "The impulse over the impact report's impact window (the first impact_duration of "
        "the contact), against the polyhedron (QP paper eq. 12, the parameters above) built "
        f"at each pre-impact state: inside for {100 * inside['crb']:.1f} % of the impacts "
        f"with W_crb (20), {100 * inside['gm']:.1f} % with W_gm (22).",
        "", "## Honesty", "", _honesty(summary), ""]
    return "\n".join(lines)
