"""QpProgram: one tick's whole-body program (whole_body_qp.py) as it is
assembled, rows and weighted least-squares costs over the stacked decision
variables, solved through MathematicalProgram and control/solver.py."""

import numpy as np
from pydrake.solvers import MathematicalProgram

from impact_drake.control.solver import QpSolver


class QpProgram:
    """One tick's program as it is assembled: linear rows and weighted
    least-squares costs over x, placed by the variable blocks' slices."""

    def __init__(self, nx: int, slices: dict):
        self._nx, self._slice = nx, slices
        self._A, self._lower, self._upper, self._costs = [], [], [], []

    def _placed(self, parts: dict, num_rows: int) -> np.ndarray:
        A = np.zeros((num_rows, self._nx))
        for key, block in parts.items():
            A[:, self._slice[key]] = block
        return A

    def rows(self, parts: dict, lower, upper) -> None:
        """lower <= sum_key parts[key] x[key] <= upper."""
        self._A.append(self._placed(parts, len(lower)))
        self._lower.append(np.asarray(lower, float))
        self._upper.append(np.asarray(upper, float))

    def task(self, J, b, weight, key="qdd") -> None:
        """weight |J x[key] - b|^2."""
        self._costs.append((self._placed({key: J}, len(b)), np.asarray(b, float), weight))

    def Solve(self, solver: QpSolver, linear_prices: dict = None):
        """x, with a linear cost price * x[key] per `linear_prices` entry;
        None on a NaN in the data (Drake aborts on a NaN bound) or the
        solver's failure."""
        P = sum(2.0 * w * A.T @ A for A, _, w in self._costs)
        c = sum(-2.0 * w * A.T @ b for A, b, w in self._costs)
        for key, price in (linear_prices or {}).items():
            c[self._slice[key]] += price
        A = np.vstack(self._A)
        lower, upper = np.concatenate(self._lower), np.concatenate(self._upper)
        if any(np.isnan(m).any() for m in (P, c, A, lower, upper)):
            return None
        prog = MathematicalProgram()
        x = prog.NewContinuousVariables(self._nx, "x")
        prog.AddQuadraticCost(P, c, x, is_convex=True)
        prog.AddLinearConstraint(A, lower, upper, x)
        return solver.Solve(prog, np.zeros(self._nx))
