"""Beyond the paper: the non-synchronous grab (the QP paper's conclusion).

`SweepArrivalOffset` runs a dual-arm scenario for each arrival offset dt (the
right palm aimed to arrive dt after the left one) and reports, per run, the
far (later) palm's approach speed relative to the box against the
synchronised run's, its measured normal impulse against the synchronised
one, and whether each impulse lies in the one-body polyhedron (W_robot, the
paper's) and in the two-body one (W_robot + W_box).

    python -m impact_drake.dual_arm.desync diagrams/experiment2_desync.yaml \
        --offsets 0,0.01,0.02,0.03 --out out/desync.json
"""

import argparse
import copy
import json
import sys
from pathlib import Path

from impact_drake.dual_arm.scenario import LoadDualArmScenario
from impact_drake.dual_arm.simulation import RunDualArmSimulation
from impact_drake.dual_arm.summary import SummarizeDualArm

#: Simulated time after the first contact that each sweep run needs (s).
TIME_AFTER_CONTACT = 0.12


def _contact_figures(contact):
    keys = ("impact_time", "approach_speed_at_impact", "relative_approach_speed_at_impact",
            "normal_impulse", "normal_impulse_range_one_body", "normal_impulse_range_two_body",
            "impulse_inside_polyhedron", "impulse_inside_two_body_polyhedron", "impact_duration",
            "compression_end_time", "compression_impulse_W",
            "compression_impulse_inside_polyhedron",
            "compression_impulse_inside_two_body_polyhedron")
    return {key: contact.get(key) for key in keys}


def SweepArrivalOffset(scenario, offsets, duration, progress=True) -> list:
    """One record per offset: near (left) and far (right) contact figures,
    the measured impact time difference and the far side's ratios to the
    first offset's (the synchronised reference when offsets[0] = 0)."""
    records = []
    for offset in offsets:
        run = copy.deepcopy(scenario)
        run.dual_arm.arrival_offset = float(offset)
        if progress:
            print(f"arrival offset {offset * 1e3:.1f} ms", file=sys.stderr)
        summary = SummarizeDualArm(RunDualArmSimulation(run, duration=duration,
                                                        progress=progress))
        near, far = (_contact_figures(c) for c in summary["contacts"])
        records.append({"arrival_offset": float(offset),
                        "impact_time_difference": summary["impact_time_difference"],
                        "near": near, "far": far})
    reference = records[0]["far"]
    for record in records:
        far = record["far"]
        for key in ("relative_approach_speed_at_impact", "normal_impulse"):
            ok = far[key] is not None and reference[key]
            record[f"far_{key}_ratio_to_first"] = far[key] / reference[key] if ok else None
    return records


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario")
    parser.add_argument("--offsets", default="0,0.005,0.01,0.02,0.03",
                        help="arrival offsets in seconds, comma-separated")
    parser.add_argument("--out", default="out/desync.json")
    args = parser.parse_args(argv)
    try:
        offsets = [float(x) for x in args.offsets.split(",")]
    except ValueError:
        print(f"error: --offsets '{args.offsets}' is not a list of numbers", file=sys.stderr)
        return 2
    if not all(0.0 <= x <= 0.05 for x in offsets):
        print(f"error: --offsets '{args.offsets}' must be within [0, 0.05] s", file=sys.stderr)
        return 2
    scenario = LoadDualArmScenario(args.scenario)
    # Time to the synchronised contact at the reference speed, plus margin.
    duration = min(scenario.duration, 0.9 + max(offsets) + TIME_AFTER_CONTACT)
    records = SweepArrivalOffset(scenario, offsets, duration)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(records, indent=2) + "\n")
    print("offset_ms  dt_meas_ms  far_v_rel  far_v_rel/first  far_iota_n  far_iota_n/first  "
          "near_iota_n  near_in_1body  near_in_2body  far_in_1body  far_in_2body  "
          "compression (near, far): in_1body  in_2body")
    for r in records:
        n, f = r["near"], r["far"]
        fmt = lambda x: "None" if x is None else f"{x:.4f}"  # noqa: E731
        print(f"{r['arrival_offset'] * 1e3:9.1f}  {fmt(r['impact_time_difference'] and r['impact_time_difference'] * 1e3)}"
              f"  {fmt(f['relative_approach_speed_at_impact'])}"
              f"  {fmt(r['far_relative_approach_speed_at_impact_ratio_to_first'])}"
              f"  {fmt(f['normal_impulse'])}  {fmt(r['far_normal_impulse_ratio_to_first'])}"
              f"  {fmt(n['normal_impulse'])}  {n['impulse_inside_polyhedron']}"
              f"  {n['impulse_inside_two_body_polyhedron']}  {f['impulse_inside_polyhedron']}"
              f"  {f['impulse_inside_two_body_polyhedron']}"
              f"  ({n['compression_impulse_inside_polyhedron']}, "
              f"{f['compression_impulse_inside_polyhedron']})"
              f"  ({n['compression_impulse_inside_two_body_polyhedron']}, "
              f"{f['compression_impulse_inside_two_body_polyhedron']})")
    print(f"Records: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
