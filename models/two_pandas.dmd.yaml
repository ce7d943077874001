# The QP paper's Experiment 2 (Sec. 6.2) with two fixed-base Pandas standing
# in for the HRP-4's arms (no HRP-4 model is available): two Pandas face each
# other along world x, each with a flat palm pad on its flange. The left Panda's
# base is at x = -0.78 m, the right one's at x = +0.78 m turned by 180 deg about
# z, so that in Experiment 1's horizontal posture (flange along the base's +x,
# height 0.68 m) the palm faces are 0.63 m from their bases: at x = -/+0.15 m,
# the faces of a 0.30 m wide box centred at the origin.
# Contact points: frames left_palm::palm_contact and right_palm::palm_contact.
directives:
- add_model:
    name: left_panda
    file: package://impact_drake_models/panda_arm.urdf
- add_weld:
    parent: world
    child: left_panda::panda_link0
    X_PC:
      translation: [-0.78, 0.0, 0.0]
- add_model:
    name: left_palm
    file: package://impact_drake_models/palm_pad.sdf
- add_weld:
    parent: left_panda::panda_link8
    child: left_palm::palm_pad
- add_model:
    name: right_panda
    file: package://impact_drake_models/panda_arm.urdf
- add_weld:
    parent: world
    child: right_panda::panda_link0
    X_PC:
      translation: [0.78, 0.0, 0.0]
      rotation: !Rpy { deg: [0.0, 0.0, 180.0] }
- add_model:
    name: right_palm
    file: package://impact_drake_models/palm_pad.sdf
- add_weld:
    parent: right_panda::panda_link8
    child: right_palm::palm_pad
