"""Typical wrong answers to unit 04 (dense MPC): see ``tests/wrong_answers/__init__.py``."""

from __future__ import annotations


def _variant(source: str, old: str, new: str) -> str:
    """``source`` with one mistake put in (``old`` must occur in it)."""
    if old not in source:
        raise ValueError(f"wrong answer: {old!r} not found in the source")
    return source.replace(old, new)


_PREDICTION = """\
def prediction_matrices(A, B, horizon):
    N, m = B.shape
    powers = [np.eye(N)]
    for _ in range(horizon):
        powers.append(A @ powers[-1])
    Abar = np.vstack(powers)
    Bbar = np.zeros(((horizon + 1) * N, horizon * m))
    for i in range(1, horizon + 1):
        for j in range(i):
            Bbar[i * N:(i + 1) * N, j * m:(j + 1) * m] = powers[i - 1 - j] @ B
    return Abar, Bbar
"""

_COST = """\
def condensed_cost(Abar, Bbar, Cy, Q, R, QN, horizon):
    Cbar = np.kron(np.eye(horizon + 1), Cy)
    Ay, By = Cbar @ Abar, Cbar @ Bbar
    Qbar = np.kron(np.eye(horizon + 1), Q)
    p = Q.shape[0]
    Qbar[-p:, -p:] = QN
    Rbar = np.kron(np.eye(horizon), R)
    H = Rbar + By.T @ Qbar @ By
    G = 2.0 * Ay.T @ Qbar @ By
    D = -2.0 * By.T @ Qbar
    return 0.5 * (H + H.T), G, D
"""

_CONSTRAINTS = """\
def constraint_matrices(Abar, Bbar, Cc, horizon, u_min, u_max, y_min, y_max):
    N, q = Abar.shape[1], Cc.shape[0]
    m = Bbar.shape[1] // horizon
    Cbar = np.kron(np.eye(horizon + 1), Cc)
    Ac, Bc = (Cbar @ Abar)[q:], (Cbar @ Bbar)[q:]     # steps 1..Np
    I_u, I_s = np.eye(m * horizon), np.eye(q * horizon)
    L = np.vstack([I_u, -I_u, Bc, -Bc])
    S = np.vstack([np.zeros((2 * m * horizon, q * horizon)), -I_s, -I_s])
    M = np.vstack([np.zeros((2 * m * horizon, N)), Ac, -Ac])
    c = np.concatenate([np.tile(u_max, horizon), -np.tile(u_min, horizon),
                        np.tile(y_max, horizon), -np.tile(y_min, horizon)])
    return L, S, M, c
"""

_DENSE = """\
import cvxpy as cp


class DenseMPC(ke.mpc._linear.LinearMPC):
    def __init__(self, model, horizon=100, *, solver="CLARABEL", solver_options=None,
                 **problem):
        super().__init__(model, horizon, **problem)
        self.solver, self.solver_options = solver, dict(solver_options or {})
        ### BEGIN SOLUTION
        Np, N, m = self.horizon, self.N, self.m
        Abar, Bbar = ke.mpc.condense.prediction_matrices(self.A, self.B, Np)
        H, G, D = ke.mpc.condense.condensed_cost(Abar, Bbar, self.Cy, self.Q, self.R,
                                                 self.QN, Np)
        L, M, c = ke.mpc.condense.constraint_matrices(
            Abar, Bbar, self.Cc, Np, u_min=self.u_min, u_max=self.u_max, y_min=self.y_min,
            y_max=self.y_max)
        I_s = np.eye(self.n_con * Np)                # s = [s_1; ...; s_Np]
        S = np.vstack([np.zeros((2 * m * Np, I_s.shape[1])), -I_s, -I_s])
        keep = np.isfinite(c)                        # an infinite bound is no row at all
        L, S, M, c = L[keep], S[keep], M[keep], c[keep]
        self._U = cp.Variable(m * Np)                # U = [u_0; ...; u_{Np-1}]
        self._z0 = cp.Parameter(N)
        self._r = cp.Parameter((Np + 1) * self.n_outputs)    # r = [r_0; ...; r_Np]
        cost = cp.quad_form(self._U, cp.psd_wrap(H)) + (G.T @ self._z0 + D @ self._r) @ self._U
        rows = L @ self._U + M @ self._z0
        self._s = None
        if self.soft and self.has_output_bounds:
            self._s = cp.Variable(S.shape[1], nonneg=True)    # s = [s_1; ...; s_Np]
            rows = rows + S @ self._s
            cost = cost + self.soft_weight * cp.sum_squares(self._s) \\
                + self.soft_linear * cp.sum(self._s)
        self._problem = cp.Problem(cp.Minimize(cost), [rows <= c] if c.size else [])
        ### END SOLUTION

    def _solve(self, z0, ref):
        ### BEGIN SOLUTION
        self._z0.value = z0
        self._r.value = ref.T.reshape(-1)
        try:
            self._problem.solve(solver=self.solver, **self.solver_options)
        except cp.error.SolverError as exc:
            return ke.mpc.SolverResult(None, f"solver error: {exc}", False)
        status = str(self._problem.status)
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self._U.value is None:
            return ke.mpc.SolverResult(None, status, False)
        U = self._U.value.reshape(self.horizon, self.m).T
        s = None if self._s is None else self._s.value.reshape(self.horizon, self.n_con).T
        return ke.mpc.SolverResult(U, status, True, slack=s)
        ### END SOLUTION
"""

WRONG = {
    "unit04.prediction_matrices": {
        "a missing power of A (A^(i-j) B in Bbar)": _variant(
            _PREDICTION, "powers[i - 1 - j] @ B", "powers[i - j] @ B"),
        "off-by-one horizon (no z_0 block)": _variant(
            _PREDICTION, "Abar = np.vstack(powers)",
            "Abar = np.vstack(powers[1:])\n    Bbar = np.zeros((horizon * N, horizon * m))\n"
            "    for i in range(horizon):\n        for j in range(i + 1):\n"
            "            Bbar[i * N:(i + 1) * N, j * m:(j + 1) * m] = powers[i - j] @ B\n"
            "    return Abar, Bbar"),
        "the inputs in reverse order (A^j B in block (i, j))": _variant(
            _PREDICTION, "powers[i - 1 - j] @ B", "powers[j] @ B"),
        "wrapper of the library's reference": (
            "def prediction_matrices(A, B, horizon):\n"
            "    return ke.mpc.condense.prediction_matrices(A, B, horizon)\n"),
    },
    "unit04.condensed_cost": {
        "the cross term without its factor 2": _variant(
            _COST, "G = 2.0 * Ay.T @ Qbar @ By", "G = Ay.T @ Qbar @ By"),
        "Rbar stacked input-major (kron(R, I_Np): right for one input)": _variant(
            _COST, "Rbar = np.kron(np.eye(horizon), R)", "Rbar = np.kron(R, np.eye(horizon))"),
        "terminal weight Q instead of QN": _variant(
            _COST, "    Qbar[-p:, -p:] = QN\n", ""),
        "the sign of the reference term": _variant(
            _COST, "D = -2.0 * By.T @ Qbar", "D = 2.0 * By.T @ Qbar"),
        "wrapper of the library's reference": (
            "def condensed_cost(Abar, Bbar, Cy, Q, R, QN, horizon):\n"
            "    return ke.mpc.condense.condensed_cost(Abar, Bbar, Cy, Q, R, QN, horizon)\n"),
    },
    "unit04.constraint_matrices": {
        "a slack shared by all steps": _variant(
            _CONSTRAINTS,
            "S = np.vstack([np.zeros((2 * m * horizon, q * horizon)), -I_s, -I_s])",
            "shared = np.tile(np.eye(q), (horizon, 1))\n"
            "    S = np.vstack([np.zeros((2 * m * horizon, q)), -shared, -shared])"),
        "the bounds repeated input-major (np.repeat: right for one input and output)": _variant(
            _CONSTRAINTS, "c = np.concatenate([np.tile(u_max, horizon), -np.tile(u_min, horizon),"
                          "\n                        np.tile(y_max, horizon), "
                          "-np.tile(y_min, horizon)])",
            "c = np.concatenate([np.repeat(u_max, horizon), -np.repeat(u_min, horizon),\n"
            "                        np.repeat(y_max, horizon), -np.repeat(y_min, horizon)])"),
        "the wrong sign of the lower input bound": _variant(
            _CONSTRAINTS, "-np.tile(u_min, horizon)", "np.tile(u_min, horizon)"),
        "output rows of y_0 ... y_(Np-1) (off by one step)": _variant(
            _CONSTRAINTS, "(Cbar @ Abar)[q:], (Cbar @ Bbar)[q:]",
            "(Cbar @ Abar)[:-q], (Cbar @ Bbar)[:-q]"),
        "wrapper of the library's reference": (
            "def constraint_matrices(Abar, Bbar, Cc, horizon, u_min, u_max, y_min, y_max):\n"
            "    L, M, c = ke.mpc.condense.constraint_matrices(\n"
            "        Abar, Bbar, Cc, horizon, u_min=u_min, u_max=u_max, y_min=y_min, y_max=y_max)\n"
            "    q, m = Cc.shape[0], Bbar.shape[1] // horizon\n"
            "    S = np.zeros((L.shape[0], q * horizon))\n"
            "    S[2 * m * horizon:] = -np.vstack([np.eye(q * horizon)] * 2)\n"
            "    return L, S, M, c\n"),
    },
    "unit04.dense_mpc": {
        "a slack shared by all steps": _variant(
            _DENSE, "self._s = cp.Variable(S.shape[1], nonneg=True)",
            "self._s = cp.hstack([cp.Variable(self.n_con, nonneg=True)] * Np)"),
        "the slack weights left out (a free slack)": _variant(
            _DENSE, "cost = cost + self.soft_weight * cp.sum_squares(self._s) \\\n"
                    "                + self.soft_linear * cp.sum(self._s)",
            "cost = cost + 0.0 * cp.sum(self._s)"),
        "no terminal weight (Q on the last output)": _variant(
            _DENSE, "self.Q, self.R,\n                                                 self.QN, Np)",
            "self.Q, self.R,\n                                                 self.Q, Np)"),
        "the plan read state-major (u reshaped to (m, Np))": _variant(
            _DENSE, "U = self._U.value.reshape(self.horizon, self.m).T",
            "U = self._U.value.reshape(self.m, self.horizon)"),
        "one slack per step shared by all bounded outputs": _variant(
            _DENSE, "self._s = cp.Variable(S.shape[1], nonneg=True)",
            "self._s = np.kron(np.eye(Np), np.ones((self.n_con, 1))) @ cp.Variable(\n"
            "                Np, nonneg=True)"),
        "the slack weights swapped (soft_weight on sum(s), soft_linear on ||s||^2)": _variant(
            _DENSE, "cost = cost + self.soft_weight * cp.sum_squares(self._s) \\\n"
                    "                + self.soft_linear * cp.sum(self._s)",
            "cost = cost + self.soft_linear * cp.sum_squares(self._s) \\\n"
            "                + self.soft_weight * cp.sum(self._s)"),
        "the slack penalty on the 2-norm, not its square (soft_weight ||s||)": _variant(
            _DENSE, "self.soft_weight * cp.sum_squares(self._s)",
            "self.soft_weight * cp.norm(self._s, 2)"),
        "the lower output bound dropped (no -y_c - s <= -y_min rows)": _variant(
            _DENSE, "keep = np.isfinite(c)",
            "keep = np.isfinite(c)\n"
            "        keep[2 * m * Np + self.n_con * Np:] = False"),
        "the lower input bound dropped (no -u <= -u_min rows)": _variant(
            _DENSE, "keep = np.isfinite(c)",
            "keep = np.isfinite(c)\n"
            "        keep[m * Np:2 * m * Np] = False"),
        "wrapper of the library's reference": (
            "class DenseMPC(ke.KoopmanMPC):\n"
            "    def __init__(self, model, horizon=100, *, solver=\"CLARABEL\",\n"
            "                 solver_options=None, **problem):\n"
            "        super().__init__(model, horizon, path=\"cvxpy\", solver=solver,\n"
            "                         solver_options=solver_options, **problem)\n"),
    },
}
