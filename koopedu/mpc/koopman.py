"""Koopman MPC in the dense (condensed) form of thesis 2.7.3, (2.42)-(2.44).

The lifted linear predictor z+ = A z + B u, y = C[output] z (2.7) turns the nonlinear MPC
problem (2.41) into the convex QP (2.39); eliminating the predicted states z_1 ... z_Np
with Z = Abar z_0 + Bbar U (2.44) gives a QP in the inputs U alone (2.42):

    minimize over U (m Np), s   U^T H U + (G^T z_0 + D r)^T U
                                + sum_i soft_weight ||s_i||^2 + soft_linear sum(s_i)
    subject to                  u_min <= u_i <= u_max,                        i = 0..Np-1
                                y_min - s_i <= y_c,i <= y_max + s_i, s_i >= 0  i = 1..Np
    parameters                  z_0 = psi(x_k), r = [r_0; ...; r_Np]

where y_c,i = C[constrained] z_i is affine in z_0 and U (2.44), and s_i (n_con,) is the
slack of step i (soft bounds; without them s is absent and the output rows are hard).

H, G, D and the constraint maps are built once, offline (:mod:`koopedu.mpc.condense`), so
online a step is: lift, one matrix-vector product for the linear term
q = [D G^T] [r; z_0], the bound vectors, one warm-started QP solve whose size does not
depend on the lift dimension N, and one product [Ly My] [z_0; U] for the plan's outputs,
all on buffers allocated at construction.
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.sparse as sp

from .._arguments import ShapeError, check_choice, frozen
from ._common import MPCSolution, SolverResult, reference_matrix, tracking_cost
from ._linear import LinearMPC
from .condense import condensed_cost_from_outputs, output_maps
from .solvers import (
    check_cvxpy_solver,
    check_keys,
    check_options_dict,
    daqp_settings,
    osqp_settings,
)

__all__ = ["KoopmanMPC"]


DIRECT_SOLVERS = ("daqp", "osqp")
PATHS = ("direct", "cvxpy")
_INF = 1e30            # what OSQP and DAQP treat as infinity

# Tight tolerances so OSQP agrees with the exact active-set solution to ~1e-6. Polishing
# is off: osqp 1.x prints "Polishing not needed" to stdout even with verbose=False.
OSQP_DEFAULTS = dict(eps_abs=1e-8, eps_rel=1e-8, polishing=False, max_iter=50000,
                     verbose=False, warm_starting=True)
CVXPY_OSQP_DEFAULTS = dict(eps_abs=1e-8, eps_rel=1e-8, polishing=False, max_iter=50000)


class KoopmanMPC(LinearMPC):
    """Dense (condensed) Koopman MPC, thesis (2.42)-(2.44) with the tracking cost (3.5).

    J = sum_{i=0}^{Np-1} [(y_i - r_i)^T Q (y_i - r_i) + u_i^T R u_i] + (y_Np - r_Np)^T QN (y_Np - r_Np),
    y_i = C[output] z_i, z_{i+1} = A z_i + B u_i, z_0 = psi(x_k).

    Parameters
    ----------
    model : KoopmanPredictor
        A (N, N), B (N, m), C (n, N) and ``lift`` psi: x (n,) -> z (N,).
    horizon : int
        Np >= 1 (the thesis: 100 steps = 1 s).
    problem : TrackingProblem, optional
        A ready-made tracking problem on the rows of C, instead of the keywords.
    **problem_keywords
        The tracking problem (3.5): ``Q``, ``R`` (required), ``QN``, ``u_min``,
        ``u_max``, ``y_min``, ``y_max``, ``output``, ``constrained``, ``soft``,
        ``soft_weight``, ``soft_linear``, documented once in
        :class:`koopedu.mpc.TrackingProblem`; its rows are here the rows of C (y = C[output]
        z). An unknown keyword is a TypeError naming it. Output bounds are **soft** by
        default (the QP is never infeasible; a needed violation is paid for by slacks);
        ``soft=False`` gives hard bounds, as in Korda and Mezic (2018), whose linear MPC
        is then infeasible where the soft one quietly violates the bound.
    path : {"direct", "cvxpy"}
        ``"direct"`` (default) hands the precomputed QP straight to ``solver``;
        ``"cvxpy"`` solves the same QP as a CVXPY problem compiled once (DPP), whose
        parameters are the linear term h = G^T z_0 + D r and the free output response,
        warm-started.
    solver : str, optional
        For ``path="direct"``: ``"daqp"`` (default, dual active set, exact) or ``"osqp"``.
        For ``path="cvxpy"``: any installed CVXPY QP solver name (default ``"OSQP"``).
    solver_options : dict, optional
        Passed to the solver (OSQP settings, DAQP settings, or ``problem.solve`` keywords).
        Unknown solver names and option keys raise a ValueError here, at construction,
        listing the valid ones.
    on_failure : {"raise", "fallback"}
        What a failed solve does: raise :class:`MPCFailure` (default), or apply the shifted
        previous plan and record the failure in :attr:`last`.

    Attributes
    ----------
    problem : TrackingProblem
        The frozen cost, bounds and soft-constraint settings; ``Q``, ``R``, ``QN``,
        ``u_min``, ``u_max``, ``y_min``, ``y_max``, ``output``, ``constrained``,
        ``soft``, ``soft_weight``, ``soft_linear`` are read-only views of it.
    n_var : int
        Variables of the dense QP: m Np inputs plus n_con Np slacks if the bounds are soft.
    H : array (m Np, m Np); G : array (N, m Np); D : array (m Np, (Np+1) p)
        The dense cost U^T H U + (G^T z_0 + D r)^T U (2.42)-(2.43), read-only. Built from
        the products C[output] A^i (:func:`koopedu.mpc.condense.output_maps`): Abar and
        Bbar of (2.44) are not kept (unit 04 forms them, with
        :func:`koopedu.mpc.condense.prediction_matrices`).
    A, B, C : arrays, read-only copies of the model's (a later change to ``model.A``
        leaves the controller as it was built).
    last : MPCSolution
        The record of the latest solve.

    Notes
    -----
    The controller's internal state is the lifted state z. ``control(x, y_ref)`` lifts the
    measurement (Algorithm 1); ``control_from(z, y_ref)`` solves from any z, and
    ``predict_state(z, u)`` = A z + B u propagates it, which is how
    :func:`koopedu.closed_loop` runs the thesis's open-loop (3.5) and periodically
    re-initialized (3.6) modes. Online work per step: the lift, h = G^T z_0 + D r and the
    free output response (matrix-vector products), one warm-started QP solve of m Np
    variables (plus one slack per step and soft-bounded output), independent of N. With
    DAQP and output bounds a step first solves the QP with the input box alone and keeps
    that plan if it meets every output bound, which makes it the exact solution of the
    whole problem (the slacks are then zero); with soft bounds it next solves the
    hard-bounded QP in U and keeps that plan if every output multiplier is below
    ``soft_linear`` (the exact-penalty certificate). Only a step whose bound must really
    be violated solves the QP with the slacks.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> A = np.array([[1.0, 0.1], [0.0, 0.9]]); B = np.array([[0.0], [0.1]])
    >>> model = ke.KoopmanPredictor(A, B, np.eye(2), ke.IdentityLift(2), dt=0.1)
    >>> mpc = ke.KoopmanMPC(model, horizon=20, Q=10.0, R=0.1, u_min=-1, u_max=1, output=[0])
    >>> u0 = mpc.control(np.zeros(2), [1.0])
    >>> u0.shape, mpc.last.status, bool(abs(u0[0] - 1.0) < 1e-9)
    ((1,), 'solved', True)
    """

    def __init__(self, model, horizon: int = 100, *, problem=None, path: str = "direct",
                 solver: str | None = None, solver_options: dict | None = None,
                 on_failure: str = "raise", **problem_keywords):
        super().__init__(model, horizon, problem=problem, on_failure=on_failure,
                         **problem_keywords)
        self.path = check_choice(path, "path", PATHS)
        self.solver_options = check_options_dict(solver_options)
        if self.path == "direct":
            self.solver = check_choice("daqp" if solver is None else str(solver).lower(),
                                       "solver", DIRECT_SOLVERS)
            check_keys(self.solver_options,
                       osqp_settings() if self.solver == "osqp" else daqp_settings(),
                       self.solver.upper())
        else:
            self.solver = check_cvxpy_solver("OSQP" if solver is None else solver,
                                             self.solver_options)
        self._build_offline()
        if self.path == "direct":
            self._setup_direct()
        else:
            self._setup_cvxpy()

    # ------------------------------------------------------------ a model that changes
    def update_model(self, A, B) -> None:
        """Replace the predictor's A (N, N) and B (N, m) in place, keeping the lift, C, the
        tracking problem, the solver and its settings: the controller then solves exactly
        the QP that ``KoopmanMPC`` would build from the new model, without rebuilding it.

        For a model that changes at every step, e.g. Korda and Mezic's (2018, section
        8.2) linear MPC re-linearized at (x_k, u_{k-1}) (an affine model x+ = A x + B u + c
        written on z = [x; 1], as :func:`koopedu.local_linearization` does:
        A = [[A, c], [0, 1]], so the affine term c is the last column of A). What an update
        redoes is the model-dependent part of the offline work: the output maps and the
        condensed cost (2.43)-(2.44) and the solver's matrices, which DAQP and OSQP take
        as an update of the problem they already hold; what it skips is the validation of
        the problem and the model and the solver's setup. ``benchmarks/dc_motor.py``
        measures the two (update against rebuild).

        Parameters
        ----------
        A : array, shape (N, N)
        B : array, shape (N, m)
            Same shapes as the model's (a ShapeError names the one that differs).

        Notes
        -----
        The warm start is kept (the previous plan is a good start for a slowly changing
        model); :meth:`reset` forgets it. ``self.model`` is not changed: :attr:`A` and
        :attr:`B` are the controller's model from now on.

        Examples
        --------
        >>> import numpy as np, koopedu as ke
        >>> A = np.array([[1.0, 0.1], [0.0, 0.9]]); B = np.array([[0.0], [0.1]])
        >>> model = ke.KoopmanPredictor(A, B, np.eye(2), ke.IdentityLift(2), dt=0.1)
        >>> mpc = ke.KoopmanMPC(model, horizon=20, Q=10.0, R=0.1, u_min=-1, u_max=1, output=[0])
        >>> mpc.update_model(0.9 * A, 2.0 * B)
        >>> rebuilt = ke.KoopmanMPC(ke.KoopmanPredictor(0.9 * A, 2.0 * B, np.eye(2),
        ...     ke.IdentityLift(2), dt=0.1), horizon=20, Q=10.0, R=0.1, u_min=-1, u_max=1,
        ...     output=[0])
        >>> bool(np.allclose(mpc.control(np.ones(2), [0.0]), rebuilt.control(np.ones(2), [0.0])))
        True
        """
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        for name, new, old in (("A", A, self.A), ("B", B, self.B)):
            if new.shape != old.shape:
                raise ShapeError(f"`{name}` must have the model's shape {old.shape}, "
                                 f"found {new.shape}")
            if not np.all(np.isfinite(new)):
                raise ValueError(f"`{name}` contains NaN or infinite entries")
        self.A = frozen(A, "A")
        self.B = frozen(B, "B")
        keep = getattr(self, "_daqp_keep", None)
        hard_keep = getattr(self, "_hard_keep", None)
        self._build_offline()
        if self.path == "cvxpy":
            self._setup_cvxpy()
            return
        if self.solver == "osqp":
            self._setup_direct()
            return
        P, Ag, lb, ub = self._qp_data()
        same = np.array_equal(np.any(Ag != 0, axis=1), keep)
        if self.n_slack:
            same = same and np.array_equal(np.any(self._Byc != 0, axis=1), hard_keep)
        if not same:                       # another pattern of zero rows: set up anew
            self._setup_direct()
            return
        nU = self.m * self.horizon
        Ak = Ag[self._daqp_keep]
        flags = [self._daqp.update(H=np.ascontiguousarray(P), A=np.ascontiguousarray(Ak))
                 if Ak.shape[0] else self._daqp.update(H=np.ascontiguousarray(P))]
        if self._daqp_box is not None:
            flags.append(self._daqp_box.update(H=np.ascontiguousarray(P[:nU, :nU])))
        if self._daqp_hard is not None:
            Ah = self._Byc[self._hard_keep]
            flags.append(self._daqp_hard.update(H=np.ascontiguousarray(P[:nU, :nU]),
                                                A=np.ascontiguousarray(Ah))
                         if Ah.shape[0] else
                         self._daqp_hard.update(H=np.ascontiguousarray(P[:nU, :nU])))
        if any((f[0] if isinstance(f, tuple) else f) < 0 for f in flags):
            self._setup_direct()           # DAQP refused the update: set up anew

    # ------------------------------------------------------------ offline (2.43)-(2.44)
    def _condense(self):
        """The dense QP's matrices from the products C A^i: (H, G, D, Ly, My, Ayc, Byc).

        H, G, D are the cost (2.43); Y = Ly z_0 + My U the tracked outputs y_0 ... y_Np and
        Y_c = Ayc z_0 + Byc U the constrained outputs y_c,1 ... y_c,Np (2.44). Abar and
        Bbar of (2.44) are never formed (O(Np N^2) memory): the cost and the bounds only see
        outputs, and :func:`koopedu.mpc.condense.output_maps` builds their maps by the
        recursion C A^i = (C A^(i-1)) A in O(Np p N) memory, once for the union of the
        tracked and the constrained rows of C. The matrices are those of the teaching path
        (:func:`prediction_matrices`, :func:`condensed_cost`, :func:`constraint_matrices`)
        up to rounding.
        """
        Np, q = self.horizon, self.n_con
        rows = list(self.output) + [r for r in self.constrained if r not in self.output]
        L, M = output_maps(self.A, self.B, self.C[rows], Np)                 # (2.44), outputs

        def pick(which):                 # the block rows of C[which] from those of C[rows]
            idx = [rows.index(r) for r in which]
            if idx == list(range(len(rows))):
                return L, M
            sel = (np.arange(Np + 1)[:, None] * len(rows) + np.asarray(idx)[None, :]).ravel()
            return L[sel], M[sel]

        Ly, My = pick(self.output)
        H, G, D = condensed_cost_from_outputs(Ly, My, self.Q, self.R, self.QN, Np)  # (2.43)
        if q:
            Lc, Mc = pick(self.constrained)
            Ayc, Byc = Lc[q:], Mc[q:]                                        # i = 1..Np
        else:
            Ayc, Byc = np.zeros((0, self.N)), np.zeros((0, self.m * Np))
        return H, G, D, Ly, My, Ayc, Byc

    def _build_offline(self) -> None:
        """The QP data of :meth:`_condense`, laid out for the online step.

        A step needs two matrix-vector products, each with one stacked matrix and a slice
        of one buffer b = [r; z_0; U] ((Np+1) p + N + m Np): the linear term of (2.42)
        q = [D G^T] [r; z_0] and the plan's outputs Y = [Ly My] [z_0; U]. H, G, D are
        read-only; G and D are views of [D G^T].
        """
        Np, N, m, p = self.horizon, self.N, self.m, self.n_outputs
        H, G, D, Ly, My, Ayc, Byc = self._condense()
        nU, nr = m * Np, (Np + 1) * p
        # Read-only copies (not checked for finiteness: an overflowing A^i is the model's).
        self._DG = frozen(np.hstack([D, G.T]), "[D G^T]", finite=False)   # (m Np, (Np+1) p + N)
        self._LM = frozen(np.hstack([Ly, My]), "[Ly My]", finite=False)   # ((Np+1) p, N + m Np)
        self.H = frozen(H, "H", finite=False)
        self.D, self._Gt = self._DG[:, :nr], self._DG[:, nr:]
        self.G = self._Gt.T
        self._Ly, self._My = self._LM[:, :N], self._LM[:, N:]
        self._Ayc = frozen(Ayc, "Ayc", finite=False)               # C-contiguous copies
        self._Byc = frozen(Byc, "Byc", finite=False)
        self._ymin_t = np.tile(self.y_min, Np)
        self._ymax_t = np.tile(self.y_max, Np)
        self._umin_t = np.tile(self.u_min, Np)
        self._umax_t = np.tile(self.u_max, Np)
        self._clip = bool(np.isfinite(self._umin_t).any() or np.isfinite(self._umax_t).any())
        self.n_var = nU + self.n_slack               # U, then one slack per step and bound
        # The online buffer and its slices; q = [G^T z_0 + D r; soft_linear 1].
        self._p, self._nU, self._nr = p, nU, nr
        self._b = np.zeros(nr + N + nU)
        self._b_r, self._b_z = self._b[:nr], self._b[nr:nr + N]
        self._b_rz, self._b_zU, self._b_U = self._b[:nr + N], self._b[nr:], self._b[nr + N:]
        self._b_r_steps = self._b_r.reshape(Np + 1, p)              # row i: r_i
        self._q = np.full(self.n_var, self.soft_linear if self.n_slack else 0.0)
        self._qU = self._q[:nU]
        # The cost (3.5) of a plan from Y - r and U: with diagonal weights (the usual
        # case) ||sq (Y - r)||^2 + ||sr U||^2, sq and sr the stacked square roots.
        self._cost_sq = self._cost_sr = None
        if all(np.array_equal(W, np.diag(np.diag(W))) for W in (self.Q, self.QN, self.R)):
            self._cost_sq = np.sqrt(np.concatenate([np.tile(np.diag(self.Q), Np),
                                                    np.diag(self.QN)]))
            self._cost_sr = np.sqrt(np.tile(np.diag(self.R), Np))
        self._no_slack = np.zeros((self.problem.n_slack_per_step, Np))
        self._no_slack.setflags(write=False)         # shared by the records, never written

    def _predict_outputs(self, z0, U) -> np.ndarray:
        """y_0 ... y_Np under U (m, Np), shape (p, Np+1): Y = Ly z_0 + My U (O(Np N) work)."""
        Yv = self._Ly @ z0 + self._My @ U.T.reshape(-1)
        return Yv.reshape(self.horizon + 1, self.n_outputs).T

    def _qp_data(self):
        """The QP 0.5 x^T P x + q^T x, lb <= x <= ub, l <= Ag x <= u over x = [U; s]
        (slacks s last).

        s = [s_1; ...; s_Np] is time-major like the constrained outputs
        y_c = [y_c,1; ...; y_c,Np] = Ayc z_0 + Byc U, so the soft rows are
        [Byc, -I] x <= y_max - Ayc z_0 and [Byc, I] x >= y_min - Ayc z_0.

        Returns P (dense), the general rows Ag, and the variable bounds lb, ub; the row
        bounds l, u move with z_0 (:meth:`_row_bounds`), q with z_0 and r
        (:meth:`_linear_term`).
        """
        nU, ns, q = self.m * self.horizon, self.n_slack, self.n_con
        P = np.zeros((self.n_var, self.n_var))
        P[:nU, :nU] = 2.0 * self.H
        P[nU:, nU:] = 2.0 * self.soft_weight * np.eye(ns)
        if q == 0:
            Ag = np.zeros((0, self.n_var))
        elif ns == 0:                                   # hard: y_min <= y_c <= y_max
            Ag = self._Byc.copy()
        else:                                           # soft: y_c - s <= y_max, y_c + s >= y_min
            S = np.eye(ns)                              # one slack per step and bound
            Ag = np.vstack([np.hstack([self._Byc, -S]), np.hstack([self._Byc, S])])
        lb = np.concatenate([self._umin_t, np.zeros(ns)])
        ub = np.concatenate([self._umax_t, np.full(ns, np.inf)])
        return P, Ag, lb, ub

    def _row_bounds(self, z0) -> tuple[np.ndarray, np.ndarray]:
        """l and u of the general rows Ag x for z_0 (see :meth:`_qp_data`)."""
        if self.n_con == 0:
            return np.zeros(0), np.zeros(0)
        free = self._Ayc @ z0
        lo, hi = self._ymin_t - free, self._ymax_t - free
        if self.n_slack == 0:
            return lo, hi
        n_rows = self.n_con * self.horizon
        return (np.concatenate([np.full(n_rows, -np.inf), lo]),
                np.concatenate([hi, np.full(n_rows, np.inf)]))

    # ------------------------------------------------------------ online step
    def _linear_term(self, z0, y_ref):
        """(z_0, the reference (p, Np+1), q): q = G^T z_0 + D r of (2.42), plus the slack
        weights, in the controller's own buffer (overwritten by the next step).

        One product [D G^T] [r; z_0]. Arguments that are already float arrays of the right
        shape are used as they are, and their finiteness is checked through q (a NaN or an
        infinity in z_0 or r makes q non-finite); only then are they inspected, so that the
        error still names the one at fault.
        """
        N, p, Np = self.N, self._p, self._horizon
        if type(z0) is not np.ndarray or z0.dtype != np.float64 or z0.shape != (N,):
            z0 = np.asarray(z0, dtype=float).reshape(-1)
            if z0.shape != (N,):
                raise ShapeError(f"`z0` must have shape ({N},), found {z0.shape}")
        if (type(y_ref) is np.ndarray and y_ref.dtype == np.float64
                and y_ref.shape == (p, Np + 1)):
            ref = y_ref
        else:
            ref = reference_matrix(y_ref, p, Np)
        if p == 1:
            self._b_r[:] = ref[0]
        else:
            self._b_r_steps[...] = ref.T
        self._b_z[:] = z0
        qU = np.dot(self._DG, self._b_rz, out=self._qU)
        if not math.isfinite(np.dot(qU, qU)):     # NaN and inf propagate through both
            if not np.isfinite(z0).all():
                raise ValueError("`z0` contains NaN or infinite entries")
            reference_matrix(np.array(ref), p, Np)    # raises if r is not finite, naming y_ref
        return z0, ref, self._q

    def control_from(self, z0, y_ref) -> np.ndarray:
        """u_0 for a given initial lifted state z_0 (N,), e.g. the controller's own prediction.

        The direct path's step: q (:meth:`_linear_term`), the solve (:meth:`_solve_direct`)
        and the record of a successful solve (:meth:`_record`), on data laid out offline; a
        failed solve goes through the common failure policy
        (:func:`koopedu.mpc._common.settle`), as in
        :meth:`koopedu.mpc._linear.LinearMPC.control_from`.
        """
        if self.path != "direct":
            return super().control_from(z0, y_ref)
        t0 = time.perf_counter()
        z0, ref, qv = self._linear_term(z0, y_ref)
        t_qp = time.perf_counter()
        result = self._solve_direct(z0, qv)
        t_qp = time.perf_counter() - t_qp
        sol = self._record(result, t0)
        if sol is None:
            sol = self._settle(result, z0, ref, t0)
        sol.lift_time, sol.qp_time = 0.0, t_qp
        self.last = sol
        self._previous_u = sol.u
        return sol.u[:, 0].copy()

    def _record(self, result: SolverResult, t0: float) -> MPCSolution | None:
        """The :class:`MPCSolution` of a successful solve with a finite plan, else None.

        Uses z_0 and r from the buffer of the step's :meth:`_linear_term`. The same record
        as :func:`koopedu.mpc._common.settle` makes of a success: u clipped to
        [u_min, u_max] (solver round-off), y_pred = Ly z_0 + My U in one product, and the
        tracking cost (3.5); None sends anything else to ``settle``.
        """
        U = result.u
        if not result.ok or U is None or U.shape != (self.m, self._horizon):
            return None
        xU = np.ascontiguousarray(U.T, dtype=float).reshape(-1)     # time-major, a view
        if not math.isfinite(np.dot(xU, xU)):      # NaN and inf propagate (overflow: settle)
            return None
        if self._clip:
            np.maximum(xU, self._umin_t, out=xU)
            np.minimum(xU, self._umax_t, out=xU)
        self._b_U[:] = xU
        Yv = self._LM @ self._b_zU                          # y_0 ... y_Np, time-major
        Y = Yv.reshape(self._horizon + 1, self._p).T
        U = xU.reshape(self._horizon, self.m).T
        if self._cost_sq is not None:
            e = Yv - self._b_r
            e *= self._cost_sq
            su = xU * self._cost_sr
            cost = float(np.dot(e, e) + np.dot(su, su))
        else:
            cost = tracking_cost(Y, self._b_r_steps.T, U, self.Q, self.R, self.QN)
        return MPCSolution(u=U, y_pred=Y, status=result.status, ok=True,
                           solve_time=time.perf_counter() - t0, cost=cost,
                           slack=self._no_slack if result.slack is None else result.slack,
                           fallback=False, iterations=result.iterations, warm=result.warm)

    # ------------------------------------------------------------ direct path
    def _setup_direct(self) -> None:
        P, Ag, lb, ub = self._qp_data()
        q0 = self._q.copy()                    # q for z_0 = 0, r = 0
        lg0, ug0 = self._row_bounds(np.zeros(self.N))
        self._lb, self._ub = lb, ub
        if self.solver == "osqp":
            import osqp

            opts = dict(OSQP_DEFAULTS)
            opts.update(self.solver_options)
            Acon = sp.vstack([sp.identity(self.n_var, format="csc"), sp.csc_matrix(Ag)],
                             format="csc")
            self._osqp = osqp.OSQP()
            self._osqp.setup(sp.triu(sp.csc_matrix(P), format="csc"), q0, Acon,
                             np.clip(np.concatenate([lb, lg0]), -_INF, _INF),
                             np.clip(np.concatenate([ub, ug0]), -_INF, _INF), **opts)
        else:
            # Rows of Ag that are identically zero (outputs no input can move yet, e.g.
            # y_1 of a double integrator) are checked by hand: daqp 0.11 drops zero rows
            # at setup and then ignores bound updates of the rows after them.
            self._daqp_keep = np.any(Ag != 0, axis=1)
            self._daqp_keep_all = bool(np.all(self._daqp_keep))
            self._daqp_lb = np.clip(lb, -_INF, _INF)
            self._daqp_ub = np.clip(ub, -_INF, _INF)
            self._daqp = self._daqp_model(P, q0, Ag[self._daqp_keep], lb, ub)
            # Two smaller QPs in U alone that usually settle a step (see _solve): the
            # input box only, and (for soft bounds) the hard-bounded problem.
            nU = self.m * self.horizon
            self._daqp_box = (self._daqp_model(P[:nU, :nU], q0[:nU], np.zeros((0, nU)),
                                               lb[:nU], ub[:nU]) if Ag.shape[0] else None)
            self._daqp_hard = None
            if self.n_slack:
                self._hard_keep = np.any(self._Byc != 0, axis=1)
                self._daqp_hard = self._daqp_model(P[:nU, :nU], q0[:nU],
                                                   self._Byc[self._hard_keep], lb[:nU], ub[:nU])

    def _daqp_model(self, P, q0, Ag, lb, ub):
        """A DAQP model of min 0.5 x^T P x + q^T x, lb <= x <= ub, l <= Ag x <= u.

        It is set up with the general rows unbounded: their real bounds depend on z_0 and
        arrive with each update (a placeholder z_0 could look infeasible).
        """
        import daqp

        model = daqp.Model()
        n_g = Ag.shape[0]
        flag = model.setup(np.ascontiguousarray(P), q0, np.ascontiguousarray(Ag),
                           np.concatenate([np.clip(ub, -_INF, _INF), np.full(n_g, _INF)]),
                           np.concatenate([np.clip(lb, -_INF, _INF), np.full(n_g, -_INF)]),
                           np.zeros(P.shape[0] + n_g, dtype=np.int32))
        flag = flag[0] if isinstance(flag, tuple) else flag
        if flag < 0:
            raise ValueError(f"DAQP could not set up the QP (exit flag {flag}); is H "
                             "positive definite? Try R > 0 or solver='osqp'.")
        if self.solver_options:                 # keys checked in __init__ (DAQP ignores typos)
            model.settings = {**model.settings, **self.solver_options}
        return model

    _DAQP_STATUS = {1: "solved", 2: "solved (soft)", -1: "infeasible", -2: "cycling",
                    -3: "unbounded", -4: "iteration limit", -5: "nonconvex",
                    -6: "initial active set overdetermined"}

    def _solve(self, z0, ref) -> SolverResult:
        """One solve of the dense QP from z_0 and the reference (p, Np+1), for the common
        :meth:`LinearMPC.control_from`. Finiteness of the plan is checked by ``settle``."""
        if self.path == "cvxpy":
            return self._solve_cvxpy(z0, ref.T.reshape(-1))
        z0, ref, qv = self._linear_term(z0, ref)
        return self._solve_direct(z0, qv)

    def _solve_direct(self, z0, qv) -> SolverResult:
        """One solve of the precomputed QP with the linear term qv (:meth:`_linear_term`)."""
        if self.solver == "osqp":
            if self.n_con:
                lg, ug = self._row_bounds(z0)
                self._osqp.update(q=qv, l=np.clip(np.concatenate([self._lb, lg]), -_INF, _INF),
                                  u=np.clip(np.concatenate([self._ub, ug]), -_INF, _INF))
            else:                                   # only the input box: it never changes
                self._osqp.update(q=qv)
            res = self._osqp.solve(raise_error=False)   # failures are reported by status
            status = str(res.info.status)
            if status not in ("solved", "solved inaccurate") or res.x is None:
                return SolverResult(None, status, False, iterations=int(res.info.iter))
            return self._result(np.asarray(res.x, float), status, int(res.info.iter))
        if self._daqp_box is None:                  # only the input box: it never changes
            model = self._daqp
            model.update(f=qv)
        elif (screened := self._screen(z0, qv)) is not None:
            return screened
        elif self._daqp_hard is not None and (hard := self._hard_exact(z0, qv)) is not None:
            return hard
        else:
            model = self._daqp
            lg, ug = self._row_bounds(z0)
            keep = self._daqp_keep
            if not self._daqp_keep_all and (np.any(lg[~keep] > 1e-9)
                                            or np.any(ug[~keep] < -1e-9)):
                return SolverResult(None, "infeasible", False, iterations=0)  # 0 not in [l, u]
            lg, ug = lg[keep], ug[keep]
            model.update(f=qv, bupper=np.concatenate([self._daqp_ub, np.clip(ug, -_INF, _INF)]),
                         blower=np.concatenate([self._daqp_lb, np.clip(lg, -_INF, _INF)]))
        x, _, flag, info = model.solve()
        flag = int(flag)
        status = self._DAQP_STATUS.get(flag) or f"exit flag {flag}"
        if flag <= 0:
            return SolverResult(None, status, False, iterations=int(info.get("iterations", -1)))
        return self._result(x, status, int(info.get("iterations", -1)))

    def _screen(self, z0, qv) -> SolverResult | None:
        """Solve the QP with the input box alone; if its plan meets every output bound it
        is the solution of the whole problem (soft or hard), else return None.

        Exact, not a heuristic: the box-only optimum U* has the least cost J over a set
        that contains every feasible U, and the slack penalty is >= 0, so (U*, s = 0) is
        optimal whenever it is feasible. Most steps of a tracking run leave the output
        bounds inactive, and the box-only QP (m Np variables, no output rows, no slacks)
        is several times cheaper to solve than the full one.
        """
        nU = self.m * self.horizon
        self._daqp_box.update(f=qv[:nU])
        x, _, flag, info = self._daqp_box.solve()
        if flag <= 0:
            return None
        x = np.asarray(x, float)
        y = self._Ayc @ z0 + self._Byc @ x
        if not (np.all(y <= self._ymax_t) and np.all(y >= self._ymin_t)):
            return None
        return self._result(np.concatenate([x, np.zeros(self.n_slack)]),
                            self._DAQP_STATUS.get(int(flag), "solved"),
                            int(info.get("iterations", -1)))

    def _hard_exact(self, z0, qv) -> SolverResult | None:
        """Soft bounds: solve the hard-bounded QP in U alone; if it is feasible and every
        multiplier of its output rows is below ``soft_linear``, (U, s = 0) satisfies the
        KKT conditions of the soft problem (the multiplier of s_i >= 0 is
        soft_linear - lambda_i >= 0, and the l2 term has zero slope at s = 0), so it is
        the soft solution (the exact-penalty property); else return None."""
        nU = self.m * self.horizon
        free = self._Ayc @ z0
        lo, hi = self._ymin_t - free, self._ymax_t - free
        keep = self._hard_keep
        if not np.all(keep) and (np.any(lo[~keep] > 0) or np.any(hi[~keep] < 0)):
            return None                             # a row no input moves is violated
        self._daqp_hard.update(
            f=qv[:nU], bupper=np.concatenate([self._daqp_ub[:nU], np.clip(hi[keep], -_INF, _INF)]),
            blower=np.concatenate([self._daqp_lb[:nU], np.clip(lo[keep], -_INF, _INF)]))
        x, _, flag, info = self._daqp_hard.solve()
        if flag <= 0:
            return None
        lam = np.asarray(info["lam"], float)[nU:]
        if lam.size and np.max(np.abs(lam)) >= self.soft_linear:
            return None
        return self._result(np.concatenate([np.asarray(x, float), np.zeros(self.n_slack)]),
                            self._DAQP_STATUS.get(int(flag), "solved"),
                            int(info.get("iterations", -1)))

    def _result(self, x, status, iters) -> SolverResult:
        """Unstack x = [U; s] (time-major) into u (m, Np) and slack (n_con, Np): views of x."""
        nU, Np = self.m * self.horizon, self.horizon
        U = x[:nU].reshape(Np, self.m).T
        slack = x[nU:].reshape(Np, -1).T if self.n_slack else None
        return SolverResult(U, status, True, slack=slack, iterations=iters)

    # ------------------------------------------------------------ CVXPY path
    def _setup_cvxpy(self) -> None:
        import cvxpy as cp

        nU, Np, q = self.m * self.horizon, self.horizon, self.n_con
        U = cp.Variable(nU, name="U")
        # Parameters: the linear term h = G^T z_0 + D r of (2.42) and the free response
        # Ayc z_0 of the constrained outputs, both computed online from z_0 and r by one
        # matrix-vector product each. (Making z_0 and r the parameters gives the same
        # problem, but CVXPY then multiplies a dense parameter tensor at every solve,
        # several times slower.)
        h = cp.Parameter(nU, name="h")
        y_free = cp.Parameter(q * Np, name="y_free") if q else None
        cost = cp.quad_form(U, cp.psd_wrap(self.H)) + h @ U                   # (2.42)
        cons = []
        lo_idx = np.flatnonzero(np.isfinite(self._umin_t))
        hi_idx = np.flatnonzero(np.isfinite(self._umax_t))
        if lo_idx.size:
            cons.append(U[lo_idx] >= self._umin_t[lo_idx])
        if hi_idx.size:
            cons.append(U[hi_idx] <= self._umax_t[hi_idx])
        s = None
        if q:
            yc = self._Byc @ U + y_free
            if self.n_slack:                              # one slack per step and bound
                s = cp.Variable(q * Np, nonneg=True, name="s")
                cost = cost + self.soft_weight * cp.sum_squares(s) + self.soft_linear * cp.sum(s)
                margin = s
            else:
                margin = 0
            ymax_idx = np.flatnonzero(np.isfinite(self._ymax_t))
            ymin_idx = np.flatnonzero(np.isfinite(self._ymin_t))
            if ymax_idx.size:
                cons.append(yc[ymax_idx] <= self._ymax_t[ymax_idx] + (
                    margin[ymax_idx] if self.n_slack else 0))
            if ymin_idx.size:
                cons.append(yc[ymin_idx] >= self._ymin_t[ymin_idx] - (
                    margin[ymin_idx] if self.n_slack else 0))
        self._cp = dict(U=U, s=s, h=h, y_free=y_free, problem=cp.Problem(cp.Minimize(cost), cons))
        if not self._cp["problem"].is_dpp():  # pragma: no cover - guards a refactoring slip
            raise RuntimeError("the CVXPY problem is not DPP")
        opts = dict(CVXPY_OSQP_DEFAULTS) if self.solver == "OSQP" else {}
        opts.update(self.solver_options)
        self._cp_opts = opts

    def _solve_cvxpy(self, z0, r):
        import cvxpy as cp

        self._cp["h"].value = self._Gt @ z0 + self.D @ r
        if self._cp["y_free"] is not None:
            self._cp["y_free"].value = self._Ayc @ z0
        prob = self._cp["problem"]
        try:
            prob.solve(solver=self.solver, warm_start=True, **self._cp_opts)
        except cp.error.SolverError as exc:
            return SolverResult(None, f"solver error: {exc}", False)
        status = str(prob.status)
        U = self._cp["U"].value
        ok = status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and U is not None
        if not ok:
            return SolverResult(None, status, False)
        x = np.concatenate([U, self._cp["s"].value if self._cp["s"] is not None else []])
        return self._result(np.asarray(x, float), status,
                            getattr(prob.solver_stats, "num_iters", None))

    def __repr__(self):
        return (f"KoopmanMPC(N={self.N}, m={self.m}, horizon={self.horizon}, output={self.output}, "
                f"path={self.path!r}, solver={self.solver!r})")
