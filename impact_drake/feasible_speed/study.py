"""`impact-drake feasible-speed`'s study: at a scenario's impact posture (and
optionally postures sampled along the arm's self-motion at the same contact
point, normal and tool orientation, and the posture optimised for one form's
limit), each form's model limit (form_limits.py) against the simulated safe
speeds (safe_speed.py): the closed loop of the controller under test
(`simulated_safe_speed`) and the reference controller's baseline
(`reference_safe_speed`), each form's efficiency against each."""

import dataclasses
import sys
import time

import numpy as np

from impact_drake.batch import LoadJobScenario, MakeJobScene
from impact_drake.form_limits import FORMS, CalcPostureLimits
from impact_drake.posture_optimizer import OptimizeImpactPosture
from impact_drake.postures import (
    TRACE_STEP, ImpactPosture, ImpactPostureSolver, ImpactTarget, SampleImpactPostures,
    SceneWallBox)
from impact_drake.feasible_speed.safe_speed import FindSimulatedSafeSpeeds
from impact_drake.scenario import ImpactAwareQpConfig

#: The seed of --postures' posture set.
POSTURE_SEED = 0

#: The form a scenario with a `controller.calibrated_set` adds to FORMS.
CALIBRATED = "calibrated"


def study_forms(limits: dict) -> tuple[str, ...]:
    """The forms of a study, in table order: form_limits.FORMS, then the
    calibrated form when its `limits` hold one (a scenario with a set)."""
    return FORMS + ((CALIBRATED,) if CALIBRATED in limits else ())


def form_efficiencies(limits: dict, safe_speed: float | None) -> dict:
    """Each form's speed / the simulated safe contact speed, and whether it is
    safe (its speed at or below the highest contact speed the simulation
    held)."""
    out = {}
    for form in study_forms(limits["limits"]):
        speed = limits["limits"][form]["speed"]
        out[form] = {"efficiency": None if safe_speed is None or speed is None
                     else speed / safe_speed,
                     "safe": None if safe_speed is None or speed is None
                     else bool(speed <= safe_speed)}
    return out


#: Per oracle (safe_speed.ORACLES): its keys in the study (safe speed,
#: efficiencies) and its name in the warnings.
ORACLE_KEYS = {"closed_loop": ("simulated_safe_speed", "efficiency", "closed loop"),
               "reference": ("reference_safe_speed", "reference_efficiency",
                             "reference baseline"),
               "braking": ("braking_safe_speed", "braking_efficiency", "braking approach")}


def StudyWarnings(study: dict) -> list[str]:
    """The study's warnings, as every summary has them: each form whose model
    limit an oracle's simulated impact breaks (the closed loop's, the
    baseline's or the braking approach's), and every unsafe speed found
    below a safe one."""
    warnings = []
    for key, efficiency_key, loop in ORACLE_KEYS.values():
        oracle = study.get(key)
        if not oracle:
            continue
        for form, entry in (study.get(efficiency_key) or {}).items():
            # frictionless_normal is a reference figure, not a controller form.
            if entry["safe"] is False and form != "frictionless_normal":
                warnings.append(
                    f"{form}: its model limit {study['limits'][form]['speed']:.4f} m/s is "
                    f"{entry['efficiency']:.2f}x the {loop}'s simulated safe contact speed "
                    f"{oracle['contact_velocity']:.4f} m/s: unsafe in that loop")
        if oracle.get("unsafe_pockets"):
            warnings.append(f"{loop}: unsafe at " + ", ".join(
                f"{x:.4f}" for x in oracle["unsafe_pockets"]) + " m/s, below a safe speed: "
                "the verdict is not monotone there")
    return warnings


def _stats(values) -> dict:
    values = [v for v in values if v is not None]
    if not values:
        return {"min": None, "median": None, "max": None}
    return {"min": float(np.min(values)), "median": float(np.median(values)),
            "max": float(np.max(values))}


def OptimizedPostureBlock(scenario, scene, solver, q_impact, target, form: str) -> dict:
    """feasible_speed.json's `optimized_posture` without its safe speeds
    (docs/output.md): the best posture of `form`, its model limits, its
    clearances, the search's profile, and the overlay's start posture."""
    best = OptimizeImpactPosture(scenario, scene, q_impact, target, form)
    start = best.start
    X_WT, _ = solver.ToolPose(best.q)
    return {
        "form": form, "q": best.q.tolist(), "speed": best.speed,
        "scenario_speed": best.scenario_speed, "gain": best.speed / best.scenario_speed,
        "branch": best.branch, "swivel_deg": best.swivel_deg,
        "scenario_swivel_deg": solver.SwivelAngle(q_impact),
        "contact_point_error_m": float(np.linalg.norm(X_WT.translation() - target.point_W)),
        "normal_error": float(np.linalg.norm(X_WT.rotation() @ target.tool_axis_T
                                             + target.normal_W)),
        **CalcPostureLimits(scenario, scene, best.q),
        "clearances": best.check.to_json(),
        "search": {"evaluations": best.evaluations, "trace_step_rad": TRACE_STEP,
                   "profiles": [dataclasses.asdict(p) for p in best.profiles]},
        "overlay": {"initial_q": start.q.tolist(), "impact_q": start.impact_q.tolist(),
                    "impact_q_error_rad": float(np.linalg.norm(start.impact_q - best.q)),
                    "impact_q_limit": start.impact_speed, "start_check": start.check.to_json()},
    }


def _SimulateOracles(scenario_path, overrides, scenario, postures, per_posture, optimized,
                     num_workers, scheduler, progress, braking) -> None:
    """Each oracle's safe speed and the forms' efficiencies into each
    posture's entry (`per_posture`, then `optimized`'s): the closed loop of
    the form under test, the reference baseline (a reference-controller
    scenario's closed loop is that baseline) and, with `braking`, the
    braking oracle at the first posture."""
    simulated = postures + ([np.asarray(optimized["q"])] if optimized else [])
    entries = per_posture + ([optimized] if optimized else [])
    runs = [("closed_loop", simulated, entries)]
    if isinstance(scenario.controller, ImpactAwareQpConfig):
        runs.append(("reference", simulated, entries))
        if braking:
            runs.append(("braking", simulated[:1], entries[:1]))
    for oracle, qs, targets in runs:
        key, efficiency_key, _ = ORACLE_KEYS[oracle]
        if progress:
            print(f"Scanning and bisecting the safe speed ({oracle.replace('_', ' ')}) "
                  f"at {len(qs)} posture(s) ...", file=sys.stderr)
        safe = FindSimulatedSafeSpeeds(scenario_path, overrides, qs, num_workers=num_workers,
                                       scheduler=scheduler, progress=progress, oracle=oracle)
        for entry, result in zip(targets, safe):
            entry[key] = result.to_json()
            entry[efficiency_key] = form_efficiencies(entry, result.contact_speed)


def RunFeasibleSpeedStudy(scenario_path: str, overrides: tuple, num_postures: int = 1,
                          num_workers: int = 1, scheduler: str | None = None,
                          simulate: bool = True, progress: bool = True,
                          optimize_form: str | None = None, braking: bool = False) -> dict:
    """The study's JSON (docs/output.md, `feasible_speed.json`). The first
    posture is the scenario's impact posture; `num_postures` > 1 adds ones
    along the self-motion (postures.SampleImpactPostures); `optimize_form`
    (a name of form_limits.FORMS) adds `optimized_posture`, the posture with
    that form's highest limit (OptimizedPostureBlock), simulated with the
    others; `braking` (a QP scenario) adds the braking oracle's
    `braking_safe_speed` at the first posture."""
    start = time.perf_counter()
    scenario = LoadJobScenario(scenario_path, tuple(overrides))
    scene = MakeJobScene(scenario_path, tuple(overrides))
    solver = ImpactPostureSolver(scene.controller_model)
    target, R_WT = ImpactTarget(solver, np.asarray(scenario.initial_q, float),
                                scene.wall_normal_W, scene.wall_point_W)
    q_impact = ImpactPosture(solver, np.asarray(scenario.initial_q, float), target, R_WT)
    target = dataclasses.replace(target, wall_box=SceneWallBox(scenario, scene))
    postures = (SampleImpactPostures(solver, q_impact, target, num_postures, POSTURE_SEED)
                if num_postures > 1 else [q_impact])
    per_posture = [{"q": q.tolist(), **CalcPostureLimits(scenario, scene, q)} for q in postures]
    optimized = None
    if optimize_form is not None:
        if progress:
            print(f"Searching the self-motion for the highest {optimize_form} limit ...",
                  file=sys.stderr)
        optimized = OptimizedPostureBlock(scenario, scene, solver, q_impact, target,
                                          optimize_form)
    if simulate:
        _SimulateOracles(scenario_path, tuple(overrides), scenario, postures, per_posture,
                         optimized, num_workers, scheduler, progress, braking)
    first = per_posture[0]
    study = {
        "scenario": scenario_path, "overrides": list(overrides),
        "plant_drive_model": scenario.plant_drive_model,
        "controller_model": scenario.controller_model,
        "posture": {"q": first["q"], "contact_point_W": target.point_W.tolist(),
                    "normal_W": scene.wall_normal_W.tolist()},
        **{key: first[key] for key in ("effective_mass", "limits", "factors", "paper")},
        "simulated_safe_speed": first.get("simulated_safe_speed"),
        "efficiency": first.get("efficiency"),
        "reference_safe_speed": first.get("reference_safe_speed"),
        "reference_efficiency": first.get("reference_efficiency"),
        **{key: first[key] for key in ("braking_safe_speed", "braking_efficiency")
           if key in first},
    }
    study["warnings"] = StudyWarnings(study)
    if optimized is not None:
        study["optimized_posture"] = optimized
        study["warnings"] += [f"optimized posture: {w}" for w in StudyWarnings(optimized)]
    if num_postures > 1:
        spread = np.std(np.array(postures), axis=0)
        study["postures"] = {
            "count": len(postures), "seed": POSTURE_SEED, "sampling": "self_motion",
            "q_std_rad": spread.tolist(), "per_posture": per_posture,
            "stats": {**{form: _stats(p["limits"][form]["speed"] for p in per_posture)
                         for form in study_forms(first["limits"])},
                      **{key: _stats(p[key]["speed"] for p in per_posture if p.get(key))
                         for key in ("simulated_safe_speed", "reference_safe_speed")}}}
    study["wall_time"] = time.perf_counter() - start
    return study


def FormatFeasibleSpeedTable(study: dict) -> str:
    """A Markdown table of the study: one row per form at the impact posture
    and, with postures, the min / median / max of each."""
    safe = study["simulated_safe_speed"]
    reference = study.get("reference_safe_speed")
    lines = [f"# Feasible contact speed: {study['scenario']}", "",
             f"plant `{study['plant_drive_model']}`, controller model "
             f"`{study['controller_model']}`; effective mass along the normal: "
             + ", ".join(f"{k} {v:.2f} kg" for k, v in study["effective_mass"].items()
                         if v is not None), "",
             "| form | speed, m/s | binding | efficiency | safe | reference efficiency | "
             "reference safe |", "|---|---|---|---|---|---|---|"]
    forms = study_forms(study["limits"])
    for form in forms:
        limit = study["limits"][form]
        eff = (study["efficiency"] or {}).get(form, {})
        ref = (study.get("reference_efficiency") or {}).get(form, {})
        lines.append(f"| {form} | {limit['speed']:.4f} | {_binding(limit['binding'])}"
                     f" | {_fmt(eff.get('efficiency'), '.2f')} | {_fmt(eff.get('safe'))} | "
                     f"{_fmt(ref.get('efficiency'), '.2f')} | {_fmt(ref.get('safe'))} |")
    braking = study.get("braking_safe_speed")
    for name, oracle in (("simulated safe speed (closed loop)", safe),
                         ("reference safe speed (baseline)", reference),
                         ("simulated safe speed (braking approach)", braking)):
        if oracle is None:
            continue
        binding = oracle.get("binding")
        lines.append(f"| {name} | {_fmt(oracle['speed'], '.4f')} | "
                     + (f"joint {binding['joint']} {binding['quantity']} "
                        f"{binding['ratio']:.2f}" if binding else "-")
                     + f" | scan + bisection to {oracle['tolerance']:.0%}, "
                     f"{oracle['impacts_simulated']} impacts | - | - | - |")
    lines += ["", "Efficiency: the form's model limit divided by the oracle's simulated "
              "safe speed (1 would use every m/s the simulation holds; above 1, the form "
              "is unsafe in that loop)."]
    if braking is not None:
        lines.append("Against the braking approach (the scenario's own start and reference "
                      "velocity, braking in its aware zone): " + ", ".join(
                          f"{form} {_fmt(entry['efficiency'], '.2f')}"
                          + ("" if entry["safe"] is not False else " (unsafe)")
                          for form, entry in study["braking_efficiency"].items()) + ".")
    for name, oracle in (("closed loop", safe), ("reference", reference),
                         ("braking", braking)):
        if oracle and oracle.get("unsafe_pockets"):
            lines.append(f"Unsafe speeds below a safe one ({name}): "
                         + ", ".join(f"{x:.4f}" for x in oracle["unsafe_pockets"]) + " m/s.")
    if safe is not None and safe.get("link_torque_jump"):
        lines += ["", "Peak link-side torque jump |delta tau_J| at the simulated safe "
                  "speed, N m: " + ", ".join(f"{x:.1f}" for x in safe["link_torque_jump"])]
    factors = study["factors"]
    lines += ["", f"Factors: restitution plane x{factors['restitution']:.2f}, friction "
              f"x{factors['friction']:.2f}, effective mass against GM "
              f"x{factors['effective_mass']:.2f}; the paper's {study['paper']['speed']} m/s "
              "implies a frictionless normal effective mass of "
              + ", ".join(f"{v:.2f} kg ({k})" for k, v in
                          study["paper"]["implied_effective_mass"].items())]
    if "postures" in study:
        stats = study["postures"]["stats"]
        lines += ["", f"Over {study['postures']['count']} postures (seed "
                  f"{study['postures']['seed']}):", "",
                  "| form | min | median | max |", "|---|---|---|---|"]
        for key in (*forms, "simulated_safe_speed", "reference_safe_speed"):
            s = stats[key]
            lines.append(f"| {key} | {_fmt(s['min'], '.4f')} | {_fmt(s['median'], '.4f')} | "
                         f"{_fmt(s['max'], '.4f')} |")
    if "optimized_posture" in study:
        lines += [""] + _optimized_posture_lines(study["optimized_posture"])
    return "\n".join(lines) + "\n"


def _optimized_posture_lines(block: dict) -> list[str]:
    """The table's section on the optimised posture."""
    c = block["clearances"]
    lines = [f"Optimised impact posture for the {block['form']} form (branch "
             f"{block['branch']}, swivel {block['swivel_deg']:.1f} deg; the scenario's "
             f"{block['scenario_swivel_deg']:.1f}): q = "
             + "[" + ", ".join(f"{x:.3f}" for x in block["q"]) + "]", "",
             f"- {block['form']} limit {block['speed']:.4f} m/s against "
             f"{block['scenario_speed']:.4f} at the scenario's posture (x{block['gain']:.2f}); "
             + ", ".join(f"{form} {limit['speed']:.4f}" for form, limit
                         in block["limits"].items()),
             f"- clearances: joint {c['margin_joint']} {c['joint_margin_rad']:.3f} rad from its "
             f"limit (>= {c['required']['joint_margin_rad']}), {c['wall_body']} "
             f"{c['wall_clearance_m']:.3f} m from the wall (>= "
             f"{c['required']['wall_clearance_m']}), {' / '.join(c['self_pair'])} "
             f"{c['self_clearance_m']:.3f} m apart (>= {c['required']['self_clearance_m']})"]
    for name, key in (("closed loop", "simulated_safe_speed"),
                      ("reference", "reference_safe_speed")):
        oracle = block.get(key)
        if oracle:
            binding = oracle.get("binding")
            lines.append(f"- simulated safe speed ({name}): {_fmt(oracle['speed'], '.4f')} "
                         f"m/s commanded, {_fmt(oracle['contact_velocity'], '.4f')} at contact"
                         + (f"; binding joint {binding['joint']} {binding['quantity']} "
                            f"{binding['ratio']:.2f}" if binding else ""))
    return lines


def _binding(binding: dict | None) -> str:
    """A limit's binding row: `joint J quantity`, the quantity alone where no
    joint binds (the calibrated set's max_speed), `-` for none."""
    if binding is None:
        return "-"
    return (binding["quantity"] if binding["joint"] is None
            else f"joint {binding['joint']} {binding['quantity']}")


def _fmt(value, spec: str = "") -> str:
    return "-" if value is None else format(value, spec)


def study_posture_table(study: dict) -> list[dict]:
    """Per posture: each form's speed and the simulated safe speed, sorted by
    the simulated safe speed (then the robust speed)."""
    rows = [{**{form: p["limits"][form]["speed"] for form in study_forms(p["limits"])},
             "simulated_safe_speed": (p.get("simulated_safe_speed") or {}).get("speed")}
            for p in study["postures"]["per_posture"]]
    return sorted(rows, key=lambda r: (r["simulated_safe_speed"] or 0.0, r["robust"]))
