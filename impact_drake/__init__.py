"""impact_drake: on-purpose robot impacts made safe, in Drake.

Implements Wang, Dehio, Kheddar, "Predicting impact-induced joint velocity
jumps on kinematic-controlled manipulator" (the jump paper) and Wang, Dehio,
Tanguy, Kheddar, "Impact-aware task-space quadratic-programming control"
(the QP paper).
"""
