"""The fault campaign (impact_drake/faults): its file, its jobs, its
violation rule, its counts and table, and the command's bad input."""

import dataclasses
import types

import pytest

from impact_drake.batch import RunInfo
from impact_drake.cli import main
from impact_drake.faults import CampaignError, FormatTable, LoadCampaign, MakeFaultJobs
from impact_drake.faults.aggregate import count_violations
from impact_drake.faults.config import FORMS
from impact_drake.faults.jobs import NOMINAL, JobScenario
from impact_drake.faults.measure import violations
from impact_drake.faults.records import VIOLATIONS, CampaignResults, FaultImpactRecord
from impact_drake.paths import DIAGRAMS_DIR
from impact_drake.verdict import JudgeBounds

CAMPAIGN = DIAGRAMS_DIR / "faults.yaml"


@pytest.fixture(scope="module")
def campaign():
    return LoadCampaign(CAMPAIGN)


@pytest.fixture(scope="module")
def jobs(campaign):
    return MakeFaultJobs(campaign)


def test_the_shipped_campaign_has_at_least_100_impacts_over_every_form(campaign, jobs):
    assert len(jobs) >= 100
    assert [job.index for job in jobs] == list(range(len(jobs)))
    assert {form.name for form in campaign.forms} == set(FORMS)
    for fault in [NOMINAL] + [f.name for f in campaign.faults]:
        assert {job.form for job in jobs if job.fault == fault} == set(FORMS), fault


def test_every_issue_fault_is_swept_over_a_range(campaign):
    keys = {fault.key: fault.values for fault in campaign.faults}
    for key in ("faults.wall_shift", "wall.friction", "wall.dissipation",
                "impact_detector.force_threshold", "faults.detection_delay",
                "faults.joint_velocity_noise_std", "faults.force_noise_std",
                "faults.controller_mass_scale", "controller.reference_velocity"):
        assert len(keys[key]) >= 3, key
    assert min(keys["faults.controller_mass_scale"]) <= 0.9
    assert max(keys["faults.controller_mass_scale"]) >= 1.1
    assert max(keys["faults.detection_delay"]) >= 0.005


def test_a_job_applies_its_fault_and_its_own_noise_seed(campaign, jobs):
    job = next(j for j in jobs if j.fault == "friction" and j.form == "robust")
    scenario = JobScenario(job)
    assert scenario.wall.friction == job.value
    assert scenario.controller.friction == 0.279   # the controller keeps its estimate
    assert scenario.faults.noise_seed == campaign.seed + job.index
    shifted = JobScenario(next(j for j in jobs if j.fault == "wall_position"))
    assert shifted.faults.wall_shift != 0.0
    assert shifted.controller.expected_wall_offset == 0.0


def test_repetitions_give_each_run_its_own_seed(campaign):
    jobs = MakeFaultJobs(dataclasses.replace(campaign, repetitions=2))
    assert len({JobScenario(j).faults.noise_seed for j in jobs}) == len(jobs)
    assert {j.repetition for j in jobs} == {0, 1}


def _write(tmp_path, text):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return path


def test_a_form_whose_scenario_is_another_form_is_rejected(tmp_path):
    path = _write(tmp_path, f"""
forms: [{{name: robust, scenario: {DIAGRAMS_DIR}/experiment1_lambda.yaml}}]
faults: [{{name: f, key: wall.friction, values: [0.2]}}]
""")
    with pytest.raises(CampaignError, match="form 'robust'.*lambda form"):
        MakeFaultJobs(LoadCampaign(path))


def test_a_bad_fault_key_names_the_fault_and_value(tmp_path):
    path = _write(tmp_path, f"""
forms: [{{name: unaware, scenario: {DIAGRAMS_DIR}/experiment1_unaware.yaml}}]
faults: [{{name: f, key: faults.force_noise_std, values: [-1.0]}}]
""")
    with pytest.raises(CampaignError, match="fault 'f' value -1.0.*force_noise_std"):
        MakeFaultJobs(LoadCampaign(path))


@pytest.mark.parametrize("text, message", [
    ("forms: [{name: fast, scenario: x.yaml}]\nfaults: []", "'forms' names"),
    ("forms: []\nfaults: []", "'forms' must list"),
    ("forms: [{name: robust, scenario: missing.yaml}]\nfaults: []", "missing.yaml"),
    ("forms: [{name: robust, scenario: X, duration: 0}]\nfaults: []", "duration"),
    ("colour: red", "colour"),
])
def test_bad_campaign_files_name_the_key(tmp_path, text, message):
    with pytest.raises(CampaignError, match=message):
        LoadCampaign(_write(tmp_path, text.replace("X", str(DIAGRAMS_DIR / "experiment1.yaml"))))


def _summary(**changes):
    """The three RunSummary fields violations() reads."""
    fields = {"contact_velocity_at_impact": 0.1, "impulse_inside_polyhedron": True,
              "qp_failures": 0, **changes}
    return types.SimpleNamespace(**fields)


@pytest.mark.parametrize("summary, torque, velocity, finite, expected", [
    (_summary(), (0.5, 1.0), (0.2,), True, ()),
    (_summary(), (0.5, 1.01), (0.2,), True, ("impulsive_torque",)),
    (_summary(impulse_inside_polyhedron=False), (0.5,), (1.2,), True,
     ("joint_velocity", "impulse_outside_polyhedron")),
    (_summary(qp_failures=3), (0.5,), (0.2,), True, ("qp_failure",)),
    (_summary(contact_velocity_at_impact=None), None, None, True, ("no_impact",)),
    (_summary(), (0.5,), (0.2,), False, ("nan",)),
])
def test_violations_of_a_summary(summary, torque, velocity, finite, expected):
    # Ratios given as figures against unit bounds: the verdict's ratios are they.
    verdict = None if torque is None else JudgeBounds(torque, [1.0] * len(torque), velocity,
                                                      [1.0] * len(velocity))
    assert violations(summary, verdict, finite) == expected


def _record(index, form, violations, precondition, torque_margin, inside=None):
    return FaultImpactRecord(
        index=index, fault="wall_position", value=0.01 * index, unit="m", form=form,
        repetition=0, precondition_holds=precondition, violations=violations,
        wall_error=0.01 * index, aware_distance=0.05, normal_velocity_slack=0.0,
        impact_detected=True, contact_start_time=1.0, detection_time=1.001,
        contact_velocity=0.03, impulse_W=(0.0, 0.0, 0.1), compression_normal_impulse=0.1,
        predicted_normal_impulse_crb=0.1, impulse_inside_polyhedron=True,
        peak_contact_force=30.0, impulsive_torque=(1.0,), impulsive_torque_bounds=(87.0,),
        torque_ratio=(torque_margin + 1.0,), torque_margin=torque_margin,
        post_impact_velocity_ratio=(0.1,), velocity_margin=-0.9, qp_failures=0,
        calibration_inside=inside,
        calibration_mismatch=None if inside in (None, True) else "normal impulse 0.9 N s")


def test_counts_and_table_break_violations_down_by_kind_and_precondition(campaign):
    records = [_record(0, "robust", (), True, -0.5),
               _record(1, "robust", ("impulse_outside_polyhedron",), True, -0.4),
               _record(2, "robust", ("impulsive_torque",), False, 2.0),
               _record(3, "unaware", ("impulsive_torque", "joint_velocity"), False, 5.0)]
    counts = count_violations(records)
    robust, unaware = counts
    assert (robust.runs, robust.violating_runs, robust.precondition_runs,
            robust.violating_precondition_runs) == (3, 2, 2, 1)
    assert robust.by_kind["impulsive_torque"] == 1
    assert robust.by_kind["impulse_outside_polyhedron"] == 1
    assert robust.max_torque_margin == 2.0
    assert unaware.by_kind == {k: int(k in ("impulsive_torque", "joint_velocity"))
                               for k in VIOLATIONS}
    table = FormatTable(CampaignResults(campaign, VIOLATIONS, tuple(counts), tuple(records),
                                        RunInfo(2, None, 4, 1.0)))
    assert "| wall_position | robust | 3 | 2 | 1 | 0 | 1 | 0 | 0 | 0 | 2 | 1 | +2.00 |" in table
    # The safety count excludes the polyhedron and the run outside the precondition.
    assert "2 runs with the precondition holding, 0 of them" in table


def test_the_calibrated_form_counts_its_fallbacks_apart_from_its_violations(campaign):
    """A calibrated run whose impulse left its set is a fallback (the next
    approach takes the predicted set), counted per fault and in the headline
    with how many held the precondition; other forms have no fallback count."""
    records = [_record(0, "calibrated", (), True, -0.5, inside=True),
               _record(1, "calibrated", (), True, -0.3, inside=False),
               _record(2, "calibrated", ("impulsive_torque",), False, 1.5, inside=False),
               _record(3, "robust", (), True, -0.5)]
    calibrated, robust = count_violations(records)
    assert (calibrated.fallbacks, calibrated.violating_precondition_runs) == (2, 0)
    assert robust.fallbacks is None
    table = FormatTable(CampaignResults(campaign, VIOLATIONS, (calibrated, robust),
                                        tuple(records), RunInfo(2, None, 4, 1.0)))
    assert "| wall_position | calibrated | 3 | 1 |" in table
    assert "+1.50 | -0.90 | 2 |" in table                      # the calibrated row
    assert "| -0.50 | -0.90 | - |" in table                     # the robust row
    assert ("Calibrated form: 2 runs with the precondition holding, 0 of them with a torque, "
            "q_dot, NaN or QP-failure violation. 2 runs measured an impulse outside the "
            "calibrated set") in table and "1 of them with the precondition" in table
    assert "| mismatch: normal impulse 0.9 N s |" in table and "| inside |" in table


def test_the_shipped_calibrated_form_was_calibrated_on_the_nominal_wall(campaign, tmp_path):
    """faults.yaml's calibrated scenario holds a set taken on the campaign's
    nominal wall and drives; the same set on another wall is refused before
    anything runs, naming the wall."""
    calibrated = next(f for f in campaign.forms if f.name == "calibrated")
    scenario = JobScenario(next(j for j in MakeFaultJobs(campaign)
                                if j.form == "calibrated" and j.fault == NOMINAL))
    assert scenario.controller.form == "calibrated"
    assert dataclasses.asdict(scenario.controller.calibrated_set.wall) == \
        dataclasses.asdict(scenario.wall)
    moved = tmp_path / "moved.yaml"
    moved.write_text(f"base: {calibrated.scenario}\nwall: {{friction: 0.4}}\n")
    path = _write(tmp_path, f"""
forms: [{{name: calibrated, scenario: {moved}}}]
faults: [{{name: f, key: wall.dissipation, values: [5.0]}}]
""")
    with pytest.raises(CampaignError, match="form 'calibrated': its set was taken on the wall"):
        MakeFaultJobs(LoadCampaign(path))


@pytest.mark.parametrize("argv, message", [
    (["faults", str(CAMPAIGN), "--jobs", "0"], "--jobs must be >= 1"),
    (["faults", str(CAMPAIGN), "--repetitions", "0"], "--repetitions must be >= 1"),
    (["faults", "missing.yaml"], "missing.yaml"),
    (["faults", str(CAMPAIGN), "--scheduler", "no-port"], "--scheduler 'no-port'"),
])
def test_faults_command_bad_input_exits_2(capsys, argv, message, tmp_path):
    assert main([*argv, "--out", str(tmp_path / "out")]) == 2
    stderr = capsys.readouterr().err
    errors = [line for line in stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and errors[0].startswith("error: ") and message in errors[0]
    assert "Traceback" not in stderr


def test_faults_command_writes_its_outputs_all_at_once_and_never_over_an_input(
        tmp_path, capsys):
    """A two-impact campaign (unaware form, nominal + one friction value) run
    by the command: results.json has one record per impact with the contract's
    keys, table.md and the plot exist, no staging file is left; an --out that
    would overwrite the campaign file is refused before anything runs."""
    import json
    campaign = _write(tmp_path, f"""
forms: [{{name: unaware, scenario: {DIAGRAMS_DIR}/experiment1_unaware.yaml, duration: 0.65}}]
faults: [{{name: friction, key: wall.friction, values: [0.2]}}]
""")
    out = tmp_path / "out"
    assert main(["faults", str(campaign), "--jobs", "1", "--out", str(out)]) == 0
    impacts = json.loads((out / "results.json").read_text())["impacts"]
    assert [(r["fault"], r["form"]) for r in impacts] == [(NOMINAL, "unaware"),
                                                          ("friction", "unaware")]
    for record in impacts:
        assert {"fault", "value", "form", "precondition_holds", "violations"} <= set(record)
        assert "impulsive_torque" in record["violations"]   # unaware: 7x joint 6's bound
    assert (out / "table.md").read_text().count("friction") >= 1
    assert (out / "violation_margin.png").stat().st_size > 0
    assert not list(out.glob(".impact-drake*"))
    capsys.readouterr()
    # A campaign file named like an output, in the --out directory.
    named_like_output = tmp_path / "table.md"
    named_like_output.write_text(campaign.read_text())
    assert main(["faults", str(named_like_output), "--jobs", "1", "--out", str(tmp_path)]) == 2
    assert "is an input of this run" in capsys.readouterr().err
    assert named_like_output.read_text() == campaign.read_text()
    assert not (tmp_path / "results.json").exists()


@pytest.mark.parametrize("text, message", [
    ("seed: 1\nseed: 2\n", "duplicate key 'seed' at line 2 \\(first at line 1\\)"),
    ("repetitions: many\n", "'many' \\(key 'repetitions', line 1\\)"),
    ("# " + "x" * 70000 + "\n", "more than the 65536"),
])
def test_campaign_files_get_the_scenario_files_checks(tmp_path, text, message):
    """The size cap, duplicate keys and a non-number named with its key, as
    scenario and benchmark files get them (scenario.LoadTypedYamlFile)."""
    with pytest.raises(CampaignError, match=message):
        LoadCampaign(_write(tmp_path, text))


def test_the_headline_counts_safety_apart_from_the_polyhedron():
    """`faults` prints safety violations (torque, q_dot, NaN, QP failure) apart
    from impulses outside their polyhedron, and how many are among the runs
    whose precondition holds."""
    from impact_drake.commands.faults import headline
    impacts = [types.SimpleNamespace(violations=v, precondition_holds=p, calibration_inside=None)
               for v, p in (
        (("impulse_outside_polyhedron",), True),                      # the fault-free robust run
        (("impulse_outside_polyhedron",), True),
        (("impulsive_torque", "impulse_outside_polyhedron"), True),
        (("joint_velocity",), False),
        (("no_impact",), False))]
    results = types.SimpleNamespace(impacts=impacts,
                                    run=types.SimpleNamespace(num_impacts=5, wall_time=1.0))
    line = headline(results)
    assert "2 with a safety violation" in line and "1 of them among the 3 runs" in line
    assert "3 impulses outside their polyhedron, counted apart" in line
    assert "calibrated" not in line  # no calibrated column
    impacts[0].calibration_inside, impacts[1].calibration_inside = True, False
    line = headline(results)
    assert line.endswith("; 1 of the 2 calibrated runs measured an impulse outside their set "
                         "(the next approach falls back to the predicted set)")
