"""Learning online (`controller.calibration: online`, issue 29 section 2): the
same spot hit again and again, the calibrated set refitted after every
detected impact, and the speed stepping up only as far as the extrapolation
rule allows.

Each hit is one run of the scenario from its own start (the loop that uses the
set; impacts.py), the set carried from one hit to the next; the run ends
SETTLE_TIME after its detection. The hits, in order:

  - the first MIN_IMPACTS are calibration impacts (impacts.py: the robust rows
    held to the calibration speeds, the lowest over [SPEED_FRACTION_LOW, 1] x
    the calibration ceiling);
  - then each hit runs the calibrated form on the set fitted to every hit so
    far (its model limit and the set's max_speed hold its approach);
  - a hit whose measured impulse is outside the set it ran with (its
    summary's `calibration` block: a mismatch) sends the next hit back to the
    predicted set, with its approach held to the fastest contact speed whose
    impulse was inside the set (the predicted form alone is not safe here,
    docs/testbed.md section 11); the hit after that runs a new fit again.
"""

import dataclasses
import sys

from impact_drake.calibration.impacts import (
    CALIBRATION_LOOP_FORM, ApproachScenario, RunApproach, RunCalibrationImpact,
    calibration_speeds)
from impact_drake.calibration.study import CalibratedSetOf, FindCalibrationPosture
from impact_drake.feasible_speed.safe_speed import FindSimulatedSafeSpeeds
from impact_drake.form_limits import CalcPostureLimits
from impact_drake.impact.calibrated_impulses import MIN_IMPACTS
from impact_drake.calibration_mismatch import FALLBACK_FORM

def _hit_json(impact, form: str, limit: float | None, calibration: dict | None) -> dict:
    tightest = impact.verdict["tightest"]
    return {"form": form, "commanded_speed": impact.commanded_speed,
            "contact_speed": impact.contact_speed, "model_limit": limit,
            "impulse_W": impact.impulse_W, "safe": impact.verdict["safe"],
            "largest_bound_ratio": tightest["ratio"], "binding": tightest,
            "inside_set": None if calibration is None else calibration["inside"],
            "mismatch": None if calibration is None else calibration["mismatch"]}


def RunOnlineLearning(scenario_path: str, overrides: tuple, scenario, scene, hits: int,
                      progress: bool = True) -> tuple:
    """(the learning run's JSON, `learning.json` (docs/calibration.md), the
    CalibratedSetConfig fitted to every hit): every hit's form, speeds,
    impulse and verdict, that set, and the closed-loop oracle's safe contact
    speed at the posture (feasible_speed.safe_speed, one worker). The hits end
    early, `stopped` saying why, when a refitted set admits no approach
    speed."""
    n = scene.wall_normal_W
    posture = FindCalibrationPosture(scenario, scene)
    runs, entries, inside_speeds, mismatched, stopped = [], [], [], False, None
    for hit in range(hits):
        if hit < MIN_IMPACTS:
            speed = calibration_speeds(posture.ceiling, MIN_IMPACTS)[hit]
            impact, form, limit, calibration = (RunCalibrationImpact(scenario, speed),
                                                CALIBRATION_LOOP_FORM, None, None)
        else:
            config, _ = CalibratedSetOf(runs, n, scenario, posture.q, "online")
            form = FALLBACK_FORM if mismatched else "calibrated"
            cap = max(inside_speeds) if mismatched else None
            controller = dataclasses.replace(scenario.controller, form=form, robust=None,
                                             calibrated_set=config, max_approach_speed=cap)
            run_scenario = dataclasses.replace(scenario, controller=controller)
            limit = CalcPostureLimits(run_scenario, scene, posture.q)["limits"][form]["speed"]
            limit = limit if cap is None else min(limit, cap)
            if not limit > 0:
                stopped = f"the set refitted after hit {hit} admits no approach speed"
                break
            impact, summary = RunApproach(ApproachScenario(scenario, controller, limit), limit)
            calibration = summary.calibration
        if progress:
            print(f"hit {hit + 1}/{hits} ({form}): {impact.contact_speed:.4f} m/s, largest "
                  f"bound ratio {impact.verdict['tightest']['ratio']:.2f}", file=sys.stderr)
        mismatched = calibration is not None and not calibration["inside"]
        if form == CALIBRATION_LOOP_FORM or (calibration and calibration["inside"]):
            inside_speeds.append(impact.contact_speed)
        runs.append(impact)
        entries.append(_hit_json(impact, form, limit, calibration))
    if progress:
        print("the closed-loop oracle's safe speed at the posture ...", file=sys.stderr)
    oracle = FindSimulatedSafeSpeeds(scenario_path, overrides, [posture.q], progress=progress)[0]
    config, _ = CalibratedSetOf(runs, n, scenario, posture.q, "online")  # every hit's
    report = {"oracle_safe_contact_speed": oracle.contact_speed,
            "posture": {"q": posture.q.tolist(), "contact_point_W":
                        posture.target.point_W.tolist(), "normal_W": n.tolist()},
            "ceiling": posture.ceiling, "hits": entries, "stopped": stopped,
            "bounds_broken": sum(len(run.verdict["broken"]) for run in runs),
            "mismatches": sum(1 for e in entries if e["inside_set"] is False),
            "calibrated_set": dataclasses.asdict(config)}
    return report, config


def learning_table(learning: dict) -> str:
    """The console's summary of a learning run (Markdown)."""
    lines = ["# Learning online", "", "| hit | form | model limit, m/s | contact, m/s | "
             "largest bound ratio | in its set |", "|---|---|---|---|---|---|"]
    for i, hit in enumerate(learning["hits"]):
        limit = "-" if hit["model_limit"] is None else f"{hit['model_limit']:.4f}"
        inside = {None: "-", True: "yes", False: "NO"}[hit["inside_set"]]
        lines.append(f"| {i + 1} | {hit['form']} | {limit} | {hit['contact_speed']:.4f} | "
                     f"{hit['largest_bound_ratio']:.2f} | {inside} |")
    oracle = learning["oracle_safe_contact_speed"]
    if learning["stopped"]:
        lines += ["", f"stopped: {learning['stopped']}"]
    lines += ["", f"closed-loop oracle's safe contact speed: "
              f"{'-' if oracle is None else f'{oracle:.4f} m/s'}; bounds broken: "
              f"{learning['bounds_broken']}; mismatches: {learning['mismatches']}"]
    return "\n".join(lines) + "\n"
