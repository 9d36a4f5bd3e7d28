"""Checks for unit 02 (linear predictors): the normal equations (2.37)-(2.38) and the
relative RMSE (3.2). See :mod:`koopedu.checks._core`.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..data import Snapshots
from ..edmd import edmd
from ..lifting import PolynomialLift
from ..metrics import rrmse as _rrmse_reference
from ._core import CheckReport, run_check

__all__ = ["normal_equations", "rrmse"]


def normal_equations(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(X_lift, U, Y_lift) -> (A, B)`` solving V = [A B] G (2.37) with
    G = W W^T and V = Y_lift W^T, W = [X_lift; U] (2.38).

    Properties: shapes (N, N) and (N, m); agrees with the pseudoinverse solution
    [A B] = Y_lift [X_lift; U]^+ (2.35) on random data (to 1e-8, relative); agrees with
    :func:`koopedu.edmd` on a polynomial lift of random snapshots (to 1e-8); recovers
    a random linear system exactly.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        N, m, K = 6, 2, 300
        Z = rng.normal(size=(N, K))
        U = rng.normal(size=(m, K))
        Zp = rng.normal(size=(N, K))
        out = fn(Z, U, Zp)
        ok = isinstance(out, tuple) and len(out) == 2
        case("returns (A, B)", ok, f"returned {type(out).__name__}",
             "return A, B (a tuple of two arrays)", stop=True)
        A, B = (np.asarray(a, dtype=float) for a in out)
        case("shapes", A.shape == (N, N) and B.shape == (N, m),
             f"A {A.shape}, B {B.shape}; expected ({N}, {N}) and ({N}, {m})",
             "split M = [A B] after N columns", stop=True)
        M = Zp @ np.linalg.pinv(np.vstack([Z, U]))
        err = float(np.max(np.abs(np.hstack([A, B]) - M)) / np.max(np.abs(M)))
        case("agrees with the pseudoinverse (2.35)", err <= 1e-8,
             f"max relative error {err:.2e} <= 1e-8 on random data (N={N}, m={m}, K={K})",
             "G = W W^T and V = Y_lift W^T with W = [X_lift; U]; then M = V G^-1 "
             "(np.linalg.solve(G, V.T).T)")
        n = 2
        X = rng.uniform(-1, 1, size=(n, K))
        Ud = rng.uniform(-1, 1, size=(1, K))
        Y = np.vstack([0.9 * X[0] + 0.1 * X[1], -0.2 * X[0] ** 2 + 0.8 * X[1] + Ud[0]])
        lift = PolynomialLift(n, degree=3)
        with warnings.catch_warnings():   # a spectral warning is irrelevant here
            warnings.simplefilter("ignore")
            ref = edmd(Snapshots(X, Y, Ud), lift)
        A, B = (np.asarray(a, dtype=float) for a in fn(lift(X), Ud, lift(Y)))
        err = float(max(np.max(np.abs(A - ref.A)), np.max(np.abs(B - ref.B))))
        case("agrees with koopedu.edmd", err <= 1e-8,
             f"cubic polynomial lift of random snapshots (N = {lift.n_lift}): max error {err:.2e} <= 1e-8",
             "the inputs U are part of W; they are not lifted")
        At = rng.normal(size=(N, N)) / np.sqrt(N)
        Bt = rng.normal(size=(N, m))
        A, B = (np.asarray(a, dtype=float) for a in fn(Z, U, At @ Z + Bt @ U))
        err = float(max(np.max(np.abs(A - At)), np.max(np.abs(B - Bt))))
        case("recovers a linear system exactly", err <= 1e-9, f"max error {err:.2e} <= 1e-9",
             "with exact data z+ = A z + B u the regression must return A and B")

    return run_check("normal_equations", body, verbose=verbose)


def rrmse(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(pred, true) -> float``, the relative RMSE in percent (3.2):
    100 sqrt(sum_k ||x_pred(k) - x_true(k)||^2) / sqrt(sum_k ||x_true(k)||^2),
    for arrays of shape (n, T) (states in rows, time in columns).

    Compared with :func:`koopedu.rrmse` on random arrays of different scales per state
    (relative tolerance 1e-10), plus the exact cases 0 % and 100 %.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        true = rng.normal(size=(3, 50)) * np.array([[0.1], [1.0], [10.0]])
        pred = true + rng.normal(size=(3, 50)) * np.array([[0.5], [0.1], [1.0]])
        val = fn(pred, true)
        ok = np.ndim(val) == 0
        case("returns a number", ok, f"returned shape {np.shape(val)}",
             "sum over states and time: one number for the whole trajectory", stop=True)
        val = float(val)
        ref = _rrmse_reference(pred, true)
        err = abs(val - ref) / ref
        hint = ("one square root over the sum of all squared errors, divided by one over "
                "the sum of all squared true values, times 100")
        if abs(val - ref / 100) / ref < 1e-6:
            hint = "(3.2) is in percent: multiply by 100"
        case("matches koopedu.rrmse", err <= 1e-10,
             f"{val:.6g} vs {ref:.6g} (relative difference {err:.1e} <= 1e-10)", hint)
        z = float(fn(true, true))
        h = float(fn(np.zeros_like(true), true))
        case("exact cases", abs(z) <= 1e-12 and abs(h - 100.0) <= 1e-9,
             f"pred = true gives {z:.3g} (want 0); pred = 0 gives {h:.6g} (want 100)",
             "the relative error of the zero prediction is 100 %")

    return run_check("rrmse", body, verbose=verbose)
