"""The single-arm kind of scenario (Experiment 1, the benchmark's scene) in
the registry of impact_drake/kinds.py."""

from impact_drake.kinds import ScenarioKind, SimulationRun
from impact_drake.scenario import ApplyOverrides, LoadScenario, ScenarioFiles, resolve_model_path
from impact_drake.single_arm.scene_warnings import ScenarioWarnings
from impact_drake.verdict import PolyhedronVerdict, SafetyVerdict


def _inputs(path, scenario):
    return [*ScenarioFiles(path), resolve_model_path(scenario.directives)]


def _make_diagram(scenario):
    from impact_drake.single_arm.diagram import MakeSimulationDiagram  # deferred: as in _simulate
    return MakeSimulationDiagram(scenario).diagram


def _check(scenario):
    """The diagram built once headless (an error of the diagram comes before
    Meshcat and folders), then the scenario's warnings."""
    from impact_drake.single_arm.diagram import MakeSimulationDiagram  # deferred: as in _simulate
    return ScenarioWarnings(scenario, MakeSimulationDiagram(scenario).scene)


def _simulate(scenario, meshcat, duration, record, warnings):
    # deferred: the Diagram's systems and matplotlib, 0.6 s the registry's readers skip
    from impact_drake.single_arm.impact_report import AnalyzeImpact
    from impact_drake.single_arm.plots import WriteSimulationPlots
    from impact_drake.single_arm.simulation import RunSimulation
    from impact_drake.single_arm.summary import Summarize
    result = RunSimulation(scenario, meshcat=meshcat, duration=duration, record=record)
    report = AnalyzeImpact(result)
    summary = Summarize(result, report, warnings)

    def write_plots(directory, name):
        return WriteSimulationPlots(result, directory, name, report, summary)
    line = (f"real-time factor {summary.real_time_factor:.2f}; impact detected: "
            f"{summary.impact_detected}; contact impulse_W "
            f"{[round(x, 4) for x in summary.impulse_W]} N s to separation "
            f"({summary.impact_duration * 1e3:.1f} ms); "
            f"peak force {summary.peak_contact_force:.1f} N")
    return SimulationRun(summary=summary.to_json(), write_plots=write_plots,
                         lines=[line, VerdictLine(summary)],
                         warnings=summary.warnings[len(warnings):])


def VerdictLine(summary) -> str:
    """The run's answer on one line: the contact speed, safe or not with the
    tightest bound, and the measured impulse (whole contact) against the
    polyhedron with the reason."""
    if summary.verdict is None:
        return "verdict: no impact measured (see the warnings)"
    normal = sum(n * x for n, x in zip(summary.wall_normal_W, summary.impact_impulse_W))
    poly = summary.polyhedron_verdict
    return (f"verdict: contact speed {summary.contact_velocity_at_impact:.4f} m/s; "
            f"{SafetyVerdict.FromJson(summary.verdict).sentence()}; measured impulse "
            f"n.iota {normal:.3g} N s over the contact's force transient "
            f"({summary.impact_impulse_duration * 1e3:.1f} ms), "
            + ("no polyhedron (not approaching)" if poly is None
               else PolyhedronVerdict(**poly).sentence()))


SINGLE_ARM = ScenarioKind(name="single-arm", Load=LoadScenario, Override=ApplyOverrides,
                          Inputs=_inputs,
                          MakeDiagram=_make_diagram, Check=_check, Simulate=_simulate)
