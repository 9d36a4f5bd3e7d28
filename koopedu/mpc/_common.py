"""Pieces shared by every MPC in koopedu: the solve record, the failure exception, the
one function that turns a raw solver result into that record (:func:`settle`), the
reference and state checks, and the read-only horizon. The controller protocol these
serve is documented once, in :mod:`koopedu.mpc.protocol`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._arguments import ShapeError, as_array, check_choice

__all__ = ["MPCSolution", "MPCFailure", "SolverResult", "settle"]

ON_FAILURE = ("raise", "fallback")


@dataclass
class MPCSolution:
    """The record of one MPC solve.

    Attributes
    ----------
    u : array, shape (m, Np)
        The optimal input sequence u_0 ... u_{Np-1} (columns are time). If the solve
        failed: the fallback sequence with ``on_failure="fallback"``, NaN with
        ``on_failure="raise"``. Always finite when ``ok`` is True.
    y_pred : array, shape (p, Np+1)
        The predicted tracked outputs y_0 ... y_Np under ``u``.
    status : str
        The solver's own status (e.g. ``"solved"``, ``"optimal"``, ``"infeasible"``,
        ``"Solve_Succeeded"``).
    ok : bool
        Whether the solve succeeded: the solver reported success and ``u`` is finite.
    solve_time : float
        Wall-clock time of :meth:`control_from`, seconds (building the linear term, the
        solver call and unpacking; not the lift). The controller's time per step is
        ``lift_time + solve_time``.
    lift_time : float
        Time of the lift z_0 = psi(x) in :meth:`control`, s (0 for a solve from a given
        state, :meth:`control_from`; NaN where a controller does not measure it).
    qp_time : float
        Time of the solver call alone (the QP, or the NLP for nonlinear MPC), s; NaN
        where a controller does not measure it.
    cost : float
        The tracking cost (3.5) of ``u`` along the prediction (slack penalty excluded).
    slack : array, shape (n_con, Np)
        Output-bound violations s_{i,j} of the soft constraints, one column per step
        i = 1..Np (shape (0, Np) without soft bounds; NaN if the solve failed).
    fallback : bool
        True if ``u`` is the fallback sequence (the solve failed).
    iterations : int or None
        Solver iterations, if the solver reports them.
    warm : bool or None
        True if the solver started from the previous solution with its warm-start
        settings, False for a cold start (first solve, after a failure or a reset);
        None where the solver makes no such distinction.
    """

    u: np.ndarray
    y_pred: np.ndarray
    status: str
    ok: bool
    solve_time: float
    cost: float = float("nan")
    slack: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    fallback: bool = False
    iterations: int | None = None
    warm: bool | None = None
    lift_time: float = float("nan")
    qp_time: float = float("nan")

    @property
    def u0(self) -> np.ndarray:
        """The first input u_0, shape (m,): what the receding-horizon loop applies."""
        return self.u[:, 0].copy()


class MPCFailure(RuntimeError):
    """An MPC solve failed (infeasible, iteration limit, solver error, non-finite input).

    Attributes
    ----------
    solution : MPCSolution
        The record of the failed solve (its ``status`` says why).
    """

    def __init__(self, message: str, solution: MPCSolution):
        super().__init__(message)
        self.solution = solution


@dataclass
class SolverResult:
    """What a controller's solver call produced, before any policy is applied.

    Attributes
    ----------
    u : array, shape (m, Np), or None
        The solver's input sequence (None if it returned none).
    status : str
        The solver's status string.
    ok : bool
        Whether the solver itself reported success.
    slack : array, shape (n_con, Np), optional
        The slacks of the soft output bounds (None: none).
    iterations : int or None
    warm : bool or None
        Whether warm-start settings were used (see :class:`MPCSolution`).
    """

    u: np.ndarray | None
    status: str
    ok: bool
    slack: np.ndarray | None = None
    iterations: int | None = None
    warm: bool | None = None


def check_on_failure(on_failure: str) -> str:
    return check_choice(on_failure, "on_failure", ON_FAILURE)


def settle(result: SolverResult, *, horizon: int, u_min, u_max, on_failure: str,
           previous: np.ndarray | None, predict: Callable[[np.ndarray], np.ndarray],
           cost: Callable[[np.ndarray, np.ndarray], float] | None = None,
           n_slack_rows: int = 0, started: float | None = None,
           who: str = "MPC") -> MPCSolution:
    """The one place where a raw solver result becomes an :class:`MPCSolution`, and where
    the failure policy is applied; no controller returns a non-finite input as a success.

    A result counts as a success only if the solver said so *and* its ``u`` has shape
    (m, Np) and is finite (a non-finite "solved" plan is a failure whose status says
    so). A success is clipped to [u_min, u_max] (solver round-off) and returned. A
    failure with ``on_failure="fallback"`` returns the shifted previous plan
    (:func:`fallback_sequence`) with ``ok=False, fallback=True``; with ``"raise"`` it
    raises :class:`MPCFailure` carrying a record whose ``u`` is NaN.

    Parameters
    ----------
    result : SolverResult
    horizon : int
        Np, the number of input columns.
    u_min, u_max : arrays, shape (m,)
        The input box (entries may be -inf / +inf).
    on_failure : {"raise", "fallback"}
    previous : array, shape (m, Np), or None
        The plan applied at the previous step (what the fallback shifts).
    predict : callable
        ``predict(U)`` -> predicted outputs, shape (p, Np+1), for a finite U (m, Np).
    cost : callable, optional
        ``cost(Y, U)`` -> the tracking cost (3.5); NaN if omitted.
    n_slack_rows : int
        n_con, the rows of the slack record (NaN-filled on failure).
    started : float, optional
        ``time.perf_counter()`` at the start of the step, for ``solve_time``.
    who : str
        The controller's name, for the failure message.

    Returns
    -------
    MPCSolution

    Raises
    ------
    MPCFailure
        If the solve failed and ``on_failure="raise"``.
    ValueError
        If ``result.u`` has the wrong shape (a bug in the calling controller).

    Examples
    --------
    >>> import numpy as np
    >>> res = SolverResult(u=np.array([[np.inf, 0.0]]), status="solved", ok=True)
    >>> sol = settle(res, horizon=2, u_min=np.array([-1.0]), u_max=np.array([1.0]),
    ...              on_failure="fallback", previous=np.array([[0.5, 0.25]]),
    ...              predict=lambda U: np.zeros((1, 3)))
    >>> sol.ok, sol.fallback, sol.u.tolist()
    (False, True, [[0.25, 0.25]])
    """
    if on_failure not in ON_FAILURE:
        check_on_failure(on_failure)             # raises, naming the valid choices
    u_min = np.asarray(u_min, float)
    u_max = np.asarray(u_max, float)
    m, Np = u_min.shape[0], int(horizon)
    status, ok = str(result.status), bool(result.ok)
    U = None
    if result.u is not None:
        U = np.asarray(result.u, dtype=float)
        if U.shape != (m, Np):
            raise ShapeError(f"`result.u` must have shape ({m}, {Np}), found {U.shape}")
    if ok and (U is None or not np.isfinite(U).all()):
        ok = False
        status = f"{status} (non-finite input: treated as a failure)"
    if ok:
        U = np.minimum(np.maximum(U, u_min[:, None]), u_max[:, None])   # solver round-off
        slack = (np.zeros((n_slack_rows, Np)) if result.slack is None
                 else np.asarray(result.slack, float).reshape(n_slack_rows, Np))
    else:
        slack = np.full((n_slack_rows, Np), np.nan)
        if on_failure == "fallback":
            U = fallback_sequence(previous, m, Np, u_min, u_max)
        else:                                    # no input at all: never a silent garbage u
            U = np.full((m, Np), np.nan)
    if ok or np.isfinite(U).all():
        Y = np.asarray(predict(U), float)
    else:
        Y = np.full_like(np.asarray(predict(np.zeros((m, Np))), float), np.nan)
    sol = MPCSolution(u=U, y_pred=Y, status=status, ok=ok,
                      solve_time=0.0 if started is None else time.perf_counter() - started,
                      cost=float("nan") if cost is None else float(cost(Y, U)), slack=slack,
                      fallback=not ok and on_failure == "fallback",
                      iterations=result.iterations, warm=result.warm)
    if not ok and on_failure == "raise":
        raise MPCFailure(f"{who}: the solve failed with status {status!r}; pass "
                         "on_failure='fallback' to apply the shifted previous plan instead",
                         sol)
    return sol


def read_only_horizon(why: str, remedy: str = "build a new controller with "
                                                 "horizon={value!r}") -> property:
    """The ``horizon`` property of a controller that manages its Np itself: reading gives
    ``self._horizon``; assigning raises an AttributeError saying ``why`` it is fixed and
    the ``remedy`` (``{Np}`` and ``{value}`` are filled in)."""

    def refuse(self, value) -> None:
        raise AttributeError(f"`horizon` of a {type(self).__name__} is read-only: "
                             + why.format(Np=self._horizon) + "; "
                             + remedy.format(value=value))

    return property(lambda self: self._horizon, refuse,
                    doc="Np, the prediction horizon in periods (read-only).")


#: ``horizon`` of the MPCs whose problem is built for one Np (a class attribute
#: ``horizon = fixed_horizon``; the constructor sets ``self._horizon``).
fixed_horizon = read_only_horizon("its prediction matrices and solver are built for "
                                  "Np = {Np} when it is constructed")


def state_vector(x, n: int, name: str = "x") -> np.ndarray:
    """A measured plant state as a finite vector of shape (n,); the error names ``name``
    and the expected shape."""
    arr = as_array(x, name, ndim=None)
    if arr.shape != (n,):
        raise ShapeError(f"`{name}` must be a plant state of shape ({n},), found {arr.shape}")
    return arr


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
    Es = E[:, :-1]
    stage = (Es * (Q @ Es)).sum() + (U * (R @ U)).sum()    # sum_i e_i^T Q e_i + u_i^T R u_i
    return float(stage + E[:, -1] @ QN @ E[:, -1])
