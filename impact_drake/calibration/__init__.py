"""The calibrated form's study (`impact-drake calibrate`, docs/calibration.md), by
stage: impacts (the calibration impacts in the scenario's own loop), study
(the fit, the overlay, the report), learning (online, hit by hit), plots."""
