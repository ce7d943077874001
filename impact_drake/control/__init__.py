"""The impact-aware programs, on plain arrays and the controller's own model:
one tick of the single-arm QP (single_arm.py, QP paper eqs. 34-36) and of the
dual-arm QP (dual_arm.py, eq. 39), the aware forms whose rows they hold
(aware_forms.py), the typed records a tick takes and returns (ticks.py), and
the one solver wrapper they share (solver.py). No LeafSystem
here: systems/ wraps them in Drake state."""
