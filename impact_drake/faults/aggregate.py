"""The campaign's counts: violations per fault and form, and the calibrated
form's mismatch fallbacks."""

from impact_drake.faults.records import VIOLATIONS, FaultImpactRecord, FormCount


def _max(values):
    values = [v for v in values if v is not None]
    return max(values) if values else None


def count_violations(records: list[FaultImpactRecord]) -> list[FormCount]:
    """One FormCount per (fault, form), in the records' first-seen order."""
    groups: dict[tuple[str, str], list[FaultImpactRecord]] = {}
    for record in records:
        groups.setdefault((record.fault, record.form), []).append(record)
    counts = []
    for (fault, form), group in groups.items():
        held = [r for r in group if r.precondition_holds]
        counts.append(FormCount(
            fault=fault, form=form, runs=len(group),
            violating_runs=sum(bool(r.violations) for r in group),
            by_kind={kind: sum(kind in r.violations for r in group) for kind in VIOLATIONS},
            precondition_runs=len(held),
            violating_precondition_runs=sum(bool(r.violations) for r in held),
            max_torque_margin=_max(r.torque_margin for r in group),
            max_velocity_margin=_max(r.velocity_margin for r in group),
            fallbacks=(sum(r.calibration_inside is False for r in group)
                       if form == "calibrated" else None)))
    return counts
