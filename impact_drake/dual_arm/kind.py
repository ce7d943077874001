"""The dual-arm kind of scenario (Experiment 2, a file with `dual_arm:`) in
the registry of impact_drake/kinds.py."""

from impact_drake.dual_arm.scenario import LoadDualArmScenario, ValidateDualArmScenario
from impact_drake.kinds import ScenarioKind, SimulationRun
from impact_drake.scenario import ApplyOverrides, ScenarioFiles, resolve_model_path
from impact_drake.verdict import PolyhedronVerdict, SafetyVerdict


def _override(scenario, overrides):
    return ApplyOverrides(scenario, overrides,
                          validate=lambda overridden: ValidateDualArmScenario(overridden, ""))


def _inputs(path, scenario):
    return [*ScenarioFiles(path), resolve_model_path(scenario.directives)]


def _make_diagram(scenario):
    from impact_drake.dual_arm.diagram import MakeDualArmDiagram  # deferred: as in _simulate
    return MakeDualArmDiagram(scenario).diagram


def _check(scenario):
    """The diagram built once headless (its errors before Meshcat and folders);
    the dual-arm kind has no scene-dependent warnings."""
    _make_diagram(scenario)
    return []


def _simulate(scenario, meshcat, duration, record, warnings):
    # deferred: the Diagram's systems and matplotlib, 0.6 s the registry's readers skip
    from impact_drake.dual_arm.plots import WriteDualArmPlots
    from impact_drake.dual_arm.simulation import RunDualArmSimulation
    from impact_drake.dual_arm.summary import SummarizeDualArm
    result = RunDualArmSimulation(scenario, meshcat=meshcat, duration=duration, record=record)
    summary = SummarizeDualArm(result)

    def write_plots(directory, name):
        return WriteDualArmPlots(result, directory, name, summary)
    lines = []
    for contact in summary.contacts:
        if contact.impact_time is None:
            lines.append(f"{contact.name}: no impact")
            continue
        poly = contact.polyhedron_verdict
        lines.append(f"{contact.name}: impact at {contact.impact_time:.4f} s, approach "
                     f"speed {contact.approach_speed_at_impact:.4f} m/s; "
                     f"{SafetyVerdict.FromJson(contact.verdict).sentence()}; measured "
                     f"impulse {[round(x, 4) for x in contact.impulse_W]} N s over the "
                     f"contact's force transient ({contact.impact_duration * 1e3:.1f} ms), "
                     + ("no polyhedron" if poly is None
                        else PolyhedronVerdict(**poly).sentence()))
    difference = summary.impact_time_difference
    difference = "none" if difference is None else f"{difference:.4f} s"
    lines.append(f"impact time difference {difference}; box lifted "
                 f"{summary.box_lift_height:.3f} m, held: {summary.box_held}")
    return SimulationRun(summary=summary.to_json(), write_plots=write_plots, lines=lines,
                         warnings=list(summary.warnings))


DUAL_ARM = ScenarioKind(name="dual-arm", Load=LoadDualArmScenario, Override=_override,
                        Inputs=_inputs,
                        MakeDiagram=_make_diagram, Check=_check, Simulate=_simulate)
