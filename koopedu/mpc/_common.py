"""Pieces shared by every MPC in koopedu: the solve record, the failure exception, and
the argument checks for weights, bounds and references.

Every controller has the same small interface, which is what :func:`koopedu.closed_loop`
uses (Algorithm 1 and the thesis's open-loop and re-initialized modes, 3.5-3.6):

    s  = controller.initial_state(x)        # internal state from a measured plant state
    u0 = controller.control_from(s, y_ref)  # solve the MPC problem from internal state s
    s  = controller.predict_state(s, u0)    # propagate the internal state one step
    y  = controller.output_of(s)            # the tracked outputs the controller believes in

and ``controller.control(x, y_ref)`` is ``control_from(initial_state(x), y_ref)``.
For Koopman MPC the internal state is the lifted state z = psi(x); for nonlinear MPC it
is the predicted plant state.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validation import (
    ShapeError,
    as_array,
    check_choice,
    check_nonnegative,
    check_positive,
    check_psd,
)

__all__ = ["MPCSolution", "MPCFailure"]

ON_FAILURE = ("raise", "fallback")


@dataclass
class MPCSolution:
    """The record of one MPC solve.

    Attributes
    ----------
    u : array, shape (m, Np)
        The optimal input sequence u_0 ... u_{Np-1}. If the solve failed: the fallback
        sequence with ``on_failure="fallback"``, NaN with ``on_failure="raise"``.
    y_pred : array, shape (p, Np+1)
        The predicted tracked outputs y_0 ... y_Np under ``u``.
    status : str
        The solver's own status (e.g. ``"solved"``, ``"optimal"``, ``"infeasible"``,
        ``"Solve_Succeeded"``).
    ok : bool
        Whether the solver reported success.
    solve_time : float
        Wall-clock time of :meth:`control_from`, seconds (building the linear term, the
        solver call and unpacking; not the lift).
    cost : float
        The tracking cost (3.5) of ``u`` along the prediction (slack penalty excluded).
    slack : array, shape (n_slack,)
        Output-constraint violations used by soft constraints (zeros if none).
    fallback : bool
        True if ``u`` is the fallback sequence (the solve failed).
    iterations : int or None
        Solver iterations, if the solver reports them.
    """

    u: np.ndarray
    y_pred: np.ndarray
    status: str
    ok: bool
    solve_time: float
    cost: float = float("nan")
    slack: np.ndarray = field(default_factory=lambda: np.zeros(0))
    fallback: bool = False
    iterations: int | None = None

    @property
    def u0(self) -> np.ndarray:
        """The first input u_0, shape (m,): what the receding-horizon loop applies."""
        return self.u[:, 0].copy()


class MPCFailure(RuntimeError):
    """An MPC solve failed (infeasible, iteration limit, solver error).

    Attributes
    ----------
    solution : MPCSolution
        The record of the failed solve (its ``status`` says why).
    """

    def __init__(self, message: str, solution: MPCSolution):
        super().__init__(message)
        self.solution = solution


def weight_matrix(W, size: int, name: str) -> np.ndarray:
    """A weight as a (size, size) PSD matrix: a scalar (times I), a diagonal (size,), or a matrix."""
    W = as_array(W, name, ndim=(0, 1, 2))
    if W.ndim == 0:
        W = float(W) * np.eye(size)
    elif W.ndim == 1:
        if W.shape != (size,):
            raise ShapeError(f"`{name}` must be a scalar, shape ({size},) or ({size}, {size}), "
                             f"found {W.shape}")
        W = np.diag(W)
    elif W.shape != (size, size):
        raise ShapeError(f"`{name}` must be a scalar, shape ({size},) or ({size}, {size}), "
                         f"found {W.shape}")
    check_psd(W, name)
    return 0.5 * (W + W.T)


def bound_vector(b, size: int, name: str, default: float) -> np.ndarray:
    """A bound as a (size,) vector: None -> ``default`` (+-inf), scalars broadcast; NaN rejected."""
    if b is None:
        return np.full(size, default)
    b = as_array(b, name, ndim=(0, 1), finite=False)
    if np.any(np.isnan(b)):
        raise ValueError(f"`{name}` contains NaN")
    if b.ndim == 0:
        return np.full(size, float(b))
    if b.shape != (size,):
        raise ShapeError(f"`{name}` must be a scalar or have shape ({size},), found {b.shape}")
    return b.copy()


def check_lower_upper(lo: np.ndarray, hi: np.ndarray, name_lo: str, name_hi: str) -> None:
    if np.any(lo > hi):
        i = int(np.argmax(lo > hi))
        raise ValueError(f"`{name_lo}` must be <= `{name_hi}`, got {lo[i]:g} > {hi[i]:g} "
                         f"(entry {i})")


def row_indices(rows, n_rows: int, name: str) -> list[int]:
    """Validate a selection of rows (int or sequence of ints) of a matrix with n_rows rows."""
    if rows is None:
        return list(range(n_rows))
    idx = [rows] if np.isscalar(rows) else list(rows)
    if len(idx) == 0:
        raise ValueError(f"`{name}` must select at least one row")
    out = []
    for i in idx:
        if isinstance(i, bool) or not float(i).is_integer() or not 0 <= int(i) < n_rows:
            raise ValueError(f"`{name}` entries must be integers in [0, {n_rows}), got {i!r}")
        out.append(int(i))
    if len(set(out)) != len(out):
        raise ValueError(f"`{name}` has repeated rows: {out}")
    return out


def reference_matrix(y_ref, p: int, horizon: int) -> np.ndarray:
    """The reference window as a (p, Np+1) matrix (one column per prediction step).

    Accepts shape (p,) (constant), (p, 1), (p, Np+1), or for p = 1 also a 1-D array of
    length Np+1 or a scalar.
    """
    Np = horizon
    ref = as_array(y_ref, "y_ref", ndim=(0, 1, 2))
    want = f"({p},) or ({p}, {Np + 1})"
    if ref.ndim == 0:
        if p != 1:
            raise ShapeError(f"`y_ref` must have shape {want}, found a scalar")
        ref = ref.reshape(1, 1)
    elif ref.ndim == 1:
        if ref.shape == (p,):
            ref = ref[:, None]
        elif p == 1 and ref.shape == (Np + 1,):
            ref = ref[None, :]
        else:
            raise ShapeError(f"`y_ref` must have shape {want}, found {ref.shape}")
    if ref.shape[0] != p or ref.shape[1] not in (1, Np + 1):
        raise ShapeError(f"`y_ref` must have shape {want}, found {ref.shape}")
    if ref.shape[1] == 1:
        ref = np.repeat(ref, Np + 1, axis=1)
    return ref


def set_tracking_problem(ctrl, n_rows: int, m: int, *, output, Q, R, QN, u_min, u_max,
                         y_min, y_max, constrained, soft, soft_weight, soft_linear) -> None:
    """Validate and store the tracking problem (3.5) that every MPC here shares.

    Sets on ``ctrl``: ``output`` and ``p`` (tracked rows of the state or of C, of
    ``n_rows``), the weights ``Q``, ``R``, ``QN`` (``QN`` defaults to ``Q``), the input box
    ``u_min``, ``u_max`` (shape (m,)), the bounded rows ``constrained`` (default: the
    tracked ones) with ``n_con``, ``y_min``, ``y_max``, ``has_output_bounds``, and the
    soft-constraint settings ``soft``, ``soft_weight``, ``soft_linear``, ``n_slack``.
    """
    ctrl.output = row_indices(output, n_rows, "output")
    ctrl.p = len(ctrl.output)
    ctrl.Q = weight_matrix(Q, ctrl.p, "Q")
    ctrl.R = weight_matrix(R, m, "R")
    ctrl.QN = ctrl.Q.copy() if QN is None else weight_matrix(QN, ctrl.p, "QN")
    ctrl.u_min = bound_vector(u_min, m, "u_min", -np.inf)
    ctrl.u_max = bound_vector(u_max, m, "u_max", np.inf)
    check_lower_upper(ctrl.u_min, ctrl.u_max, "u_min", "u_max")
    ctrl.has_output_bounds = y_min is not None or y_max is not None
    if ctrl.has_output_bounds:
        ctrl.constrained = row_indices(ctrl.output if constrained is None else constrained,
                                       n_rows, "constrained")
    else:
        if constrained is not None:
            raise ValueError("`constrained` given without `y_min` or `y_max`")
        ctrl.constrained = []
    ctrl.n_con = len(ctrl.constrained)
    ctrl.y_min = bound_vector(y_min, ctrl.n_con, "y_min", -np.inf)
    ctrl.y_max = bound_vector(y_max, ctrl.n_con, "y_max", np.inf)
    check_lower_upper(ctrl.y_min, ctrl.y_max, "y_min", "y_max")
    ctrl.soft = bool(soft)
    ctrl.soft_weight = check_positive(soft_weight, "soft_weight")
    ctrl.soft_linear = check_nonnegative(soft_linear, "soft_linear")   # NaN/inf rejected
    ctrl.n_slack = ctrl.n_con if (ctrl.soft and ctrl.has_output_bounds) else 0


def check_on_failure(on_failure: str) -> str:
    return check_choice(on_failure, "on_failure", ON_FAILURE)


def fallback_sequence(previous: np.ndarray | None, m: int, Np: int, u_min: np.ndarray,
                      u_max: np.ndarray) -> np.ndarray:
    """The input sequence used when a solve fails: the previous plan shifted by one step
    (its last input repeated), or zeros if there is none; clipped to the input bounds."""
    if previous is None:
        U = np.zeros((m, Np))
    else:
        U = np.hstack([previous[:, 1:], previous[:, -1:]])
    return np.clip(U, u_min[:, None], u_max[:, None])


def tracking_cost(Y: np.ndarray, Rf: np.ndarray, U: np.ndarray, Q: np.ndarray, R: np.ndarray,
                  QN: np.ndarray) -> float:
    """The cost (3.5) of outputs Y (p, Np+1) against reference Rf (p, Np+1) and inputs U (m, Np)."""
    E = Y - Rf
    stage = np.einsum("ik,ij,jk->", E[:, :-1], Q, E[:, :-1]) + np.einsum("ik,ij,jk->", U, R, U)
    return float(stage + E[:, -1] @ QN @ E[:, -1])
