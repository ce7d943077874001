# Panda Experiment 1 with the calibrated form (controller.form: calibrated,
# issue 29, docs/calibration.md): eqs. 29-30 held at every impulse of a set
# measured in this scenario's own loop on the nominal wall. Produced on
# 2026-12-23 by
#   impact-drake calibrate diagrams/experiment1_predicted.yaml --out DIR
# (6 calibration impacts at 0.0153-0.0308 m/s, 0 bounds broken; model limit
# 0.0241 m/s, joint 6's impulsive torque) and copied from DIR/calibration.yaml,
# its base made relative. The fault campaign's calibrated column
# (faults.yaml) runs it; a run away from the calibration's wall, drives or
# posture says so in its summary's `calibration` block.
base: experiment1_predicted.yaml
controller:
  form: calibrated
  calibration: offline
  calibrated_set:
    normal_W:
    - -1.0
    - 0.0
    - 6.123233995736766e-17
    tangent_W:
    - 0.0
    - 0.11368596770278085
    - -0.9935167340047586
    offset_impulse:
    - - 0.12540291439411028
      - 0.47082967314295415
    - - -0.030312876518241775
      - 0.07107370990343688
    - - -0.005740098851581247
      - 0.005590981592020152
    impulse_per_speed:
    - - 12.58086787512723
      - 15.376616291822172
    - - 1.6194876128627347
      - 1.9793737490544534
    - - 0.0029456745064602224
      - 0.003600268841229161
    max_speed: 0.04616025610883196
    q_contact:
    - -2.2233213688095546e-17
    - 0.09810029269766422
    - -2.6234929913634346e-17
    - -1.805616961811036
    - 6.438460219769046e-17
    - 3.4737172545087005
    - 0.785
    wall:
      friction: 0.279
      stiffness: 80000.0
      dissipation: 20.0
    plant_drive_model: fr3_reflected_inertia
    loop_form: robust
    speeds:
    - 0.0153247014028119
    - 0.01847953143530666
    - 0.021103924418162456
    - 0.02369771194102965
    - 0.02730124094327056
    - 0.03077350407255464
    impulses_W:
    - - -0.5415538132160835
      - 0.005525296167473725
      - -0.05698884022400106
    - - -0.5317192003093801
      - 0.006174200079013729
      - -0.04443239893179695
    - - -0.5777872024185061
      - 0.006594767181879552
      - -0.050887950528317405
    - - -0.6334209186685522
      - 0.007016714673041215
      - -0.06651436917518337
    - - -0.6717474290519819
      - 0.007866795855446973
      - -0.07060669009889113
    - - -0.7430922528430223
      - 0.00868478615439387
      - -0.07641221022324059
