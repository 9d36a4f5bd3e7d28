"""Checks for unit 05 (open-loop MPC): the tracking errors (3.1)-(3.2) of a run and the
reference window the receding-horizon loop hands to the controller.
"""

from __future__ import annotations

import numpy as np

from ..loop import reference_window as _reference_window
from ..metrics import rmse, rrmse
from ._core import CheckReport, run_check

__all__ = ["tracking_errors", "reference_window"]

TOL = 1e-10


def tracking_errors(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(y, y_ref) -> (rmse, rrmse_percent)`` for outputs y and reference y_ref of
    shape (p, T): RMSE (3.1) and rRMSE (3.2) normalized by the reference, in percent.

    Cases: returns two floats; equals ``koopedu.rmse(y, y_ref)`` and
    ``koopedu.rrmse(y, y_ref)`` (``true`` = the reference) within 1e-10 relative, for
    p = 1 and p = 2; a perfect track gives 0.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        T = 250
        y_ref = np.where(np.arange(T) < 100, -0.3, 0.3)[None, :]
        y = y_ref + 0.05 * rng.normal(size=(1, T)) + 0.1
        out = fn(y.copy(), y_ref.copy())
        ok = isinstance(out, (tuple, list)) and len(out) == 2
        case("returns (rmse, rrmse)", ok, f"got {type(out).__name__}",
             "return a tuple of two numbers", stop=True)
        e, re = float(out[0]), float(out[1])
        want_e, want_re = rmse(y, y_ref), rrmse(y, y_ref)
        case("RMSE (3.1)", abs(e - want_e) <= TOL * max(1, want_e),
             f"yours {e:.6g}, expected {want_e:.6g}",
             "sqrt of the mean over time of the squared error (summed over outputs)")
        rel_ok = abs(re - want_re) <= TOL * max(1, want_re)
        hint = "100 * ||y - y_ref|| / ||y_ref||: normalized by the reference, in percent"
        if abs(re - 100 * np.sqrt(np.sum((y - y_ref) ** 2) / np.sum(y**2))) < 1e-9:
            hint = "you normalized by the plant's output y; the thesis's tables normalize by the reference"
        elif abs(re - want_re / 100) < 1e-9:
            hint = "the rRMSE is in percent: multiply by 100"
        case("rRMSE (3.2), normalized by the reference, in %", rel_ok,
             f"yours {re:.6g}, expected {want_re:.6g}", hint)
        y2_ref = rng.normal(size=(2, 80))
        y2 = y2_ref + 0.2 * rng.normal(size=(2, 80))
        e2, re2 = (float(v) for v in fn(y2.copy(), y2_ref.copy()))
        ok2 = (abs(e2 - rmse(y2, y2_ref)) <= TOL * max(1, e2)
               and abs(re2 - rrmse(y2, y2_ref)) <= TOL * max(1, re2))
        case("two outputs (p = 2)", ok2,
             f"yours ({e2:.5g}, {re2:.5g}), expected ({rmse(y2, y2_ref):.5g}, "
             f"{rrmse(y2, y2_ref):.5g})",
             "sum the squared errors over the outputs, average over time (3.1)")
        e0, re0 = (float(v) for v in fn(y_ref.copy(), y_ref.copy()))
        case("a perfect track has zero error", abs(e0) < 1e-14 and abs(re0) < 1e-12,
             f"got ({e0:.2g}, {re0:.2g})")

    return run_check("tracking_errors", body, verbose=verbose)


def reference_window(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(y_ref, k, horizon) -> window`` (p, Np+1): columns k ... k+Np of
    y_ref (p, T), the last column held past the end (as :func:`koopedu.loop.reference_window`).

    Cases: shape; inside the reference; straddling its end; entirely past its end;
    two outputs.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        T, Np = 40, 10
        y_ref = rng.normal(size=(1, T))
        w = np.asarray(fn(y_ref.copy(), 5, Np), dtype=float)
        case("shape (p, Np+1)", w.shape == (1, Np + 1), f"found {w.shape}, want {(1, Np + 1)}",
             "r_k ... r_{k+Np} are Np+1 columns", stop=True)
        for name, k, hint in [
            ("inside the reference (k = 5)", 5, "columns k, k+1, ..., k+Np"),
            ("straddling the end (k = T - 4)", T - 4,
             "past the last column, repeat the last column (hold the final reference)"),
            ("past the end (k = T + 3)", T + 3, "every column is the last column of y_ref"),
            ("at k = 0", 0, "the window starts at column k"),
        ]:
            got = np.asarray(fn(y_ref.copy(), k, Np), dtype=float)
            want = _reference_window(y_ref, k, Np)
            err = float(np.max(np.abs(got - want))) if got.shape == want.shape else np.inf
            case(name, err <= TOL, f"max error {err:.1e}", hint)
        y2 = rng.normal(size=(2, 12))
        got = np.asarray(fn(y2.copy(), 7, 6), dtype=float)
        want = _reference_window(y2, 7, 6)
        err = float(np.max(np.abs(got - want))) if got.shape == want.shape else np.inf
        case("two outputs (p = 2)", err <= TOL, f"shape {got.shape}, max error {err:.1e}",
             "slice columns, keep all rows")

    return run_check("reference_window", body, verbose=verbose)
