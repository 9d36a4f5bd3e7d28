"""Extended dynamic mode decomposition with control (thesis 2.6.1-2.6.2; Williams,
Kevrekidis and Rowley 2015; Korda and Mezic 2018): the least-squares fit of a
:class:`~koopedu.predictor.KoopmanPredictor`.

EDMD fits a linear predictor on the lifted state z = psi(x) (2.7):

    z+ = A z + B u,    x_hat = C z

from snapshots (2.30) by least squares (2.33). With W = [Z; U] (the lifted states and
inputs stacked, (N + m) x K) and the successors Z+ = psi(Y), the normal equations (2.37)-(2.38)

    G = (1/K) W W^T,    V = (1/K) Z+ W^T,    [A B] G = V

have matrices whose size does not depend on the number of samples K, so :func:`edmd`
accumulates G and V over blocks of columns and does not hold the whole lifted data
(except to fit C by (2.36) when the lift does not contain the state).
An optional ridge adds ``ridge * I`` to G (Tikhonov regularization). A ridge shrinks
the fitted operator toward 0, so it damps the spurious eigenvalues outside the unit
circle that unregularized EDMD can produce, pulling them inward; it does not remove
them by construction, which is why :func:`edmd` still checks the spectral radius.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from ._arguments import ShapeError, check_nonnegative, warn
from .data import Snapshots
from .lifting import Lift
from .predictor import KoopmanPredictor

if TYPE_CHECKING:
    from .bilinear import BilinearPredictor

__all__ = ["BLOCK_COLUMNS", "COND_LIMIT", "ConditioningWarning", "SpectralWarning",
           "normal_equations", "gram_condition", "edmd"]

COND_LIMIT = 1e13
"""The condition number of the scaled Gram matrix above which :func:`edmd` warns.

A relative rounding error of eps = 2.2e-16 in G can move the solution of
[A B] G = V by up to cond(G) eps relative: above 1e13 that is more than 2e-3, and the
directions of the near-null space (nearly dependent features, e.g. y_k and y_{k-1} of a
finely sampled delay state) are set by rounding rather than by the data. The course's
fits stay below 1e12; Korda and Mezic's DC motor (N = 103 on delay states) is near 1e15."""

BLOCK_COLUMNS = 4096
"""Columns lifted at a time by :func:`normal_equations` (100 features: 3.3 MB a block)."""


class SpectralWarning(UserWarning):
    """The fitted A has eigenvalues well outside the unit circle."""


class ConditioningWarning(UserWarning):
    """The Gram matrix of the fit is so ill-conditioned that rounding, not the data, sets
    part of [A B] (see :data:`COND_LIMIT`)."""


def gram_condition(G: np.ndarray) -> float:
    """The condition number of G with its diagonal scaled to 1, over the features that
    are not identically zero on the data: D^-1/2 G D^-1/2, D = diag(G).

    The scaling makes it independent of the features' units (Cholesky's rounding error is
    governed by it, van der Sluis 1969); a feature that is zero on every sample (an input
    never excited) is left out, because its coefficient is not set by rounding: the
    minimum-norm solution gives it 0."""
    d = np.diag(G).copy()
    live = d > 0
    if not live.any():
        return float("inf")
    s = 1.0 / np.sqrt(d[live])
    S = G[np.ix_(live, live)] * s[:, None] * s[None, :]
    return float(np.linalg.cond(S))


def _check_spectrum(A: np.ndarray, ridge: float, tol: float) -> None:
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    if rho > 1.0 + tol:
        warn(
            f"the fitted A has spectral radius {rho:.3g} (eigenvalues outside the unit circle, "
            f"ridge = {ridge:g}); free runs and the MPC prediction matrices may blow up. "
            "A small ridge (e.g. ridge=1e-8) damps these spurious eigenvalues (pulls them "
            "inward); check the spectral radius again after refitting.",
            SpectralWarning)


def _whole_trajectories(data: Snapshots) -> np.ndarray | None:
    """The states (n, n_traj, n_steps + 1) if ``data`` are whole trajectories, as
    :func:`koopedu.collect` builds them (within a trajectory, Y[:, j] = X[:, j + 1]),
    else None."""
    n_traj, n_steps = data.n_traj, data.n_steps
    if n_traj is None or n_steps is None or n_traj * n_steps != data.n_samples:
        return None
    Xt = data.X.reshape(data.n_states, n_traj, n_steps)
    Yt = data.Y.reshape(data.n_states, n_traj, n_steps)
    if not np.array_equal(Xt[:, :, 1:], Yt[:, :, :-1]):
        return None
    return data.trajectories()


def normal_equations(data: Snapshots, lift: Lift) -> tuple[np.ndarray, np.ndarray]:
    """The matrices of the normal equations (2.38), G = W W^T / K and V = Z+ W^T / K.

    W = [psi(X); U] and Z+ = psi(Y) are lifted about :data:`BLOCK_COLUMNS` columns at a
    time and their products summed, so memory is O(N^2 + N BLOCK_COLUMNS) whatever K is;
    the result equals the products of the full matrices up to rounding. When the snapshots are
    whole trajectories (as :func:`koopedu.collect` makes them), a successor is the next
    state of the same trajectory, so each state is lifted once, not twice.

    Parameters
    ----------
    data : Snapshots
        X, Y of shape (n, K) and U of shape (m, K), K >= 1.
    lift : Lift
        psi, n states to N lifted states.

    Returns
    -------
    G : array, shape (N + m, N + m)
    V : array, shape (N, N + m)
    """
    N, m, K = lift.n_lift, data.n_inputs, data.n_samples
    G = np.zeros((N + m, N + m))
    V = np.zeros((N, N + m))
    S = _whole_trajectories(data)
    if S is not None:                      # blocks of whole trajectories, states lifted once
        n, n_traj, T1 = S.shape
        per = max(1, BLOCK_COLUMNS // T1)
        Ut = data.U.reshape(m, n_traj, T1 - 1)
        W3 = np.empty((N + m, min(per, n_traj), T1 - 1))
        for k0 in range(0, n_traj, per):
            k1 = min(k0 + per, n_traj)
            Zs = lift(S[:, k0:k1].reshape(n, -1)).reshape(N, k1 - k0, T1)
            Wb = W3[:, :k1 - k0]
            Wb[:N] = Zs[:, :, :-1]         # z_j
            Wb[N:] = Ut[:, k0:k1]          # u_j
            Wb = Wb.reshape(N + m, -1)
            G += Wb @ Wb.T
            V += Zs[:, :, 1:].reshape(N, -1) @ Wb.T   # z_{j+1} w_j^T
    else:
        X, Y, U = data.X, data.Y, data.U
        W = np.empty((N + m, min(K, BLOCK_COLUMNS)))
        for start in range(0, K, BLOCK_COLUMNS):
            stop = min(start + BLOCK_COLUMNS, K)
            Wb = W[:, :stop - start]
            Wb[:N] = lift(X[:, start:stop])
            Wb[N:] = U[:, start:stop]
            G += Wb @ Wb.T
            V += lift(Y[:, start:stop]) @ Wb.T
    G /= K
    V /= K
    return G, V


def edmd(data: Snapshots, lift: Lift, ridge: float = 0.0, *, spectral_tol: float = 0.05,
         bilinear: bool = False) -> KoopmanPredictor | BilinearPredictor:
    """Fit a Koopman predictor by EDMD with control, via the normal equations (2.37)-(2.38).

    G and V come from :func:`normal_equations`; [A B] (G + ridge I) = V is solved by a
    Cholesky factorization, or, when G + ridge I is not numerically positive definite (a
    rank-deficient dictionary without a ridge), by the pseudoinverse, which gives the
    minimum-norm solution of (2.35). That solution depends on which tiny singular values
    the pseudoinverse cuts off, so without a ridge an ill-conditioned fit is not
    reproducible across machines; a ridge makes G + ridge I positive definite.

    Parameters
    ----------
    data : Snapshots
        X, Y of shape (n, K) and U of shape (m, K), K >= 1 samples.
    lift : Lift
        The dictionary psi, mapping n states to N lifted states.
    ridge : float
        Tikhonov term added to the normalized Gram matrix G = W W^T / K (>= 0).
    spectral_tol : float
        Warn (:class:`SpectralWarning`) if the spectral radius of A exceeds 1 + spectral_tol
        (a finite number >= 0).
    bilinear : bool
        Fit the bilinear model z+ = A z + B u + sum_j u_j H_j z instead and return a
        :class:`koopedu.bilinear.BilinearPredictor` (:func:`koopedu.bilinear.bilinear_edmd`:
        the same least squares and ridge on the regressors [z; u; u_1 z; ...; u_m z]).

    Returns
    -------
    KoopmanPredictor
        With C = [I 0] if the lift includes the state (Remark 2.1), otherwise C from the
        least-squares problem (2.36), C = X Z^+.

    Warns
    -----
    ConditioningWarning
        If the scaled Gram matrix G + ridge I has a condition number above
        :data:`COND_LIMIT` (1e13, :func:`gram_condition`): the fit is then not determined
        by the data (rounding sets part of it, and another machine may give another
        model). What to do: a ridge (e.g. ``ridge=1e-6``, which makes it well posed), fewer
        RBF centres, or more varied data (inputs that excite every direction). Korda and
        Mezic's DC motor fit (delay states, 103 features) warns: its data lie near
        y_k = y_{k-1}.
    SpectralWarning
        If the spectral radius of A exceeds 1 + spectral_tol. Like every koopedu warning
        it is attributed to the line that called :func:`edmd`.
    UserWarning
        If there are fewer samples K than unknowns N + m per row of [A B]: G is then
        singular and the fit is not unique.

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(2, 50)); U = rng.normal(size=(1, 50))
    >>> A = np.array([[0.9, 0.1], [0.0, 0.8]]); B = np.array([[0.0], [1.0]])
    >>> data = ke.Snapshots(X, A @ X + B @ U, U)
    >>> model = ke.edmd(data, ke.IdentityLift(2))
    >>> bool(np.allclose(model.A, A) and np.allclose(model.B, B))
    True
    """
    if not isinstance(bilinear, bool):
        raise TypeError(f"`bilinear` must be True or False, got {type(bilinear).__name__}")
    if bilinear:
        from .bilinear import bilinear_edmd

        return bilinear_edmd(data, lift, ridge, spectral_tol=spectral_tol)
    if not isinstance(data, Snapshots):
        raise ValueError(f"`data` must be Snapshots (see koopedu.collect), got {type(data).__name__}")
    if not isinstance(lift, Lift):
        raise ValueError(f"`lift` must be a koopedu Lift, got {type(lift).__name__}")
    if lift.n_states != data.n_states:
        raise ShapeError(f"`lift` acts on {lift.n_states} states but `data` has {data.n_states}")
    ridge = check_nonnegative(ridge, "ridge")
    spectral_tol = check_nonnegative(spectral_tol, "spectral_tol")   # nan would mute the check
    N, m, K = lift.n_lift, data.n_inputs, data.n_samples
    if K == 0:
        raise ValueError("`data` has 0 samples; EDMD needs at least one snapshot (x, y, u)")
    if K < N + m:
        warn(f"`data` has {K} samples, fewer than the N + m = {N} + {m} = {N + m} "
             "unknowns in each row of [A B]: the Gram matrix is singular and the fit "
             "is not unique; collect more samples, use a smaller lift or a ridge")
    G, V = normal_equations(data, lift)                     # (2.38)
    if not (np.all(np.isfinite(G)) and np.all(np.isfinite(V))):
        raise ValueError("the lift produced NaN or infinite values on `data`")
    Greg = G + ridge * np.eye(N + m)
    try:                                                    # [A B] Greg = V   (2.37)
        M = scipy.linalg.cho_solve(scipy.linalg.cho_factor(Greg, check_finite=False),
                                   V.T, check_finite=False).T
    except np.linalg.LinAlgError:                           # not positive definite
        M = V @ np.linalg.pinv(Greg)                        # minimum-norm solution (2.35)
    A, B = M[:, :N], M[:, N:]
    C = lift.state_matrix()
    if C is None:                          # (2.36): C = argmin ||X - C Z||
        C = np.linalg.lstsq(lift(data.X).T, data.X.T, rcond=None)[0].T
    cond = float(np.linalg.cond(Greg))
    scaled = gram_condition(Greg)
    info = {"ridge": ridge, "cond_G": cond, "cond_G_scaled": scaled, "n_samples": K}
    if K >= N + m and scaled > COND_LIMIT:         # (fewer samples: warned above)
        warn(f"the Gram matrix of the fit is ill-conditioned (cond = {scaled:.1e} with its "
             f"diagonal scaled to 1, above {COND_LIMIT:.0e}, ridge = {ridge:g}): rounding, "
             "not the data, sets part of [A B], so the fit is not determined and may differ "
             "on another machine. Use a ridge (e.g. ridge=1e-6), fewer centres or features, "
             "or more varied data (inputs and states that excite every direction).",
             ConditioningWarning)
    if getattr(data, "delay", None) is not None:
        info["delay"] = data.delay           # the delay-state layout, for the controller
    _check_spectrum(A, ridge, spectral_tol)
    return KoopmanPredictor(A, B, C, lift, dt=data.dt, info=info)
