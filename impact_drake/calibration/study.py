"""`impact-drake calibrate`'s study: the calibration impacts at the scenario's
impact posture (impacts.py), the fitted set (impact/calibrated_impulses.py),
its model limit, and the scenario overlay that runs the calibrated form
(`calibration.yaml`)."""

import dataclasses
import sys
from pathlib import Path

import numpy as np
import yaml

from impact_drake.calibration.impacts import (
    CALIBRATION_LOOP_FORM, CEILING_FORMS, SPEED_FRACTION_LOW, RunCalibrationImpact,
    calibration_speeds, speed_warnings)
from impact_drake.errors import ImpactDrakeError
from impact_drake.form_limits import CalcPostureLimits
from impact_drake.impact import calibrated_impulses as fit
from impact_drake.postures import ImpactPosture, ImpactPostureSolver, ImpactTarget
from impact_drake.scenario import CalibratedSetConfig, LoadScenario, ResolveCalibratedSet

#: The rules as calibration.json states them.
RULES = {
    "speeds": f"evenly spaced over [{SPEED_FRACTION_LOW:g}, 1] x the lower of the "
              f"{' and '.join(CEILING_FORMS)} forms' model limits at the impact posture",
    "loop": "the scenario's own run: its start, reference velocity, QP (aware rows of the "
            f"{CALIBRATION_LOOP_FORM} form, max_approach_speed = the speed), rate limiter, "
            "detector and switch",
    "model": "along n, t, l the impulse is offset + slope x approach speed (least squares)",
    "margin": f"offsets +- (max({fit.MARGIN_SIGMAS:g} x the prediction spread at "
              f"max_speed, largest residual) + {fit.MARGIN_FLOOR:g} |offset|), "
              f"slopes +- {fit.MARGIN_FLOOR:g} |slope|, on each axis",
    "extrapolation": f"the fitted lines up to {fit.EXTRAPOLATION_FACTOR:g} x the fastest "
                     "calibration speed; no faster approach",
}


class OverlayError(ImpactDrakeError):
    """A --set override that calibration.yaml cannot record."""


@dataclasses.dataclass(frozen=True)
class Calibration:
    """The study's JSON (`calibration.json`, docs/calibration.md) and the
    text of `calibration.yaml`."""
    report: dict
    overlay: str


def _impact_json(impact, normal, restitution) -> dict:
    verdict = impact.verdict
    return {"commanded_speed": impact.commanded_speed, "contact_speed": impact.contact_speed,
            "impulse_W": impact.impulse_W, "impulse_duration": impact.impulse_duration,
            "normal_impulse_per_speed": float(np.asarray(impact.impulse_W) @ normal
                                              / impact.contact_speed),
            "restitution": float(restitution), "safe": verdict["safe"],
            "tightest": verdict["tightest"], "broken": verdict["broken"]}


def overrides_mapping(overrides) -> dict:
    """The --set overrides (dotted.key=VALUE, in order) as one nested mapping;
    OverlayError for one that calibration.yaml cannot record (the command
    checks them before any impact)."""
    merged = {}
    for override in overrides:
        key, _, value = override.partition("=")
        try:
            entry = yaml.safe_load(value)
        except yaml.YAMLError:
            raise OverlayError(f"--set {override}: a value with a YAML tag cannot be "
                               "recorded in calibration.yaml; put it in the scenario file") \
                from None
        names = key.strip().split(".")
        for name in reversed(names):
            entry = {name: entry}
        _merge(merged, entry)
    return merged


def _merge(into: dict, entry: dict) -> None:
    for key, value in entry.items():
        if isinstance(value, dict) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = value


def CalibrationOverlay(scenario_path: str, overrides, scenario, config) -> str:
    """calibration.yaml: `scenario_path` (absolute) with the --set overrides
    and the calibrated form with its set; loaded once here (ScenarioError
    when it would not load)."""
    controller = {"form": "calibrated", "calibration": "offline",
                  "calibrated_set": dataclasses.asdict(config)}
    if scenario.controller.robust is not None:  # the deprecated spelling would contradict
        controller["robust"] = None
    text = overlay_text(scenario_path, overrides, {"controller": controller})
    LoadScenario(data=text)
    return text


def overlay_text(scenario_path: str, overrides, form_block: dict) -> str:
    """The text of a calibration.yaml: `base:` the scenario (absolute), the
    --set overrides, then `form_block` (the calibrated form's keys)."""
    overlay = {"base": scenario_path}
    _merge(overlay, overrides_mapping(overrides))
    _merge(overlay, form_block)
    return ("# The calibrated form of the impact-aware QP, written by `impact-drake calibrate`"
            " (docs/calibration.md).\n" + yaml.safe_dump(overlay, sort_keys=False))


@dataclasses.dataclass(frozen=True)
class CalibrationPosture:
    """Where a calibration hits: the impact posture q (the scenario's approach
    meets the wall there), its contact target, the model limits there and the
    calibration ceiling (impacts.py)."""
    q: np.ndarray
    target: object
    limits: dict
    ceiling: float


def FindCalibrationPosture(scenario, scene) -> CalibrationPosture:
    """The CalibrationPosture of `scenario` (its Scene `scene`)."""
    solver = ImpactPostureSolver(scene.controller_model)
    initial_q = np.asarray(scenario.initial_q, float)
    target, R_WT = ImpactTarget(solver, initial_q, scene.wall_normal_W, scene.wall_point_W)
    q = ImpactPosture(solver, initial_q, target, R_WT)
    limits = CalcPostureLimits(scenario, scene, q)["limits"]
    return CalibrationPosture(q, target, limits,
                              min(limits[form]["speed"] for form in CEILING_FORMS))


def CalibratedSetOf(runs: list, normal: np.ndarray, scenario, q_contact: np.ndarray,
                    loop_form: str) -> tuple:
    """(the CalibratedSetConfig fitted to `runs` (CalibrationImpact), the
    axes' AxisFit) with where it was taken."""
    impulses = np.array([run.impulse_W for run in runs])
    speeds = np.array([run.contact_speed for run in runs])
    calibrated, fits = fit.FitCalibratedSet(impulses, speeds, normal)
    # A dual-arm scenario has no wall: its sets keep CalibratedSetConfig's default.
    wall = {"wall": scenario.wall} if hasattr(scenario, "wall") else {}
    return CalibratedSetConfig(
        normal_W=calibrated.normal.tolist(), tangent_W=calibrated.tangent.tolist(),
        offset_impulse=calibrated.offset.tolist(),
        impulse_per_speed=calibrated.per_speed.tolist(), max_speed=calibrated.max_speed,
        q_contact=list(map(float, q_contact)), **wall,
        plant_drive_model=scenario.plant_drive_model, loop_form=loop_form,
        speeds=speeds.tolist(), impulses_W=impulses.tolist()), fits


def SetReport(runs: list, normal: np.ndarray, config, fits) -> dict:
    """calibration.json's keys of one fitted set: its impacts (each with its
    restitution estimate), the bounds they broke, the fit and the set."""
    calibrated = ResolveCalibratedSet(config)
    restitution = fit.restitution_estimates(
        np.array(config.impulses_W), np.array([run.compression_impulse_W for run in runs]),
        normal)
    return {
        "impacts": [_impact_json(run, normal, c) for run, c in zip(runs, restitution)],
        "bounds_broken": sum(len(run.verdict["broken"]) for run in runs),
        "fit": {name: dataclasses.asdict(f) for name, f in zip(fit.AXES, fits)},
        "set": {"axes": dict(zip(fit.AXES, calibrated.axes.tolist())),
                "offset_impulse": calibrated.offset.tolist(),
                "impulse_per_speed": calibrated.per_speed.tolist(),
                "max_speed": calibrated.max_speed},
        "restitution": {"min": float(restitution.min()), "max": float(restitution.max())},
    }


def RunCalibration(scenario_path: str, overrides: tuple, scenario, scene, impacts: int,
                   progress: bool = True) -> Calibration:
    """The calibration of `scenario` (loaded from the absolute `scenario_path`
    with `overrides`; its Scene `scene`) from `impacts` impacts."""
    n = scene.wall_normal_W
    posture = FindCalibrationPosture(scenario, scene)
    q_contact, target, limits, ceiling = (posture.q, posture.target, posture.limits,
                                          posture.ceiling)
    runs = []
    for i, speed in enumerate(calibration_speeds(ceiling, impacts)):
        if progress:
            print(f"calibration impact {i + 1}/{impacts} at {speed:.4f} m/s", file=sys.stderr)
        runs.append(RunCalibrationImpact(scenario, speed))
    config, fits = CalibratedSetOf(runs, n, scenario, q_contact, CALIBRATION_LOOP_FORM)
    overlay = CalibrationOverlay(scenario_path, overrides, scenario, config)
    calibrated_limits = CalcPostureLimits(LoadScenario(data=overlay), scene, q_contact)
    report = {
        "scenario": scenario_path, "overrides": list(overrides), "rules": RULES,
        "posture": {"q": q_contact.tolist(), "contact_point_W": target.point_W.tolist(),
                    "normal_W": n.tolist()},
        "plant_drive_model": scenario.plant_drive_model, "wall": dataclasses.asdict(scenario.wall),
        "ceiling": {"speed": ceiling, "limits": {f: limits[f] for f in CEILING_FORMS}},
        **SetReport(runs, n, config, fits),
        "model_limits": {**{f: limits[f] for f in CEILING_FORMS},
                         "calibrated": calibrated_limits["limits"]["calibrated"]},
        "warnings": speed_warnings(runs),
    }
    return Calibration(report=report, overlay=overlay)


def calibration_table(report: dict) -> str:
    """The console's summary of a calibration (Markdown): one table, or one
    per arm of a dual-arm calibration (its `arms`)."""
    title = f"# Calibration: {Path(report['scenario']).name}"
    if "arms" not in report:
        return set_table(title, report)
    return "\n".join(set_table(f"{title}, {name} arm", arm)
                     for name, arm in report["arms"].items())


def set_table(title: str, report: dict) -> str:
    """calibration_table's table of one set's `report` (SetReport's keys and
    model_limits) under `title`."""
    lines = [title, "",
             "| impact | commanded, m/s | contact, m/s | n . iota, N s | per speed, kg | "
             "c_r | verdict |", "|---|---|---|---|---|---|---|"]
    for i, impact in enumerate(report["impacts"]):
        t = impact["tightest"]
        verdict = (("safe" if impact["safe"] else "UNSAFE")
                   + f", joint {t['joint']} {t['ratio']:.2f}")
        normal = impact["normal_impulse_per_speed"] * impact["contact_speed"]
        lines.append(f"| {i + 1} | {impact['commanded_speed']:.4f} | "
                     f"{impact['contact_speed']:.4f} | {normal:.4f} | "
                     f"{impact['normal_impulse_per_speed']:.2f} | {impact['restitution']:.2f} | "
                     f"{verdict} |")
    normal = report["fit"]["normal"]
    limits = report["model_limits"]
    calibrated = limits["calibrated"]
    binding = calibrated["binding"] or {}
    lines += ["", f"normal impulse fit: {normal['offset']:.4f} N s + {normal['slope']:.2f} kg x s "
              f"(residual spread {normal['spread']:.2g} N s); set valid up to "
              f"{report['set']['max_speed']:.4f} m/s",
              "model limits: " + ", ".join(f"{f} {limits[f]['speed']:.4f}" for f in limits)
              + f" m/s (calibrated binds at {binding.get('quantity')}"
              + (f", joint {binding['joint']})" if binding.get("joint") else ")"),
              f"bounds broken by the calibration impacts: {report['bounds_broken']}"]
    return "\n".join(lines) + "\n"
