# Experiment 2 with the QP paper's second, 0.38 kg box (Sec. 6.2).
base: experiment2_box.yaml
directives: package://impact_drake_models/two_panda_light_box.dmd.yaml
