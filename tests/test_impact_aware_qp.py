"""Tests of ImpactAwareQp (impact_drake/impact_aware_qp.py), the program of
ImpactAwareQpController (QP paper eqs. 5, 29-36) on plain arrays: at inputs
recorded from the controller before it was split (experiment 1, DAQP), both
ImpactAwareQp and the LeafSystem give the recorded tick; DAQP and OSQP agree
along an experiment 1 approach."""

import dataclasses

import numpy as np
import pytest

from impact_drake.impact_aware_qp import ImpactAwareQp
from impact_drake.scenario import ResolvePolyhedronParameters
from impact_drake.scene import MakeScene
from impact_drake.systems.impact_aware_qp_controller import ImpactAwareQpController

from conftest import advance_one_tick

N = 7


def flat(p):
    """AwarePredictions in the recorded layout (RecordedTick.predictions)."""
    return np.concatenate([[p.approach_speed], p.impulsive_torque_bound,
                           p.post_impact_velocity_bound, p.joint_velocity_jump,
                           p.chosen_impulse, [p.normal_velocity_slack]])


@dataclasses.dataclass(frozen=True)
class RecordedTick:
    """One update of the controller at commit 7635ad2 in diagrams/experiment1.yaml
    with `solver: daqp`: its reference state and warm start, and what it wrote."""
    time: float
    q_v: list
    warm_start: list
    next_q_v: list
    x: list
    normal_velocity: float
    expected_torque: list
    aware: bool
    predictions: list  # [speed, eq. 30 bound (7), eq. 29 bound (7), jump (7), impulse (3), sigma]


#: Before the aware constraints switch on (t = 0.2 s), just after, with the
#: normal-velocity slack active (0.36 s), and later with the slack at zero (0.6 s).
RECORDED = [
    RecordedTick(time=0.2, q_v=[1.171391587963086e-17, -0.26279535981923013, -2.6203246680727345e-17, -2.2168642399872014, 3.1690251256279094e-17, 3.5240511168762865, 0.785, -2.6449653352904508e-17, 1.4936382865343467, -9.409269747740895e-17, 1.4703268668369442, 1.6177933949500764e-16, 0.026196299475327985, -1.1700800591527095e-16],
                 warm_start=[2.7270252540645038e-15, -0.46468764619039776, -1.2575898389143858e-15, 1.4883857171775632, 4.698601291455982e-15, -2.0807666846534656, 8.83503586189258e-15, 0.0],
                 next_q_v=[1.1692046331520492e-17, -0.2613021842794539, -2.6298940053500072e-17, -2.215392427978451, 3.186186572661824e-17, 3.5240752428373123, 0.785, -2.1869548110367647e-17, 1.4931755397762472, -9.569337277272544e-17, 1.4718120087504245, 1.7161447033914568e-16, 0.02412596102571142, -1.0157204611754936e-16],
                 x=[4.580105242536862e-15, -0.4627467580995991, -1.6006752953164986e-15, 1.4851419134803163, 9.835130844138044e-15, -2.070338449616563, 1.5435959797721596e-14, 0.0],
                 normal_velocity=-0.48597502070857174, expected_torque=[-0.031065219800055326, -18.88959636084244, -0.23375030006260822, 19.99398243027054, 0.5849756965509282, 1.2508760768396057, -0.031820984357786596],
                 aware=False, predictions=None),
    RecordedTick(time=0.36, q_v=[1.8163704432705074e-18, -0.030203304517414542, -4.143363398914824e-17, -1.965044194379922, 4.137417238161224e-17, 3.5070660269253615, 0.785, -7.024524545963218e-16, 1.1902237326402936, 5.504355186399884e-16, 1.4193594396629818, 2.017022851219341e-16, -0.04634436521759584, -6.310008010737693e-17],
                 warm_start=[-3.2932003543872935e-14, -15.000000000000032, 3.623086441249277e-14, -15.000000000000028, 9.80927806887849e-15, 2.7516091632091815, 5.131050035300962e-15, 345.8728703150637],
                 next_q_v=[1.0723564707382099e-18, -0.029028080784774247, -4.085347757251079e-17, -1.963639834940259, 4.152569200336956e-17, 3.5070217819042178, 0.785, -7.440139725322975e-16, 1.1752237326402937, 5.801564166374502e-16, 1.404359439662982, 1.5151962175732208e-16, -0.044245021143900325, -1.3180732306902263e-16],
                 x=[-4.1561517935975626e-14, -15.000000000000002, 2.972089799746183e-14, -15.000000000000004, -5.0182663364612016e-14, 2.0993440736955153, -6.87072429616457e-14, 340.786784858337],
                 normal_velocity=-0.3713286186054178, expected_torque=[0.5092574411601019, -44.11744417511052, 0.488734451490517, 21.812311273805868, 0.514826662937092, 2.4208839174940193, -0.037387158230117463],
                 aware=True, predictions=[0.3713286186054178, 231.09062218560697, 509.07784413832155, 234.4550694451571, 211.06424845607373, 55.252895011863146, 145.89639442325532, 1.4178577222085332e-14, 0.6007827951391908, 0.3377858990166669, 0.6095295889708638, 0.8699132217196629, 0.14364489736021346, 0.22271360944191954, 1.6866838291652959e-16, -0.013593231991046657, -1.1035891939899267, -0.013791135790379293, -0.9399988759269722, 0.0032500904319257263, 0.17328756635870393, -8.340134604336232e-19, 0.0, 0.0, 0.0, 0.340786784858337]),
    RecordedTick(time=0.6, q_v=[-3.2443218804618913e-16, 0.028676550001132697, 2.7975146122348564e-16, -1.8783547349562495, 4.6185873381821e-17, 3.4770019131317498, 0.785, -5.122137707366413e-16, 0.09593491271347916, 5.212782023432528e-16, 0.11288924640878666, 3.354628186234419e-17, -0.016916733232093667, -8.28754039754456e-17],
                 warm_start=[3.8851515750319395e-15, 0.008349872210464116, -1.1043202883638998e-14, -0.004715929690260554, -2.932914739101211e-14, 0.026029861179194643, -3.644806236266463e-14, 0.0],
                 next_q_v=[-3.2493713506450327e-16, 0.028772492800384516, 2.8026666234580094e-16, -1.878241849848467, 4.6224722474259305e-17, 3.4769850203167283, 0.785, -5.049470183141509e-16, 0.09594279925182006, 5.152011223153208e-16, 0.11288510778262155, 3.8849092438304257e-17, -0.01689281502149944, -7.863866360416398e-17],
                 x=[7.266752422490383e-15, 0.007886538340898119, -6.0770800279320324e-15, -0.004138626165107099, 5.302810575960071e-15, 0.023918210594228082, 4.236740371281628e-15, 0.0],
                 normal_velocity=-0.030900243499737422, expected_torque=[-0.0002082627633475867, -28.008681896698224, 0.0259912835178806, 20.14143941700182, 0.59790077607535, 1.249587306291909, -0.03192641521042284],
                 aware=True, predictions=[0.030900243499737422, 19.656677016401098, 42.867737413467545, 19.372019879056925, 17.185145177969254, 4.408659267712499, 12.0, 3.6270501373043097e-16, 0.04902498779134081, 0.03393348931214915, 0.04831503500169116, 0.0656804570343221, 0.010995473273302888, 0.007246944043552096, 7.954327270239333e-17, -0.0011068642278980279, -0.09337256144998914, -0.001090835231629764, -0.08193592072205871, 0.0002482508733470324, 0.013457303663800694, -2.0423859263826017e-20, 0.0, 0.0, 0.0, 0.0]),
]


@pytest.fixture(scope="module")
def daqp_experiment(experiment):
    return dataclasses.replace(experiment, controller=dataclasses.replace(
        experiment.controller, solver="daqp"))


@pytest.fixture(scope="module")
def scene(experiment):
    return MakeScene(experiment)


def arguments(scene, scenario, solver):
    config = dataclasses.replace(scenario.controller, solver=solver)
    return (scene.controller_model, scene.wall_normal_W,
            scene.wall_point_W + config.expected_wall_offset * scene.wall_normal_W,
            scenario.initial_q, config,
            ResolvePolyhedronParameters(dataclasses.replace(scenario, controller=config)))


@pytest.mark.parametrize("tick", RECORDED, ids=lambda tick: f"t={tick.time}")
def test_the_program_gives_the_recorded_tick(scene, daqp_experiment, tick):
    qp = ImpactAwareQp(*arguments(scene, daqp_experiment, "daqp"))
    q_v = np.asarray(tick.q_v)
    result = qp.Step(q_v[:N], q_v[N:], tick.time, -1.0, np.asarray(tick.warm_start))
    assert result.solved and result.aware == tick.aware
    np.testing.assert_allclose(result.x, tick.x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.concatenate([result.q_next, result.v_next]), tick.next_q_v,
                               rtol=0, atol=1e-9)
    assert result.normal_velocity == pytest.approx(tick.normal_velocity, abs=1e-9)
    np.testing.assert_allclose(result.expected_torque, tick.expected_torque, rtol=0, atol=1e-9)
    if tick.aware:
        np.testing.assert_allclose(flat(result.predictions), tick.predictions, rtol=0,
                                   atol=1e-9)
    else:
        assert result.predictions is None


@pytest.mark.parametrize("tick", RECORDED[1:], ids=lambda tick: f"t={tick.time}")
def test_the_leaf_system_gives_the_recorded_tick(scene, daqp_experiment, tick):
    """Through the ports and discrete state (DAQP ignores the warm start)."""
    controller = ImpactAwareQpController(*arguments(scene, daqp_experiment, "daqp"))
    context = controller.CreateDefaultContext()
    context.SetTime(tick.time)
    q_v = np.asarray(tick.q_v)
    controller.SetReferenceState(context, q_v[:N], q_v[N:])
    controller.GetInputPort("robot_state").FixValue(context, q_v)
    controller.GetInputPort("impact_detected").FixValue(context, [0.0])
    advance_one_tick(controller, context)

    def port(name):
        return controller.GetOutputPort(name).Eval(context)

    np.testing.assert_allclose(port("desired_state"), tick.next_q_v, rtol=0, atol=1e-9)
    np.testing.assert_allclose(port("expected_torque"), tick.expected_torque, rtol=0,
                               atol=1e-9)
    assert port("commanded_normal_velocity")[0] == pytest.approx(tick.normal_velocity,
                                                                 abs=1e-9)
    assert port("qp_status")[:3].tolist() == [1.0, 0.0, 1.0]
    p = np.asarray(tick.predictions)
    for name, values in (("predicted_impulsive_torque", p[1:8]),
                         ("predicted_post_impact_velocity", p[8:15]),
                         ("predicted_joint_velocity_jump", p[15:22]),
                         ("chosen_impulse", p[22:25])):
        np.testing.assert_allclose(port(name), values, rtol=0, atol=1e-9, err_msg=name)
    statistics = controller.GetStatistics(context)
    assert statistics.steps == 1 and statistics.last_aware_time == tick.time
    np.testing.assert_allclose(flat(statistics.last_aware), p, rtol=0, atol=1e-9)


def test_daqp_and_osqp_agree_along_the_approach(scene, experiment):
    """The reference of an experiment 1 approach under DAQP (the QP integrates
    its own reference, so no plant is needed before contact): at each tick
    from the one the aware constraints switch on (0.342 s) to 0.7 s, some with
    the slack active, OSQP solves the same program to its tolerance (eps 1e-5).
    With OSQP's adaptive rho, some of these ticks end at max_iter."""
    daqp = ImpactAwareQp(*arguments(scene, experiment, "daqp"))
    osqp = ImpactAwareQp(*arguments(scene, experiment, "osqp"))
    q, v = np.asarray(experiment.initial_q, float), np.zeros(N)
    x = np.zeros(daqp.num_x)
    aware_ticks, slack_ticks = 0, 0
    for k in range(700):
        now = k * daqp.dt
        reference = daqp.Step(q, v, now, -1.0, x)
        assert reference.solved
        assert reference.aware or aware_ticks == 0  # once on, it stays on
        if reference.aware:
            aware_ticks += 1
            other = osqp.Step(q, v, now, -1.0, x)
            assert other.solved and other.aware, now
            np.testing.assert_allclose(other.x[:N], reference.x[:N], rtol=0, atol=1e-2)
            assert other.normal_velocity == pytest.approx(reference.normal_velocity, abs=1e-5)
            np.testing.assert_allclose(flat(other.predictions), flat(reference.predictions),
                                       rtol=0, atol=1e-3)
            slack_ticks += reference.predictions.normal_velocity_slack > 1e-6
        q, v, x = reference.q_next, reference.v_next, reference.x
    assert aware_ticks >= 100 and slack_ticks >= 5
