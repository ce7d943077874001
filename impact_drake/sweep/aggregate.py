"""The benchmark's per-cell comparison (the jump paper Sec. V) and the sweep's
overall figures, from the per-impact records."""

import typing

import numpy as np

from impact_drake.batch import CalcJobKinematics, LoadJobScenario, MakeJobScene, vector
from impact_drake.impact.metrics import average_prediction_error
from impact_drake.sweep.config import Benchmark
from impact_drake.sweep.jobs import BenchmarkCells
from impact_drake.sweep.measure import EvaluatePredictions
from impact_drake.sweep.paper import (
    MODELS, PAPER_REDUCTION_PERCENT, PAPER_STATE_STD, PAPER_TABLE_I, reduction_percent,
    table_i_reduction_percent)
from impact_drake.sweep.records import (
    AllCellsSummary, CellCommandedChange, CellRecord, ContactSummary, ImpactRecord,
    ImpulseSummary, MeanStd, PaperFigures, PerImpactErrors, SetSummary, StateSpread,
    SweepSummary)
from impact_drake.impact.polyhedron_parameters import INVERSE_INERTIAS

TABLE_MODELS = MODELS + ("classical_full",)
"""The models with a calculated impulse: Table I's and the whole-iota_c classical."""


def mean_std(values: typing.Iterable[float]) -> MeanStd:
    """MeanStd of a sample."""
    values = np.asarray(values, float)
    return MeanStd(mean=float(values.mean()), std=float(values.std()))


def Aggregate(benchmark: Benchmark, records: list[ImpactRecord]) -> list[CellRecord]:
    """Per cell (configuration, v_n, v_t): the predictions at the mean
    pre-impact state q°, q̇° of its repetitions against the mean measured dq°,
    with the mean measured impulse (Sec. V), and statistics of the per-impact
    results."""
    source = benchmark.scenario_source()
    friction = LoadJobScenario(*source).wall.friction
    n = MakeJobScene(*source).wall_normal_W
    cells = []
    for cell in BenchmarkCells(benchmark):
        group = [r for r in records if r.set == cell.set and
                 r.configuration == cell.configuration and
                 r.reference.normal_velocity == cell.normal_velocity and
                 r.reference.tangential_velocity == cell.tangential_velocity]
        q = np.array([r.pre_impact.q for r in group])
        v = np.array([r.pre_impact.v for r in group])
        dq = np.array([r.measured.dq for r in group])
        commanded = np.array([r.commanded_change.dq for r in group]).mean(axis=0)
        impulse = np.array([r.contact.impulse_W for r in group]).mean(axis=0)
        kinematics = CalcJobKinematics(*source, q.mean(axis=0), v.mean(axis=0))
        v_minus = kinematics.contact_velocity_W
        predictions = EvaluatePredictions(kinematics, n, dq.mean(axis=0), impulse, friction,
                                          benchmark.prediction)
        per_impact = PerImpactErrors(
            calculated_impulse={m: mean_std([r.predictions.calculated_impulse[m].average_error
                                             for r in group])
                                for m in group[0].predictions.calculated_impulse},
            measured_impulse={m: mean_std([r.predictions.measured_impulse[m].average_error
                                           for r in group])
                              for m in group[0].predictions.measured_impulse})
        cells.append(CellRecord(
            set=cell.set, configuration=cell.configuration,
            normal_velocity=cell.normal_velocity, tangential_velocity=cell.tangential_velocity,
            count=len(group),
            mean_q=vector(q.mean(axis=0)), std_q=vector(q.std(axis=0)),
            mean_v=vector(v.mean(axis=0)), std_v=vector(v.std(axis=0)),
            mean_contact_velocity_W=vector(v_minus),
            mean_tangential_speed=float(np.linalg.norm(v_minus - (n @ v_minus) * n)),
            dq_measured_mean=vector(dq.mean(axis=0)), dq_measured_std=vector(dq.std(axis=0)),
            measured_impulse_mean_W=vector(impulse),
            commanded_change_mean=CellCommandedChange(
                dq=vector(commanded),
                average_error=average_prediction_error(commanded, dq.mean(axis=0)),
                # eq. 26 of each prediction against the command instead of dq°
                model_errors={m: average_prediction_error(p.dq, commanded)
                              for m, p in predictions.calculated_impulse.items()}),
            predictions=predictions,
            per_impact_average_error=per_impact,
            measured_impulse_in_polyhedron_fraction=float(np.mean(
                [r.predictions.measured_impulse_in_polyhedron for r in group])),
            restitution=mean_std([r.post_impact.restitution for r in group]),
            contact_duration=mean_std([r.contact.duration for r in group]),
            detection_delay=mean_std([r.contact.detection_delay for r in group]),
            max_velocity_ratio=float(max(r.max_velocity_ratio for r in group))))
    return cells


def _set_summary(cells: list[CellRecord]) -> SetSummary:
    """Means over `cells` (one set) of each model's errors (eq. 26)."""

    def mean(values):
        return float(np.mean(list(values)))

    table = {m: mean(c.predictions.calculated_impulse[m].average_error for c in cells)
             for m in TABLE_MODELS}
    return SetSummary(
        mean_average_error=table,
        mean_average_error_measured_impulse={
            m: mean(c.predictions.measured_impulse[m].average_error for c in cells)
            for m in MODELS},
        mean_per_impact_average_error={
            m: mean(c.per_impact_average_error.calculated_impulse[m].mean for c in cells)
            for m in TABLE_MODELS},
        best_model=min(MODELS, key=lambda m: table[m]),
        crb_reduction_over_classical_percent=reduction_percent(table["classical"],
                                                               table["crb"]),
        commanded_change_mean_average_error=mean(
            c.commanded_change_mean.average_error for c in cells),
        model_errors_against_command={
            m: mean(c.commanded_change_mean.model_errors[m] for c in cells)
            for m in TABLE_MODELS})


def SummarizeSweep(benchmark: Benchmark, cells: list[CellRecord],
                   records: list[ImpactRecord]) -> SweepSummary:
    """Overall figures: mean Table I errors per model and set, the CRB
    reduction over classical, the best model, impulse and state statistics."""
    sets = {kind: _set_summary([c for c in cells if c.set == kind]) if
            any(c.set == kind for c in cells) else None for kind in ("normal", "tangential")}
    all_cells = {m: float(np.mean([c.predictions.calculated_impulse[m].average_error
                                   for c in cells])) for m in TABLE_MODELS}
    n_meas = np.array([c.measured_impulse_mean_W for c in cells])
    normal = MakeJobScene(*benchmark.scenario_source()).wall_normal_W
    iota_n = {m: np.array([normal @ c.predictions.calculated_impulse[m].impulse_W
                           for c in cells]) for m in ("crb", "gm", "classical")}
    measured_n = n_meas @ normal
    # Where the measured normal impulse lies between the GM (0) and CRB (1) ones.
    position = (measured_n - iota_n["gm"]) / (iota_n["crb"] - iota_n["gm"])
    return SweepSummary(
        normal=sets["normal"], tangential=sets["tangential"],
        all=AllCellsSummary(
            mean_average_error=all_cells,
            best_model=min(MODELS, key=lambda m: all_cells[m]),
            crb_reduction_over_classical_percent=reduction_percent(
                all_cells["classical"], all_cells["crb"])),
        impulse=ImpulseSummary(
            measured_over_calculated={m: mean_std(measured_n / iota_n[m]) for m in iota_n},
            gm_to_crb_position=mean_std(position),
            in_polyhedron_fraction=float(np.mean(
                [r.predictions.measured_impulse_in_polyhedron for r in records])),
            in_polyhedron_gm_fraction=float(np.mean(
                [r.predictions.measured_impulse_in_polyhedron_gm for r in records]))),
        state_spread=StateSpread(
            q_std=float(np.mean([np.mean(c.std_q) for c in cells])),
            v_std=float(np.mean([np.mean(c.std_v) for c in cells])),
            paper=PAPER_STATE_STD) if benchmark.repetitions > 1 else None,
        contact=ContactSummary(
            duration=mean_std([r.contact.duration for r in records]),
            detection_delay=mean_std([r.contact.detection_delay for r in records]),
            restitution=mean_std([r.post_impact.restitution for r in records]),
            max_velocity_ratio=float(max(r.max_velocity_ratio for r in records)),
            condition_number_M={c.name: next(
                cell.predictions.condition_number_M for cell in cells
                if cell.configuration == c.name) for c in benchmark.configurations}),
        paper=PaperFigures(table_i=PAPER_TABLE_I,
                           stated_reduction_percent=PAPER_REDUCTION_PERCENT,
                           table_i_reduction_percent=table_i_reduction_percent()))


def inside_polyhedron_fraction(records: list[ImpactRecord]) -> dict[str, float]:
    """Per W ('crb': eq. 20, 'gm': eq. 22), the fraction of the impacts whose
    impact-window impulse lies in the benchmark's impulse polyhedron built at
    their pre-impact state (QP paper eq. 12)."""
    return {w: float(np.mean([r.impact_window.inside_polyhedron[w] for r in records]))
            for w in INVERSE_INERTIAS}
