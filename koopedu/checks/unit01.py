"""Checks for unit 01 (the Koopman operator): the slow-manifold Koopman matrix, EDMD
without inputs, and a Koopman eigenfunction. See :mod:`koopedu.checks._core`.
"""

from __future__ import annotations

import numpy as np

from ..systems import SlowManifold
from ._core import CheckReport, run_check

__all__ = ["slow_manifold_koopman", "edmd_autonomous", "slow_manifold_eigenfunction"]


def _psi(X):
    """The invariant dictionary [x1, x2, x1^2] of the slow manifold, X (2, K) -> (3, K)."""
    return np.vstack([X[0], X[1], X[0] ** 2])


def slow_manifold_koopman(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(lam, mu) -> K``, the 3x3 matrix with psi(f(x)) = K psi(x) for
    psi = [x1, x2, x1^2] (the action (2.4) of the Koopman operator on the span of psi).

    Compared with :meth:`koopedu.SlowManifold.koopman_matrix` for random (lam, mu)
    (to 1e-12), and tested on the map itself: psi(f(x)) = K psi(x) at random x.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        lam, mu = rng.uniform(0.3, 0.95), rng.uniform(-0.9, 0.9)
        Kf = np.asarray(fn(lam, mu), dtype=float)
        case("shape", Kf.shape == (3, 3), f"returned shape {Kf.shape}, expected (3, 3)",
             "one row per observable x1, x2, x1^2", stop=True)
        sm = SlowManifold(lam, mu)
        X = rng.uniform(-2, 2, size=(2, 20))
        res = float(np.max(np.abs(_psi(sm.step(X, None)) - Kf @ _psi(X))))
        case("psi(f(x)) = K psi(x)", res <= 1e-12,
             f"max residual {res:.2e} <= 1e-12 at 20 random states (lam={lam:.3f}, mu={mu:.3f})",
             "write x1+, x2+ and (x1+)^2 in terms of x1, x2, x1^2; row i holds the "
             "coefficients of observable i at the next step")
        err = float(np.max(np.abs(Kf - sm.koopman_matrix())))
        case("matches SlowManifold.koopman_matrix", err <= 1e-12, f"max error {err:.2e} <= 1e-12",
             "rows are 'next value of' (K acts on the column psi(x)); did you transpose it?")
        lam2, mu2 = rng.uniform(0.3, 0.95), rng.uniform(-0.9, 0.9)
        err2 = float(np.max(np.abs(np.asarray(fn(lam2, mu2), dtype=float)
                                   - SlowManifold(lam2, mu2).koopman_matrix())))
        case("other parameters", err2 <= 1e-12, f"lam={lam2:.3f}, mu={mu2:.3f}: max error {err2:.2e}",
             "use the arguments lam and mu, no fixed numbers")

    return run_check("slow_manifold_koopman", body, verbose=verbose)


def edmd_autonomous(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(X_lift, Y_lift) -> A``, the least-squares A minimizing
    ||Y_lift - A X_lift||_F ((2.31) without inputs; A = Y_lift X_lift^+ (2.35)).

    Properties: recovers a random linear map exactly from noise-free data (to 1e-9,
    relative), matches the pseudoinverse solution on noisy over-determined data (to 1e-8),
    and recovers the slow manifold's Koopman matrix from lifted trajectories.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        N, K = 5, 200
        A_true = rng.normal(size=(N, N)) / np.sqrt(N)
        X = rng.normal(size=(N, K))
        A = np.asarray(fn(X, A_true @ X), dtype=float)
        case("shape", A.shape == (N, N), f"X_lift (5, 200) gave A of shape {A.shape}, expected (5, 5)",
             "A maps lifted states to lifted states: N x N", stop=True)
        err = float(np.max(np.abs(A - A_true)) / np.max(np.abs(A_true)))
        case("recovers a random linear map", err <= 1e-9, f"max relative error {err:.2e} <= 1e-9",
             "solve min ||Y - A X||_F: A = Y X^+ (np.linalg.pinv or np.linalg.lstsq on the transposes)")
        Y = A_true @ X + 0.1 * rng.normal(size=(N, K))
        A = np.asarray(fn(X, Y), dtype=float)
        ref = Y @ np.linalg.pinv(X)
        err = float(np.max(np.abs(A - ref)) / np.max(np.abs(ref)))
        case("noisy data: the least-squares solution", err <= 1e-8,
             f"max relative error vs Y X^+ {err:.2e} <= 1e-8",
             "with noise no A fits exactly; least squares is Y X^T (X X^T)^-1, not Y X^T")
        sm = SlowManifold(0.9, 0.5)
        Xs = rng.uniform(-1, 1, size=(2, 30))
        Zs, Zp = _psi(Xs), _psi(sm.step(Xs, None))
        A = np.asarray(fn(Zs, Zp), dtype=float)
        err = float(np.max(np.abs(A - sm.koopman_matrix()))) if A.shape == (3, 3) else np.inf
        case("slow manifold: the exact Koopman matrix", err <= 1e-9, f"max error {err:.2e} <= 1e-9",
             "the first argument is X_lift, the second Y_lift (the successors)")

    return run_check("edmd_autonomous", body, verbose=verbose)


def slow_manifold_eigenfunction(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(X, lam, mu) -> phi`` (X (2, K) -> (K,)), a Koopman eigenfunction of the
    slow manifold with eigenvalue mu: phi(f(x)) = mu phi(x) (any nonzero multiple counts).

    Tested at random states for random (lam, mu), to 1e-10 relative; the zero function and
    the eigenfunctions x1 (eigenvalue lam) and x1^2 (lam^2) are not accepted.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        for trial in range(2):
            lam, mu = rng.uniform(0.3, 0.95), rng.uniform(0.1, 0.8)
            while abs(mu - lam**2) < 0.05 or abs(mu - lam) < 0.05:
                mu = rng.uniform(0.1, 0.8)
            sm = SlowManifold(lam, mu)
            X = rng.uniform(-2, 2, size=(2, 25))
            phi = np.asarray(fn(X, lam, mu), dtype=float).ravel()
            if trial == 0:
                case("shape", phi.shape == (25,), f"X (2, 25) gave {phi.shape}, expected (25,)",
                     "return one value per column of X", stop=True)
                scale = float(np.max(np.abs(phi)))
                case("not the zero function", scale > 1e-8, f"max |phi| = {scale:.2e}",
                     "phi = 0 satisfies the equation trivially; eigenfunctions are nonzero",
                     stop=True)
            phin = np.asarray(fn(sm.step(X, None), lam, mu), dtype=float).ravel()
            scale = max(float(np.max(np.abs(phi))), 1e-300)
            res = float(np.max(np.abs(phin - mu * phi)) / scale)
            case(f"phi(f(x)) = mu phi(x), lam={lam:.3f}, mu={mu:.3f}", res <= 1e-10,
                 f"max relative residual {res:.2e} <= 1e-10",
                 "x1 has eigenvalue lam and x1^2 has lam^2; look for a combination "
                 "w1 x1 + w2 x2 + w3 x1^2 with w^T K = mu w^T (a left eigenvector)")

    return run_check("slow_manifold_eigenfunction", body, verbose=verbose)
