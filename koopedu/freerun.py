"""The free-run error of a predictor: lift each trajectory's first state once, iterate the
linear model under the recorded inputs, and compare with the true trajectories by the RMSE
(3.1) per state and the relative RMSE (3.2) per trajectory and over the whole set.

This is the score of unit 03's tables (thesis 3.3, Tables 3.2 and 3.3) and of the
cross-validation by trajectory (:func:`koopedu.crossval.cv_error`): a free run from the
initial state alone, never corrected by the measured states (Korda and Mezic 2018).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arguments import ShapeError, as_array, frozen
from .bilinear import BilinearPredictor
from .metrics import rmse, rrmse
from .predictor import KoopmanPredictor

__all__ = ["FreeRunErrors", "free_run_errors"]


@dataclass(frozen=True)
class FreeRunErrors:
    """Errors of a free run of a predictor against true trajectories.

    Attributes
    ----------
    rmse : array, shape (n, K)
        RMSE (3.1) of each state over time, per trajectory (inf if the run diverged), in
        the states' units.
    rrmse : array, shape (K,)
        rRMSE (3.2) over all states and times, in percent, per trajectory (inf if diverged).
    X_true, X_pred : array, shape (n, K, T+1)
        The true and predicted trajectories.
    """

    rmse: np.ndarray
    rrmse: np.ndarray
    X_true: np.ndarray
    X_pred: np.ndarray

    def __post_init__(self):
        # Read-only copies (inf marks a diverged run, so no finiteness check).
        for name in ("rmse", "rrmse", "X_true", "X_pred"):
            object.__setattr__(self, name, frozen(getattr(self, name), name, finite=False))

    @property
    def mean_rmse(self) -> np.ndarray:
        """Average RMSE per state over the K trajectories, shape (n,) (Table 3.2)."""
        return self.rmse.mean(axis=1)

    @property
    def mean_rrmse(self) -> float:
        """Average rRMSE over the K trajectories, percent (Table 3.3)."""
        return float(self.rrmse.mean())

    @property
    def n_diverged(self) -> int:
        """Trajectories whose prediction left the floating-point range."""
        return int(np.sum(~np.isfinite(self.rrmse)))

    @property
    def relative_error(self) -> float:
        """||X_pred - X_true||_F / ||X_true||_F over all states, times and trajectories
        (dimensionless: the rRMSE (3.2) of the whole set over 100); inf if any trajectory
        diverged. The score of :func:`koopedu.crossval.cv_error`."""
        if self.n_diverged:
            return float("inf")
        with np.errstate(over="ignore"):
            value = rrmse(self.X_pred, self.X_true) / 100.0
        return float(value) if np.isfinite(value) else float("inf")


def free_run_errors(model: KoopmanPredictor, X_true, Us=None) -> FreeRunErrors:
    """Free-run a predictor from the first state of each true trajectory under its inputs,
    and measure the RMSE (3.1) per state and the rRMSE (3.2) per trajectory with
    :func:`koopedu.rmse` and :func:`koopedu.rrmse`.

    Parameters
    ----------
    model : KoopmanPredictor or BilinearPredictor
        Lifts x_0 once, then iterates z+ = A z + B u (+ sum_j u_j H_j z for a bilinear
        model; no state feedback).
    X_true : array, shape (n, K, T+1)
        The true (measured or simulated) trajectories, e.g. ``system.simulate(x0s, Us, dt)``;
        the free runs start at ``X_true[:, :, 0]``.
    Us : array, shape (m, K, T), optional
        The inputs of each trajectory; omit it for a model without inputs (m = 0).

    Returns
    -------
    FreeRunErrors
        A trajectory whose prediction left the floating-point range gets inf errors.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> X = np.random.default_rng(0).normal(size=(2, 20))
    >>> A = np.array([[0.9, 0.1], [0.0, 0.8]])
    >>> model = ke.edmd(ke.Snapshots(X, A @ X, np.zeros((0, 20))), ke.IdentityLift(2))
    >>> S = np.stack([np.linalg.matrix_power(A, k) @ X[:, :3] for k in range(6)], axis=2)
    >>> bool(ke.free_run_errors(model, S).relative_error < 1e-12)
    True
    """
    if not isinstance(model, (KoopmanPredictor, BilinearPredictor)):
        raise ValueError(f"`model` must be a KoopmanPredictor or a BilinearPredictor, got "
                         f"{type(model).__name__}")
    X_true = as_array(X_true, "X_true", ndim=3)
    n, K, T1 = X_true.shape
    if n != model.n_states:
        raise ShapeError(f"`X_true` must have {model.n_states} states (rows) as the model, "
                         f"found shape {X_true.shape}")
    if T1 < 2:
        raise ShapeError(f"`X_true` must hold at least 2 samples per trajectory, found {X_true.shape}")
    if Us is None:
        if model.n_inputs:
            raise ValueError(f"`Us` is needed: the model has {model.n_inputs} input(s)")
        Us = np.zeros((0, K, T1 - 1))
    Us = as_array(Us, "Us", ndim=3)
    if Us.shape != (model.n_inputs, K, T1 - 1):
        raise ShapeError(f"`Us` must have shape ({model.n_inputs}, {K}, {T1 - 1}) for `X_true` "
                         f"of shape {X_true.shape}, found {Us.shape}")
    with np.errstate(over="ignore", invalid="ignore"):
        X_pred = model.simulate(X_true[:, :, 0], Us)
    rmse_k = np.full((n, K), np.inf)
    rrmse_k = np.full(K, np.inf)
    for j in range(K):
        if np.all(np.isfinite(X_pred[:, j])):                   # else it diverged: inf
            with np.errstate(over="ignore"):
                rmse_k[:, j] = rmse(X_pred[:, j], X_true[:, j], per_state=True)   # (3.1)
                rrmse_k[j] = rrmse(X_pred[:, j], X_true[:, j])                   # (3.2)
    rmse_k = np.where(np.isfinite(rmse_k), rmse_k, np.inf)
    rrmse_k = np.where(np.isfinite(rrmse_k), rrmse_k, np.inf)
    return FreeRunErrors(rmse_k, rrmse_k, X_true, X_pred)
