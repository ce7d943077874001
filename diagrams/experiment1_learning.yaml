# Panda Experiment 1, learning the impact online (issue 29 section 2):
# `impact-drake calibrate diagrams/experiment1_learning.yaml` hits the same spot
# 12 times; the first 3 hits are calibration impacts (the robust rows, held to
# 0.5-1 x the lower of the robust and predicted model limits), then every hit
# runs the calibrated form on the set fitted to all hits so far, and a hit
# outside its set sends the next one back to the predicted set
# (calibration/learning.py, docs/calibration.md). Each hit is a run from this
# scenario's start. `simulate` runs one approach of the predicted form.
base: experiment1_predicted.yaml
controller:
  calibration: online
