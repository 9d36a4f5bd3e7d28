"""Nonlinear MPC on the true model (2.41): the baselines Koopman MPC is compared against.

Same cost (3.5), horizon and bounds as :class:`koopedu.KoopmanMPC`, but the prediction is
the nonlinear plant x_{i+1} = F(x_i, u_i) (RK4 of f over one sampling step), so the
problem is a non-convex NLP solved afresh at every step.

Two methods:

``"ipopt"``
    CasADi + IPOPT, multiple shooting (states x_0..x_Np and inputs are variables, the
    RK4 step is an equality constraint per stage), built from SX symbols (an expanded
    expression graph, several times faster to evaluate than MX), exact derivatives by
    automatic differentiation, warm-started from the previous solution shifted by one
    step (primal variables and multipliers). This is the fair, state-of-the-art baseline.
    Two IPOPT instances are built: the cold one (default settings) for a solve that starts
    from a rollout (the first step, after a failure or a reset), the warm one (IPOPT's
    warm-start options, a small initial barrier parameter) only for solves that start
    from the previous solution; ``last.warm`` records which ran.
``"slsqp"``
    Single shooting with ``scipy.optimize.minimize(method="SLSQP")``: only the inputs are
    variables (and, for soft output bounds, one slack per step and bound), the cost
    simulates the model with numpy RK4, and gradients come from finite differences
    (one simulation per variable, plus one). With output bounds the box-only problem is
    solved first and kept when its plan meets the bounds. This is the analogue of the
    thesis's MATLAB ``fmincon`` and shows where its 560 s per 10 s simulation
    (Table 3.5) came from. Seconds per step at Np = 100: run it in a closed loop for a
    few steps only.
"""

from __future__ import annotations

import time

import numpy as np

from .._arguments import check_choice, check_int, check_positive
from ._common import (
    MPCFailure,
    MPCSolution,
    SolverResult,
    check_on_failure,
    fixed_horizon,
    reference_matrix,
    settle,
    state_vector,
    tracking_cost,
)
from .problem import ProblemView, TrackingProblem
from .solvers import check_ipopt_options, check_options_dict, check_slsqp_options

__all__ = ["NonlinearMPC"]

METHODS = ("ipopt", "slsqp")

IPOPT_DEFAULTS = {
    "ipopt.print_level": 0,
    "print_time": False,
    "ipopt.sb": "yes",
    "ipopt.tol": 1e-8,
    "ipopt.max_iter": 500,
    "ipopt.linear_solver": "mumps",
}
IPOPT_WARM = {
    "ipopt.warm_start_init_point": "yes",
    "ipopt.warm_start_bound_push": 1e-8,
    "ipopt.warm_start_mult_bound_push": 1e-8,
    "ipopt.mu_init": 1e-5,
}


class NonlinearMPC(ProblemView):
    """Nonlinear MPC on the true model, the baseline of thesis 3.5-3.6 (problem 2.41).

    Parameters
    ----------
    system : ControlSystem
        The model; for ``"ipopt"`` its f must be written with :mod:`koopedu.systems.ops`
        (so ``system.casadi_step`` exists).
    dt : float
        Sampling time, s.
    horizon : int
        Np >= 1.
    problem : TrackingProblem, optional
        A ready-made tracking problem on the rows of x, instead of the keywords.
    **problem_keywords
        The keywords of :class:`koopedu.mpc.TrackingProblem` (``Q`` and ``R`` required),
        documented there; its rows are here the rows of the state x. An unknown keyword
        is a TypeError naming it.
    method : {"ipopt", "slsqp"}
    warm_start : bool
        Start each solve from the previous solution shifted by one step (default True),
        with IPOPT's warm-start settings; a solve with no previous solution is cold.
    solver_options : dict, optional
        CasADi/IPOPT options (``"ipopt.tol"``, ...) for ``"ipopt"``, applied to the cold
        and the warm solver; ``scipy`` options (``maxiter``, ``ftol``, ...) for
        ``"slsqp"``. Unknown keys (and, for IPOPT, values it rejects) raise a ValueError
        at construction.
    on_failure : {"raise", "fallback"}
        As in :class:`koopedu.KoopmanMPC`. IPOPT's "Solved_To_Acceptable_Level" counts as
        success (its status is recorded).

    Notes
    -----
    The controller's internal state is the predicted plant state, so the loop's open-loop
    and re-initialized modes (3.5-3.6) apply to it as to Koopman MPC.
    """

    horizon = fixed_horizon

    def __init__(self, system, dt: float, horizon: int = 100, *, problem=None,
                 method: str = "ipopt", warm_start: bool = True,
                 solver_options: dict | None = None, on_failure: str = "raise",
                 **problem_keywords):
        for attr in ("n_states", "n_inputs", "step", "simulate"):
            if not hasattr(system, attr):
                raise ValueError(f"`system` must be a koopedu ControlSystem, got "
                                 f"{type(system).__name__}")
        self.system = system
        self.dt = check_positive(dt, "dt")
        self._horizon = check_int(horizon, "horizon", minimum=1)
        self.n, self.m = system.n_states, system.n_inputs
        self.problem = TrackingProblem.from_keywords(problem, problem_keywords,
                                                     n_rows=self.n, n_inputs=self.m)
        self.method = check_choice(method, "method", METHODS)
        self.warm_start = bool(warm_start)
        self.solver_options = check_options_dict(solver_options)
        if self.method == "ipopt":
            check_ipopt_options(self.solver_options)
        else:
            check_slsqp_options(self.solver_options)
        self.on_failure = check_on_failure(on_failure)
        self.last: MPCSolution | None = None
        self._previous_u: np.ndarray | None = None
        self._warm: dict | None = None
        self._s_scale = max(1.0, self.problem.soft_linear)       # SLSQP: t = c s
        if self.method == "ipopt":
            self._build_ipopt()

    # ------------------------------------------------------------ controller protocol
    @property
    def n_states(self) -> int:
        """n, the state size of the model (and of the plant it controls)."""
        return self.n

    @property
    def n_inputs(self) -> int:
        """m, the number of inputs."""
        return self.m

    def initial_state(self, x) -> np.ndarray:
        """The internal state is the plant state itself: x (n,)."""
        return state_vector(x, self.n).copy()

    def predict_state(self, x, u) -> np.ndarray:
        """The model's next state F(x, u) (RK4 over dt), for the open-loop modes (3.5-3.6)."""
        return self.system.step(x, np.atleast_1d(np.asarray(u, float)), self.dt)

    def output_of(self, x) -> np.ndarray:
        return np.asarray(x)[self.output]

    def control(self, x, y_ref) -> np.ndarray:
        """u_0 for the measured state x (n,) and reference y_ref (p, Np+1) or (p,)."""
        return self.control_from(self.initial_state(x), y_ref)

    def control_from(self, x0, y_ref) -> np.ndarray:
        """u_0 from a given initial state x0 (n,); see :meth:`control`."""
        t0 = time.perf_counter()
        x0 = state_vector(x0, self.n, "x0").copy()
        ref = reference_matrix(y_ref, self.n_outputs, self.horizon)
        t_qp = time.perf_counter()
        if self.method == "ipopt":
            result, X = self._solve_ipopt(x0, ref)   # X: the solver's states (multiple shooting)
        else:
            result, X = self._solve_slsqp(x0, ref), None
        t_qp = time.perf_counter() - t_qp

        def predict(U):
            if X is not None and result.ok:
                return X[self.output]
            return self.system.simulate(x0, U, self.dt)[self.output]

        try:
            sol = settle(result, horizon=self.horizon, u_min=self.u_min, u_max=self.u_max,
                         on_failure=self.on_failure, previous=self._previous_u,
                         predict=predict,
                         cost=lambda Y, U: tracking_cost(Y, ref, U, self.Q, self.R, self.QN),
                         n_slack_rows=self.problem.n_slack_per_step, started=t0,
                         who=f"NonlinearMPC ({self.method})")
        except MPCFailure as exc:
            self.last = exc.solution
            self._warm = None                       # the next solve is a cold one
            raise
        if not sol.ok:
            self._warm = None
        sol.lift_time, sol.qp_time = 0.0, t_qp        # no lift: the state is the model's
        self.last = sol
        self._previous_u = sol.u
        return sol.u0

    def reset(self, x0=None) -> None:
        """Forget the previous solution (warm start and fallback plan); the next solve is
        cold. ``x0`` is accepted for the common controller protocol and not needed here."""
        self.last = None
        self._previous_u = None
        self._warm = None

    # ------------------------------------------------------------ IPOPT, multiple shooting
    def _build_ipopt(self) -> None:
        import casadi as ca

        n, m, Np, p, q, ns = self.n, self.m, self.horizon, self.n_outputs, self.n_con, self.n_slack
        F = self.system.casadi_step(self.dt)              # RK4, SX
        X = ca.SX.sym("X", n, Np + 1)
        U = ca.SX.sym("U", m, Np)
        S = ca.SX.sym("S", self.problem.n_slack_per_step, Np)   # s_{i,j}: one per step
        x0 = ca.SX.sym("x0", n)
        Rf = ca.SX.sym("r", p, Np + 1)
        Qc, Rc, QNc = ca.DM(self.Q), ca.DM(self.R), ca.DM(self.QN)
        J = 0
        g = [X[:, 0] - x0]                                  # x_0 = x_k
        for i in range(Np):
            e = X[self.output, i] - Rf[:, i]
            J += ca.mtimes([e.T, Qc, e]) + ca.mtimes([U[:, i].T, Rc, U[:, i]])
            g.append(X[:, i + 1] - F(X[:, i], U[:, i]))     # multiple shooting (2.41)
        e = X[self.output, Np] - Rf[:, Np]
        J += ca.mtimes([e.T, QNc, e])
        lbg = [np.zeros(n * (Np + 1))]
        ubg = [np.zeros(n * (Np + 1))]
        # Bounds on the constrained states, i = 1..Np.
        lbx_X = np.full((n, Np + 1), -np.inf)
        ubx_X = np.full((n, Np + 1), np.inf)
        if q and ns == 0:                                   # hard: variable bounds
            for j, row in enumerate(self.constrained):
                lbx_X[row, 1:] = self.y_min[j]
                ubx_X[row, 1:] = self.y_max[j]
        elif ns:                                            # soft: y - s <= y_max, y + s >= y_min
            J += self.soft_weight * ca.sumsqr(S) + self.soft_linear * ca.sum1(ca.vec(S))
            for j, row in enumerate(self.constrained):
                g.append((X[row, 1:] - S[j, :]).T)
                lbg.append(np.full(Np, -np.inf))
                ubg.append(np.full(Np, self.y_max[j]))
                g.append((X[row, 1:] + S[j, :]).T)
                lbg.append(np.full(Np, self.y_min[j]))
                ubg.append(np.full(Np, np.inf))
        w = ca.vertcat(ca.vec(X), ca.vec(U), ca.vec(S))
        par = ca.vertcat(x0, ca.vec(Rf))
        nlp = {"x": w, "p": par, "f": J, "g": ca.vertcat(*g)}
        # Cold settings for solves from a rollout, warm-start settings only for solves
        # from the shifted previous solution (CasADi fixes options when it builds a solver).
        cold = {**IPOPT_DEFAULTS, **self.solver_options}
        self._nlp = ca.nlpsol("nmpc", "ipopt", nlp, cold)
        self._nlp_warm = (ca.nlpsol("nmpc_warm", "ipopt", nlp,
                                    {**IPOPT_DEFAULTS, **IPOPT_WARM, **self.solver_options})
                          if self.warm_start else None)
        self._lbg = np.concatenate(lbg)
        self._ubg = np.concatenate(ubg)
        self._lbx = np.concatenate([lbx_X.reshape(-1, order="F"),
                                    np.tile(self.u_min, Np), np.zeros(ns)])
        self._ubx = np.concatenate([ubx_X.reshape(-1, order="F"), np.tile(self.u_max, Np),
                                    np.full(ns, np.inf)])
        self._n_w = w.shape[0]

    def _initial_guess(self, x0):
        """Shifted previous solution (primal and multipliers), or a rollout of u = 0."""
        n, m, Np, ns = self.n, self.m, self.horizon, self.n_slack
        if self.warm_start and self._warm is not None:
            w = self._warm["w"]
            X = w[:n * (Np + 1)].reshape(n, Np + 1, order="F")
            U = w[n * (Np + 1):n * (Np + 1) + m * Np].reshape(m, Np, order="F")
            S = w[n * (Np + 1) + m * Np:].reshape(-1, Np, order="F")
            Xs = np.hstack([X[:, 1:], X[:, -1:]])
            Xs[:, 0] = x0
            Us = np.hstack([U[:, 1:], U[:, -1:]])
            Ss = np.hstack([S[:, 1:], S[:, -1:]])
            w0 = np.concatenate([Xs.reshape(-1, order="F"), Us.reshape(-1, order="F"),
                                 Ss.reshape(-1, order="F")])
            lam_x, lam_g = self._warm["lam_x"], self._warm["lam_g"]
            # shift the multipliers of the stage blocks the same way
            lx_X = lam_x[:n * (Np + 1)].reshape(n, Np + 1, order="F")
            lx_U = lam_x[n * (Np + 1):n * (Np + 1) + m * Np].reshape(m, Np, order="F")
            lam_x = np.concatenate([np.hstack([lx_X[:, 1:], lx_X[:, -1:]]).reshape(-1, order="F"),
                                    np.hstack([lx_U[:, 1:], lx_U[:, -1:]]).reshape(-1, order="F"),
                                    lam_x[n * (Np + 1) + m * Np:]])
            lg_dyn = lam_g[:n * (Np + 1)].reshape(n, Np + 1, order="F")
            lam_g = np.concatenate([np.hstack([lg_dyn[:, 1:], lg_dyn[:, -1:]]).reshape(-1, order="F"),
                                    lam_g[n * (Np + 1):]])
            return w0, lam_x, lam_g
        U = np.clip(np.zeros((m, Np)), self.u_min[:, None], self.u_max[:, None])
        X = self.system.simulate(x0, U, self.dt)
        if not np.all(np.isfinite(X)):
            X = np.repeat(x0[:, None], Np + 1, axis=1)
        w0 = np.concatenate([X.reshape(-1, order="F"), U.reshape(-1, order="F"), np.zeros(ns)])
        return w0, None, None

    def _solve_ipopt(self, x0, ref) -> tuple[SolverResult, np.ndarray | None]:
        """One IPOPT solve: the warm solver from the shifted previous solution, else the
        cold one from a rollout. Returns the result and the predicted states (n, Np+1)."""
        n, m, Np = self.n, self.m, self.horizon
        w0, lam_x, lam_g = self._initial_guess(x0)
        warm = lam_x is not None
        solver = self._nlp_warm if warm else self._nlp
        args = dict(x0=w0, p=np.concatenate([x0, ref.reshape(-1, order="F")]), lbx=self._lbx,
                    ubx=self._ubx, lbg=self._lbg, ubg=self._ubg)
        if warm:
            args.update(lam_x0=lam_x, lam_g0=lam_g)
        try:
            res = solver(**args)
        except RuntimeError as exc:
            return SolverResult(None, f"error: {exc}", False, warm=warm), None
        stats = solver.stats()
        status = str(stats.get("return_status", "unknown"))
        ok = bool(stats.get("success", False)) or status == "Solved_To_Acceptable_Level"
        w = np.asarray(res["x"], float).reshape(-1)
        ok = ok and bool(np.all(np.isfinite(w)))
        iters = stats.get("iter_count")
        if not ok:
            return SolverResult(None, status, False, iterations=iters, warm=warm), None
        self._warm = {"w": w, "lam_x": np.asarray(res["lam_x"], float).reshape(-1),
                      "lam_g": np.asarray(res["lam_g"], float).reshape(-1)}
        X = w[:n * (Np + 1)].reshape(n, Np + 1, order="F")
        U = w[n * (Np + 1):n * (Np + 1) + m * Np].reshape(m, Np, order="F")
        S = w[n * (Np + 1) + m * Np:].reshape(-1, Np, order="F")
        # IPOPT may relax bounds by ~1e-8 (bound_push); settle() clips u back into them
        return SolverResult(U, status, True, slack=S, iterations=iters, warm=warm), X

    # ------------------------------------------------------------ SLSQP, single shooting
    # The decision vector is v = [U (time-major, m Np); t ((n_con, Np) flattened by rows)],
    # t = c s with c = max(1, soft_linear): the scaled slacks have O(1) cost gradients
    # (the l1 weight is then 1); unscaled, SLSQP's line search failed ("Positive
    # directional derivative") whenever a violation was unavoidable.
    def _slsqp_cost(self, v, x0, ref):
        m, Np, ns = self.m, self.horizon, self.n_slack
        U = v[:m * Np].reshape(Np, m).T
        X = self.system.simulate(x0, U, self.dt)
        if not np.all(np.isfinite(X)):
            return 1e20
        J = tracking_cost(X[self.output], ref, U, self.Q, self.R, self.QN)
        if ns:                                # one slack per step and bound
            s = v[m * Np:] / self._s_scale
            J += self.soft_weight * float(s @ s) + self.soft_linear * float(np.sum(s))
        return J

    def _slsqp_constraints(self, v, x0):
        """Output bounds as g(v) >= 0: [y_max + s - y; y - y_min + s] over i = 1..Np."""
        m, Np, ns = self.m, self.horizon, self.n_slack
        U = v[:m * Np].reshape(Np, m).T
        Y = self.system.simulate(x0, U, self.dt)[self.constrained, 1:]
        s = v[m * Np:].reshape(-1, Np) / self._s_scale if ns else 0.0
        up, lo = np.isfinite(self.y_max), np.isfinite(self.y_min)
        return np.concatenate([((self.y_max[:, None] + s) - Y)[up].ravel(),
                               (Y - (self.y_min[:, None] - s))[lo].ravel()])

    def _solve_slsqp(self, x0, ref) -> SolverResult:
        """Single shooting with SLSQP. With output bounds it first solves with the input
        box alone and keeps that plan if it meets every bound: a local minimum of the
        box-only problem that is feasible is a local minimum of the bounded one (whose
        cost is the same plus a penalty >= 0), at a fraction of the cost (no slacks, no
        constraint Jacobian by finite differences)."""
        from scipy.optimize import minimize

        m, Np, ns = self.m, self.horizon, self.n_slack
        warm = self.warm_start and self._previous_u is not None
        if warm:
            U0 = np.hstack([self._previous_u[:, 1:], self._previous_u[:, -1:]])
        else:
            U0 = np.zeros((m, Np))
        U0 = np.clip(U0, self.u_min[:, None], self.u_max[:, None])
        box = [(None if np.isinf(lo) else lo, None if np.isinf(hi) else hi)
               for lo, hi in zip(np.tile(self.u_min, Np), np.tile(self.u_max, Np), strict=True)]
        opts = {"maxiter": 100, "ftol": 1e-6}
        opts.update(self.solver_options)
        iters = 0
        if self.n_con:                           # the box-only problem first
            res = minimize(self._slsqp_cost, U0.T.reshape(-1), args=(x0, ref), method="SLSQP",
                           bounds=box, options=opts)
            iters = int(res.nit)
            if res.success and np.all(self._slsqp_constraints(
                    np.concatenate([res.x, np.zeros(ns)]), x0) >= 0):
                return SolverResult(res.x.reshape(Np, m).T, str(res.message), True,
                                    slack=np.zeros((self.problem.n_slack_per_step, Np)),
                                    iterations=iters, warm=warm)
        s0 = np.zeros(ns)
        if ns:                  # start the slacks at the violations of the initial guess
            Y0 = self.system.simulate(x0, U0, self.dt)[self.constrained, 1:]
            viol = np.maximum(Y0 - self.y_max[:, None], self.y_min[:, None] - Y0)
            s0 = np.nan_to_num(np.maximum(viol, 0.0), posinf=0.0).reshape(-1) * self._s_scale
        v0 = np.concatenate([U0.T.reshape(-1), s0])
        cons = []
        if self.n_con:
            cons = [{"type": "ineq", "fun": self._slsqp_constraints, "args": (x0,)}]
        res = minimize(self._slsqp_cost, v0, args=(x0, ref), method="SLSQP",
                       bounds=box + [(0.0, None)] * ns, constraints=cons, options=opts)
        status, iters = str(res.message), iters + int(res.nit)
        if not res.success:
            return SolverResult(None, status, False, iterations=iters, warm=warm)
        U = res.x[:m * Np].reshape(Np, m).T
        slack = res.x[m * Np:].reshape(-1, Np) / self._s_scale if ns else None
        return SolverResult(U, status, True, slack=slack, iterations=iters, warm=warm)

    def __repr__(self):
        return (f"NonlinearMPC({self.system.name}, horizon={self.horizon}, output={self.output}, "
                f"method={self.method!r})")
