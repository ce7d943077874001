"""The humanoid kind of scenario (Experiment 2 on the floating-base G1, a
file with `humanoid:`) in the registry of impact_drake/kinds.py."""

from impact_drake.humanoid.scenario import (
    HumanoidScenarioWarnings, LoadHumanoidScenario, ValidateHumanoidScenario)
from impact_drake.kinds import ScenarioKind, SimulationRun
from impact_drake.scenario import ApplyOverrides, ScenarioFiles
from impact_drake.verdict import PolyhedronVerdict, SafetyVerdict


def _override(scenario, overrides):
    return ApplyOverrides(scenario, overrides,
                          validate=lambda overridden: ValidateHumanoidScenario(overridden, ""))


def _inputs(path, scenario):
    return ScenarioFiles(path)


def _make_diagram(scenario):
    from impact_drake.humanoid.diagram import MakeGrabDiagram  # deferred: as in _simulate
    return MakeGrabDiagram(scenario).diagram


def _check(scenario):
    """The diagram built once headless (its errors before Meshcat and
    folders), then the scenario's warnings."""
    _make_diagram(scenario)
    return HumanoidScenarioWarnings(scenario)


def _simulate(scenario, meshcat, duration, record, warnings):
    # deferred: the Diagram's systems and matplotlib, which the registry's readers do not need
    from impact_drake.humanoid.plots import WriteGrabPlots
    from impact_drake.humanoid.simulation import RunHumanoidSimulation, SummarizeHumanoid
    result = RunHumanoidSimulation(scenario, meshcat=meshcat, duration=duration, record=record)
    summary = SummarizeHumanoid(result, warnings)

    def write_plots(directory, name):
        return WriteGrabPlots(result.built, result.root_context, summary, result.tracks,
                              directory)
    return SimulationRun(summary=summary, write_plots=write_plots, lines=ConsoleLines(summary),
                         warnings=summary["warnings"][len(warnings):])


def ConsoleLines(summary: dict) -> list:
    """The run's figures, then a `verdict:` line per palm (its contact speed,
    safe or not with the tightest bound, the impulse against its polyhedron)."""
    difference = summary["hypothesis_h2_2"]["impact_time_difference"]
    boxes = len(summary["boxes"])
    lines = [f"real-time factor {summary['real_time_factor']:.2f}; {summary['form']} form; "
             + ("" if boxes == 1 else f"{boxes} boxes, the largest ") + "impact time difference "
             + ("none" if difference is None else f"{difference * 1e3:.1f} ms")
             + f" (H-2.2 holds: {summary['hypothesis_h2_2']['holds']}); H-2.1 holds: "
             f"{summary['hypothesis_h2_1']['holds']}; pelvis tilt max "
             f"{summary['pelvis_tilt_max_deg']:.2f} deg, capture margin min "
             f"{summary['capture_margin_min'] * 100:.1f} cm"]
    for contact in summary["contacts"]:
        if contact.get("verdict") is None:
            lines.append(f"verdict: {contact['name']}: no impact measured (see the warnings)")
            continue
        lines.append(
            f"verdict: {contact['name']}: contact speed "
            f"{contact['approach_speed_at_impact']:.4f} m/s; "
            f"{SafetyVerdict.FromJson(contact['verdict']).sentence()}; measured impulse "
            f"n.iota {contact['normal_impulse']:.3g} N s over the contact's force transient "
            f"({contact['impact_duration'] * 1e3:.1f} ms), "
            + PolyhedronVerdict(**contact["polyhedron_verdict"]).sentence())
    return lines


HUMANOID = ScenarioKind(
    name="humanoid", Load=LoadHumanoidScenario, Override=_override, Inputs=_inputs,
    MakeDiagram=_make_diagram, Check=_check, Simulate=_simulate,
    lacks="no single arm's impact state: a floating-base G1 with two palms and no "
          "feasible-speed oracle or fault injection (its contacts[] verdicts come from "
          "impact-drake simulate)")
