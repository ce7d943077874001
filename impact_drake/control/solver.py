"""The one solver wrapper of the impact-aware programs: the solver by name,
its options, and the success check of a solve through MathematicalProgram."""

import math

import numpy as np
from pydrake.solvers import (
    ClarabelSolver, DaqpSolver, MathematicalProgram, MathematicalProgramResult, OsqpSolver,
    SolverOptions)

from impact_drake.scenario import SOLVERS

#: OSQP statuses that count as a solution: OSQP_SOLVED, OSQP_SOLVED_INACCURATE.
OSQP_SUCCESS = (1, 2)

# Why each value (the measurements that chose it): docs/solver.md.

#: Linear cost of the normal-velocity slack, per m/s^2 of its sigma / dt.
SLACK_COST = 1.0e4

#: The program's unit of the slack: its variable is sigma / (dt SLACK_SCALE).
SLACK_SCALE = 0.03

#: OSQP settings: rho fixed, no polishing, no duality-gap check, eps 1e-7.
OSQP_SETTINGS = (("eps_abs", 1e-7), ("eps_rel", 1e-7), ("eps_prim_inf", 1e-7),
                 ("max_iter", 4000), ("rho", 1e-3),
                 ("adaptive_rho", 0), ("polishing", 0), ("check_dualgap", 0))


class QpSolver:
    """The solver `name` (one of SOLVERS) with its options and one reused
    MathematicalProgramResult. `Solve` returns x, or None when the solver did
    not succeed (SOLVED_INACCURATE counts as success for OSQP) or x is not
    finite: the only failures a tick counts as `qp_failures`."""

    def __init__(self, name: str):
        if name not in SOLVERS:
            raise ValueError(f"controller.solver must be one of {SOLVERS}, got '{name}'")
        self.name = name
        self._options = SolverOptions()
        if name == "osqp":
            self._solver = OsqpSolver()
            for option, value in OSQP_SETTINGS:
                self._options.SetOption(OsqpSolver.id(), option, value)
        else:
            self._solver = DaqpSolver() if name == "daqp" else ClarabelSolver()
        self._result = MathematicalProgramResult()

    def Solve(self, program: MathematicalProgram, initial_guess: np.ndarray) -> np.ndarray | None:
        result = self._result
        self._solver.Solve(program, initial_guess, self._options, result)
        if self.name == "osqp":
            success = result.get_solver_details().status_val in OSQP_SUCCESS
        else:
            success = result.is_success()
        x = result.get_x_val()
        # A sum is finite only if every entry is (an overflowing sum rejects x too).
        return x if success and math.isfinite(x.sum()) else None
