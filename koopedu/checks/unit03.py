"""Checks for unit 03 (cart-pendulum prediction): the polyharmonic kernel of Table 2.1
with its r = 0 limit, the per-state RMSE (3.1), and the trigonometric embedding of the
angle. See :mod:`koopedu.checks._core`.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..lifting import RBF_TABLE, TrigLift
from ..metrics import rmse
from ._core import CheckReport, run_check

__all__ = ["rbf_polyharmonic", "rmse_per_state", "trig_features"]


def _call_quiet(fn, *args):
    """Call fn, recording numpy's RuntimeWarnings from log(0) and 0 * inf (not underflow)."""
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        with np.errstate(divide="warn", invalid="warn"):
            out = fn(*args)
    runtime = [w for w in rec if issubclass(w.category, RuntimeWarning)]
    return out, runtime


def rbf_polyharmonic(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(r2, k) -> phi``, the polyharmonic RBF of Table 2.1,
    phi = r_s^(k/2) log(sqrt(r_s)) elementwise on squared distances r_s >= 0, with its
    limit 0 at r_s = 0 (k > 0). k = 2 is the thin-plate spline.

    Compared with ``koopedu.RBF_TABLE["polyharmonic"]`` on random r_s in [0, 9] and
    k in {2, 3, 4, 5} (relative 1e-10); at r_s = 0 the value must be exactly 0, finite,
    and computed without numpy RuntimeWarnings.
    """
    rng = np.random.default_rng(seed)
    ref = RBF_TABLE["polyharmonic"]

    def body(case):
        r2 = rng.uniform(0.0, 9.0, size=(6, 7))
        r2[0, 0] = 1.0   # log 1 = 0
        out = np.asarray(fn(r2, 3.0), dtype=float)
        case("shape", out.shape == r2.shape, f"r2 of shape {r2.shape} gave {out.shape}",
             "work elementwise: the output has the shape of r2", stop=True)
        worst = 0.0
        for k in (2.0, 3.0, 4.0, 5.0):
            want = ref(r2, 1.0, k)
            got = np.asarray(fn(r2, k), dtype=float)
            worst = max(worst, float(np.max(np.abs(got - want)) / np.max(np.abs(want))))
        case("matches Table 2.1 for k = 2, 3, 4, 5", worst <= 1e-10,
             f"max relative error {worst:.2e} <= 1e-10",
             "phi = r2**(k/2) * log(sqrt(r2)); note log(sqrt(r2)) = 0.5 * log(r2), not log(r2)")
        thin = np.asarray(fn(r2, 2.0), dtype=float)
        err = float(np.max(np.abs(thin - RBF_TABLE["thin_plate"](r2))))
        case("k = 2 is the thin plate", err <= 1e-10, f"max error vs thin_plate {err:.2e} <= 1e-10",
             "use the argument k as the exponent k/2")
        z = np.array([0.0, 0.0, 0.25, 4.0])
        out, runtime = _call_quiet(fn, z, 3.0)
        out = np.asarray(out, dtype=float)
        finite = bool(np.all(np.isfinite(out)))
        case("r_s = 0 gives 0 (finite)", finite and out[0] == 0.0 and out[1] == 0.0,
             f"phi(0) = {out[0]:.3g} (the limit of r^k log r is 0)",
             "log(0) = -inf and 0 * -inf = nan: compute the log only where r2 > 0 "
             "(np.where alone is not enough, it still evaluates log(0)), e.g. with "
             "np.log(r2, out=np.zeros_like(r2), where=r2 > 0)")
        case("no RuntimeWarning at r_s = 0", not runtime,
             "no warnings" if not runtime else f"numpy warned: {runtime[0].message}",
             "do not evaluate log(0) at all; mask before taking the log")
        with np.errstate(under="ignore"):
            small = np.asarray(fn(np.array([1e-300]), 3.0), dtype=float)
        case("tiny r_s is close to 0", bool(np.all(np.abs(small) < 1e-300)),
             f"phi(1e-300) = {small[0]:.3g}", "r^k log r tends to 0 as r -> 0")

    return run_check("rbf_polyharmonic", body, verbose=verbose)


def rmse_per_state(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(pred, true) -> e``, the RMSE (3.1) of each state over time:
    pred and true have shape (n, T) (states in rows, times in columns) and
    e[i] = sqrt( sum_k (pred[i, k] - true[i, k])^2 / T ), shape (n,).

    Compared with ``koopedu.rmse(pred, true, per_state=True)`` on random data
    (relative 1e-12), on a non-square case that exposes a mixed-up axis, and on a
    constant offset (error exactly the offset).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        n, T = 4, 37
        true = rng.normal(size=(n, T))
        pred = true + rng.normal(scale=[[0.1], [1.0], [0.01], [3.0]], size=(n, T))
        e = np.asarray(fn(pred, true), dtype=float)
        case("shape", e.shape == (n,), f"(4, 37) arrays gave shape {e.shape}, expected (4,)",
             "one RMSE per state: average over the time axis (axis=1)", stop=True)
        want = rmse(pred, true, per_state=True)
        err = float(np.max(np.abs(e - want) / want))
        case("matches (3.1) per state", err <= 1e-12, f"max relative error {err:.2e} <= 1e-12",
             "square the error, average over time, then take the square root")
        off = np.asarray(fn(true + np.array([[0.5], [-2.0], [0.0], [1.0]]), true), dtype=float)
        err2 = float(np.max(np.abs(off - [0.5, 2.0, 0.0, 1.0])))
        case("constant offset d gives |d|", err2 <= 1e-12, f"max error {err2:.2e} <= 1e-12",
             "the RMSE of a constant offset is its absolute value; divide by T, not T - 1")
        true2 = rng.normal(size=(2, 5))
        pred2 = true2 + rng.normal(size=(2, 5))
        e2 = np.asarray(fn(pred2, true2), dtype=float)
        ok = e2.shape == (2,) and np.allclose(e2, rmse(pred2, true2, per_state=True), rtol=1e-12)
        case("other sizes (2 states, 5 times)", ok, f"returned {np.round(e2, 4)}",
             "do not hard-code n = 4")

    return run_check("rmse_per_state", body, verbose=verbose)


def trig_features(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(X, angles) -> F``, the trigonometric embedding of the angles:
    X (n, K), angles a list of row indices, F = [sin(X[angles]); cos(X[angles])] of shape
    (2 len(angles), K) (all sines first, then all cosines, as ``koopedu.TrigLift``).

    Compared with ``koopedu.TrigLift(n, angles).features(X)`` (to 1e-14) for the
    pendulum (angles = [2]) and for two angles; and the features of theta and
    theta + 2 pi must agree (the embedding removes the 2 pi ambiguity).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        X = rng.uniform(-8, 8, size=(4, 25))
        F = np.asarray(fn(X, [2]), dtype=float)
        case("shape", F.shape == (2, 25), f"X (4, 25), angles [2] gave {F.shape}, expected (2, 25)",
             "one sine row and one cosine row per angle; columns are samples", stop=True)
        err = float(np.max(np.abs(F - TrigLift(4, [2]).features(X))))
        case("pendulum angle (row 2)", err <= 1e-14, f"max error {err:.2e} <= 1e-14",
             "F = [sin(theta); cos(theta)] with theta = X[2] (row 2, the third state)")
        F2 = np.asarray(fn(X, [0, 2]), dtype=float)
        ok = F2.shape == (4, 25) and float(np.max(np.abs(F2 - TrigLift(4, [0, 2]).features(X)))) <= 1e-14
        case("two angles: sines first, then cosines", ok,
             f"angles [0, 2] gave shape {F2.shape}",
             "stack np.sin(X[angles]) on top of np.cos(X[angles])")
        Xw = X.copy()
        Xw[2] += 2 * np.pi
        err3 = float(np.max(np.abs(np.asarray(fn(Xw, [2]), dtype=float) - F)))
        case("theta and theta + 2 pi look the same", err3 <= 1e-12, f"max difference {err3:.2e}",
             "sin and cos are 2 pi periodic; do not add the raw angle to the features")

    return run_check("trig_features", body, verbose=verbose)
