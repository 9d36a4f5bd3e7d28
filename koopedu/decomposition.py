"""Exact dynamic mode decomposition by the thin SVD (Schmid 2010; Tu et al. 2014, Alg. 2).

From snapshot pairs Y[:, j] = F(X[:, j]) (states in rows, samples in columns), DMD finds
the eigenvalues and eigenvectors of the best-fit linear map A = Y X^+ without forming it:

    X ~ U_r S_r V_r^H                      (thin SVD, optional rank truncation r)
    A_tilde = U_r^H Y V_r S_r^-1           (r x r, A projected on the leading modes)
    A_tilde W = W Lambda                   (eigvals Lambda)
    Phi = Y V_r S_r^-1 W                   (exact DMD modes, Tu et al. 2014, Thm. 1)

Each column of Phi is an eigenvector of A_r = Y V_r S_r^-1 U_r^H (the rank-r fit) with
eigenvalue lambda_i; the prediction x_k = Phi Lambda^k b uses the amplitudes b, the
least-squares solution of Phi b = x_0 (Brunton and Kutz 2019, sec. 7.2).

Complex snapshots (a complex field, or states already in modal coordinates) go through the
same formulas: every transpose is the conjugate transpose (U^H, V = (V^H)^H) and the
pseudoinverse of X is V_r S_r^-1 U_r^H, so nothing is cast to real.

The rank r is the numerical rank, a given int, an energy fraction or Gavish and Donoho's
(2014) optimal hard threshold (:mod:`koopedu._rank`).

Noise on X biases exact DMD: least squares attributes the noise on X to the map, and the
eigenvalues shrink towards 0 (Dawson, Hemati, Williams and Rowley 2016). Two
de-biased variants work in the same POD coordinates, X_r = U_r^H X and Y_r = U_r^H Y (r, K):

- ``debias="fb"``, forward-backward DMD (Dawson et al. 2016, "Characterizing and
  correcting for the effect of sensor noise in the dynamic mode decomposition", Exp.
  Fluids 57:42): the forward map A_f = Y_r X_r^+ shrinks the spectrum, the
  backward map A_b = X_r Y_r^+ (an estimate of A^-1) shrinks it the other way, and
  A_tilde = (A_f A_b^-1)^(1/2) cancels the bias to first order in the noise. Each
  eigenvalue's square root takes the sign that lies nearer the forward estimate, so an
  eigenvalue with negative real part keeps its sign (the principal matrix root would not).
  Squaring merges opposite eigenvalues, lambda_i = -lambda_j (a pair +-i|lambda|, a
  quarter turn per step): there A_f A_b^-1 no longer tells their modes apart, use "tls";
- ``debias="tls"``, total-least-squares DMD (Hemati, Rowley, Deem and Cattafesta 2017,
  "De-biasing the dynamic mode decomposition for applied Koopman spectral analysis of
  noisy datasets", Theor. Comput. Fluid Dyn. 31:349-368): X_r and Y_r are both
  treated as noisy; with the r leading left singular vectors [U_11; U_21] (each r x r) of
  the stacked (2r, K) matrix [X_r; Y_r], A_tilde = U_21 U_11^-1 (Golub and Van Loan's
  total least squares).

Their modes are the projected modes U_r W (the de-biased A_tilde lives on the POD subspace).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._arguments import ShapeError, as_array, check_choice, check_int, check_positive, frozen
from ._rank import choose_rank

__all__ = ["DEBIAS_CHOICES", "DMDResult", "dmd"]

DEBIAS_CHOICES = (None, "fb", "tls")


def _snapshot_array(value, name: str, ndim) -> np.ndarray:
    """``value`` as a float array, or a complex one if it holds complex numbers."""
    dtype = complex if np.iscomplexobj(value) else float
    return as_array(value, name, ndim=ndim, dtype=dtype)


@dataclass(frozen=True)
class DMDResult:
    """The result of :func:`dmd`.

    Attributes
    ----------
    eigvals : array, shape (r,), complex
        DMD eigenvalues lambda_i (discrete time, one sample), sorted by decreasing modulus.
    modes : array, shape (n, r), complex
        DMD modes Phi (columns, unit 2-norm): the exact modes Y V_r S_r^-1 W of
        ``debias=None``, the projected modes U_r W of ``debias="fb"`` and ``"tls"``.
    rank : int
        r, the number of singular values kept.
    singular_values : array, shape (min(n, K),)
        All singular values of X (to choose a rank).
    complex_data : bool
        The snapshots were complex; :meth:`predict` then returns complex states.
    """

    eigvals: np.ndarray
    modes: np.ndarray
    rank: int
    singular_values: np.ndarray
    complex_data: bool = False

    def __post_init__(self):
        # Read-only copies: the caller's arrays stay theirs and predict() uses what was fitted.
        object.__setattr__(self, "eigvals", frozen(self.eigvals, "eigvals", ndim=1, dtype=complex))
        object.__setattr__(self, "modes", frozen(self.modes, "modes", ndim=2, dtype=complex))
        object.__setattr__(self, "singular_values",
                           frozen(self.singular_values, "singular_values", ndim=1))
        object.__setattr__(self, "rank", int(self.rank))
        object.__setattr__(self, "complex_data", bool(self.complex_data))

    def amplitudes(self, x0) -> np.ndarray:
        """b (r,), the least-squares solution of Phi b = x0 for a state x0 (n,), real or
        complex."""
        x0 = _snapshot_array(x0, "x0", 1)
        if x0.shape[0] != self.modes.shape[0]:
            raise ShapeError(f"`x0` must have {self.modes.shape[0]} entries, found {x0.shape}")
        return np.linalg.lstsq(self.modes, x0.astype(complex), rcond=None)[0]

    def continuous_eigvals(self, dt: float) -> np.ndarray:
        """omega_i = log(lambda_i) / dt (1/s), the eigenvalues of the generator of the flow
        sampled every ``dt`` seconds (principal branch of the logarithm)."""
        dt = check_positive(dt, "dt")
        return np.log(self.eigvals.astype(complex)) / dt

    def predict(self, x0, n_steps: int) -> np.ndarray:
        """x_k = Phi Lambda^k b, k = 0..n_steps, shape (n, n_steps + 1).

        Real (the real part) for real snapshots and a real x0, whose modes come in
        conjugate pairs; complex if the snapshots or x0 are complex.
        """
        n_steps = check_int(n_steps, "n_steps", minimum=0)
        b = self.amplitudes(x0)
        powers = self.eigvals[:, None] ** np.arange(n_steps + 1)[None, :]   # (r, T+1)
        X = self.modes @ (b[:, None] * powers)
        return X if self.complex_data or np.iscomplexobj(x0) else np.real(X)


def dmd(X, Y, *, rank: int | float | str | None = None, tol: float = 1e-10,
        debias: str | None = None) -> DMDResult:
    """Exact DMD of the snapshot pairs (X, Y) by the thin SVD (Tu et al. 2014, Alg. 2), or a
    de-biased variant for noisy snapshots.

    Parameters
    ----------
    X, Y : array, shape (n, K), real or complex
        States x_j and successors y_j = F(x_j) as columns.
    rank : None, int, float in (0, 1) or "optimal"
        How many singular values of X to keep: by default the numerical rank (every one
        above ``tol`` times the largest); an int r >= 1, the r leading ones; a float in
        (0, 1), the fewest that hold that fraction of sum s_i^2 (the energy); "optimal",
        Gavish and Donoho's (2014) hard threshold for noise of unknown level,
        omega(beta) * median(s) with beta = min(n, K) / max(n, K).
    tol : float
        Relative cut-off of the default rank, 0 <= tol < 1 (0 keeps every nonzero
        singular value; at 1 or above none would be kept).
    debias : None, "fb" or "tls"
        None: exact DMD. "fb": forward-backward DMD (Dawson et al. 2016). "tls":
        total-least-squares DMD (Hemati et al. 2017). Both remove the shrinking of the
        eigenvalues that noise on X causes (module docstring); "fb" needs the backward
        map X_r Y_r^+ invertible (no eigenvalue 0).

    Returns
    -------
    DMDResult

    Examples
    --------
    >>> import numpy as np, koopedu as ke
    >>> A = np.array([[0.9, 0.2], [0.0, 0.5]])
    >>> X = np.random.default_rng(0).normal(size=(2, 10))
    >>> np.round(ke.dmd(X, A @ X).eigvals.real, 12)
    array([0.9, 0.5])
    >>> np.round(ke.dmd(X, A @ X, debias="tls").eigvals.real, 12)
    array([0.9, 0.5])
    """
    X = _snapshot_array(X, "X", 2)
    Y = _snapshot_array(Y, "Y", 2)
    try:
        tol_value = float(tol)
    except (TypeError, ValueError):
        tol_value = np.nan
    if not 0.0 <= tol_value < 1.0:                     # also rejects nan and non-numbers
        raise ValueError(f"`tol` must be in [0, 1) (a cut-off relative to the largest "
                         f"singular value), got {tol!r}")
    tol = tol_value
    if not (debias is None or isinstance(debias, str)):
        raise ValueError(f"`debias` must be one of {DEBIAS_CHOICES}, got {debias!r}")
    check_choice(debias, "debias", DEBIAS_CHOICES)
    if Y.shape != X.shape:
        raise ShapeError(f"`Y` must have the shape of `X` {X.shape}, found {Y.shape}")
    if X.shape[1] < 1:
        raise ValueError("`X` has no columns; DMD needs at least one snapshot pair")
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    r = choose_rank(s, X.shape, rank, tol)
    Ur, sr, Vr = U[:, :r], s[:r], Vh[:r].conj().T
    YVS = Y @ Vr / sr                                   # Y V_r S_r^-1, (n, r)
    A_tilde = Ur.conj().T @ YVS                         # (r, r), the forward map A_f
    if debias is None:
        lam, W = np.linalg.eig(A_tilde)
    elif debias == "fb":
        lam, W = _forward_backward(A_tilde, Ur.conj().T @ X, Ur.conj().T @ Y)
    else:
        lam, W = np.linalg.eig(_total_least_squares(Ur.conj().T @ X, Ur.conj().T @ Y))
    order = np.argsort(-np.abs(lam), kind="stable")
    lam, W = lam[order], W[:, order]
    Phi = YVS @ W if debias is None else Ur @ W         # exact or projected modes
    norms = np.linalg.norm(Phi, axis=0)
    norms[norms == 0] = 1.0
    return DMDResult(eigvals=lam, modes=Phi / norms, rank=r, singular_values=s,
                     complex_data=bool(np.iscomplexobj(X) or np.iscomplexobj(Y)))


def _forward_backward(A_f: np.ndarray, Xr: np.ndarray, Yr: np.ndarray):
    """Eigenvalues and eigenvectors (r,), (r, r) of (A_f A_b^-1)^(1/2), A_b = Xr Yr^+
    (Dawson et al. 2016), in the POD coordinates Xr, Yr (r, K)."""
    A_b = Xr @ np.linalg.pinv(Yr)                       # backward map, ~ A^-1
    s_b = np.linalg.svd(A_b, compute_uv=False)
    if s_b[-1] <= 1e-12 * s_b[0]:
        raise ValueError("`debias`='fb' needs an invertible backward map X_r Y_r^+; this "
                         "one is singular (an eigenvalue near 0?): use debias='tls' or None")
    mu, W = np.linalg.eig(np.linalg.solve(A_b.T, A_f.T).T)   # A_f A_b^-1 = W mu W^-1
    forward = np.diag(np.linalg.solve(W, A_f @ W))          # A_f's eigenvalues, paired
    root = np.sqrt(mu.astype(complex))
    lam = np.where(np.abs(root - forward) <= np.abs(-root - forward), root, -root)
    return lam, W


def _total_least_squares(Xr: np.ndarray, Yr: np.ndarray) -> np.ndarray:
    """A_tilde = U_21 U_11^-1 (r, r), the total-least-squares fit of Yr ~ A Xr (Hemati et
    al. 2017; Golub and Van Loan, Matrix Computations, total least squares), from the r
    leading left singular vectors of [Xr; Yr] (2r, K): the columns [x; y] lie on their
    span, x = U_11 c and y = U_21 c."""
    r = Xr.shape[0]
    Q = np.linalg.svd(np.vstack([Xr, Yr]), full_matrices=False)[0][:, :r]
    U11, U21 = Q[:r], Q[r:]
    s11 = np.linalg.svd(U11, compute_uv=False)
    if s11[-1] <= 1e-12:
        raise ValueError("`debias`='tls' found no total-least-squares map: the leading "
                         "singular vectors of [X; Y] miss the X block (too few snapshots?)")
    return np.linalg.solve(U11.T, U21.T).T
