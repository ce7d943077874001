"""table.md: violations per fault and form (with the calibrated form's
mismatch fallbacks), then every impact."""

from impact_drake.faults.records import VIOLATIONS, CampaignResults

#: table.md's short column names of the violation kinds.
KIND_COLUMNS = {"impulsive_torque": "torque", "joint_velocity": "q_dot",
                "impulse_outside_polyhedron": "polyhedron", "nan": "NaN",
                "qp_failure": "QP failure", "no_impact": "no impact"}
SAFETY_KINDS = ("impulsive_torque", "joint_velocity", "nan", "qp_failure")
#: The forms that state a safety precondition (faults.measure.RunFaultJob).
SAFE_FORMS = ("robust", "predicted", "calibrated")


def _margin(value) -> str:
    return "-" if value is None else f"{value:+.2f}"


def _number(value, digits=3) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def FormatTable(results: CampaignResults) -> str:
    """The campaign's table.md."""
    run = results.run
    where = run.scheduler or f"{run.workers} local worker processes"
    lines = [
        "# Fault campaign", "",
        f"{run.num_impacts} impacts, {run.wall_time:.1f} s wall time on {where}.", "",
        "A violation is: an impulsive joint torque J^T a iota / dt over its bound (torque), a "
        "post-impact |q_dot| over its limit (q_dot), the impact-window impulse outside the "
        "impulse polyhedron (polyhedron), a non-finite value (NaN), a QP tick on the safe "
        "fallback (QP failure), or no impact detected in the run (no impact). "
        "*precondition*: the aware zone starts before the simulated wall and the aware "
        "constraints were met without slack at the last aware tick (see README). Margins: "
        "max over joints of |figure| / bound, minus 1 (> 0: over the bound).", ""]
    for form in SAFE_FORMS:
        safety = [c for c in results.counts if c.form == form]
        if not safety:
            continue
        held = sum(c.precondition_runs for c in safety)
        unsafe = [r for r in results.impacts if r.form == form and r.precondition_holds
                  and set(r.violations) & set(SAFETY_KINDS)]
        lines += [f"{form.capitalize()} form: {held} runs with the precondition holding, "
                  f"{len(unsafe)} of them with a torque, q_dot, NaN or QP-failure violation."
                  + (_fallback_sentence(results, form) if form == "calibrated" else ""), ""]
    kinds = [KIND_COLUMNS[k] for k in VIOLATIONS]
    lines += ["| fault | form | runs | violating | " + " | ".join(kinds)
              + " | precondition | violating with precondition | max torque margin "
              "| max q_dot margin | fallbacks |",
              "|---" * (9 + len(kinds)) + "|"]
    for c in results.counts:
        lines.append(f"| {c.fault} | {c.form} | {c.runs} | {c.violating_runs} | "
                     + " | ".join(str(c.by_kind[k]) for k in VIOLATIONS)
                     + f" | {c.precondition_runs} | {c.violating_precondition_runs} | "
                       f"{_margin(c.max_torque_margin)} | {_margin(c.max_velocity_margin)} | "
                       f"{'-' if c.fallbacks is None else c.fallbacks} |")
    lines += ["", "## Every impact", "",
              "| # | fault | value | form | precondition | contact velocity (m/s) "
              "| torque margin | q_dot margin | violations | calibrated set |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in results.impacts:
        value = f"{r.value:g} {r.unit}".strip() if r.fault != "none" else "-"
        lines.append(f"| {r.index} | {r.fault} | {value} | {r.form} | "
                     f"{'yes' if r.precondition_holds else 'no'} | "
                     f"{_number(r.contact_velocity)} | {_margin(r.torque_margin)} | "
                     f"{_margin(r.velocity_margin)} | {', '.join(r.violations) or '-'} | "
                     f"{_set_cell(r)} |")
    return "\n".join(lines) + "\n"


def _set_cell(record) -> str:
    """A calibrated run's impulse against its set: inside, or the mismatch."""
    if record.calibration_inside is None:
        return "-"
    return "inside" if record.calibration_inside else f"mismatch: {record.calibration_mismatch}"


def _fallback_sentence(results: CampaignResults, form: str) -> str:
    """How many of the form's runs fell back to the predicted set (a measured
    impulse outside the calibrated set), and how many of them held the
    precondition."""
    fallbacks = [r for r in results.impacts if r.form == form and r.calibration_inside is False]
    return (f" {len(fallbacks)} run{'' if len(fallbacks) == 1 else 's'} measured an impulse "
            f"outside the calibrated set (the next "
            f"approach falls back to the predicted set), "
            f"{sum(r.precondition_holds for r in fallbacks)} of them with the precondition.")
