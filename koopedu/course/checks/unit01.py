"""Checks for unit 01 (the Koopman operator): the slow-manifold Koopman matrix, EDMD
without inputs from a dictionary, and Koopman eigenfunctions from a fitted matrix.

Each check tests properties that need no answer (psi(f(x)) = K psi(x), an exact fit on an
invariant dictionary, phi(f(x)) = lambda phi(x), the analytic eigenfunctions of the slow
manifold, the order of known eigenvalues) and, where no property pins the value down,
compares with the value the master's answer gave on the same inputs (stored by ``koopedu
release``, :mod:`._expected`). See :mod:`koopedu.course.checks._core`.
"""

from __future__ import annotations

import itertools

import numpy as np

from koopedu.course.guard import reference_for
from koopedu.data import Snapshots
from koopedu.eigenfunctions import koopman_eigenfunctions as _eigenfunctions_library
from koopedu.lifting import IdentityLift, PolynomialLift
from koopedu.regression import edmd
from koopedu.systems import SlowManifold

from ._core import CheckReport, answers, run_check
from ._expected import Answer

_EDMD = Answer("unit01.edmd_autonomous")

__all__ = ["slow_manifold_koopman", "edmd_autonomous", "eigenfunctions", "reference"]


def _psi(X):
    """The invariant dictionary [x1, x2, x1^2] of the slow manifold, X (2, K) -> (3, K)."""
    return np.vstack([X[0], X[1], X[0] ** 2])


def slow_manifold_koopman(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(lam, mu) -> K``, the 3x3 matrix with psi(f(x)) = K psi(x) for
    psi = [x1, x2, x1^2] (the action (2.4) of the Koopman operator on the span of psi).

    Tested on the map itself, psi(f(x)) = K psi(x) at random states (to 1e-12), for two
    random (lam, mu) and one with a negative lam (a map that flips x1 each step).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        for trial in range(3):
            lam, mu = rng.uniform(0.3, 0.95), rng.uniform(-0.9, 0.9)
            if trial == 2:
                lam = -lam
            Kf = np.asarray(fn(lam, mu), dtype=float)
            if trial == 0:
                case("shape", Kf.shape == (3, 3), f"returned shape {Kf.shape}, expected (3, 3)",
                     "one row per observable x1, x2, x1^2", stop=True)
            sm = SlowManifold(lam, mu)
            X = rng.uniform(-2, 2, size=(2, 20))
            res = (float(np.max(np.abs(_psi(sm.step(X, None)) - Kf @ _psi(X))))
                   if Kf.shape == (3, 3) else np.inf)
            if trial == 0:
                row = np.max(np.abs(_psi(sm.step(X, None)) - Kf @ _psi(X)), axis=1) \
                    if np.isfinite(res) else np.zeros(3)
                worst = ["x1", "x2", "x1^2"][int(np.argmax(row))]
                case("psi(f(x)) = K psi(x)", res <= 1e-12,
                     f"max residual {res:.2e} <= 1e-12 at 20 random states "
                     f"(lam={lam:.3f}, mu={mu:.3f}); worst row: {worst}",
                     "row i holds the coefficients of the next value of observable i; "
                     f"write {worst} at the next step in terms of x1, x2 and x1^2 (mind the "
                     "signs, and that K multiplies the column psi(x) from the left)")
            elif trial == 1:
                case("other parameters", res <= 1e-12,
                     f"lam={lam:.3f}, mu={mu:.3f}: max residual {res:.2e}",
                     "use the arguments lam and mu, no fixed numbers")
            else:
                case("negative lam", res <= 1e-12,
                     f"lam={lam:.3f}, mu={mu:.3f}: max residual {res:.2e}",
                     "x1^2 at the next step is (lam x1)^2 = lam^2 x1^2, positive whatever "
                     "the sign of lam")

    return run_check("slow_manifold_koopman", body, verbose=verbose,
                     blocks="unit01.slow_manifold_koopman")


def edmd_autonomous(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(X, Y, psi) -> A``, EDMD without inputs: lift the snapshots X, Y (n, K)
    with the dictionary psi ((n, K) -> (N, K)) and return the least-squares A (N, N)
    minimizing ||psi(Y) - A psi(X)||_F ((2.24) without inputs, A = Y_lift X_lift^+).

    Properties: on the slow manifold's invariant dictionary the fit is exact,
    psi(Y) = A psi(X) at every sample (to 1e-9, relative; psi(X) has full row rank, so this
    A is the only one); a random linear map recovered with psi(x) = x (to 1e-9, relative);
    X and Y unchanged by the call (with psi = np.asarray, which hands the caller's arrays
    to the function itself); and, on a cubic polynomial dictionary of a nonlinear map where
    no A fits exactly, the master's least-squares A on the same data (to 1e-7, relative).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        lam, mu = rng.uniform(0.5, 0.95), rng.uniform(0.2, 0.6)
        sm = SlowManifold(lam, mu)
        X = rng.uniform(-1, 1, size=(2, 40))
        Y = sm.step(X, None)
        A = np.asarray(fn(X, Y, _psi), dtype=float)
        case("shape", A.shape == (3, 3),
             f"X (2, 40) with psi = [x1, x2, x1^2] gave A of shape {A.shape}, expected (3, 3)",
             "A maps lifted states to lifted states: lift X and Y with psi first, then fit "
             "an N x N matrix", stop=True)
        # psi(X) (3 x 40, uniform samples) has condition number ~2, so a relative residual
        # of 1e-9 pins A down to ~2e-9 (and the exact matrix leaves ~1e-16)
        scale = float(np.max(np.abs(_psi(Y))))
        res = float(np.max(np.abs(_psi(Y) - A @ _psi(X)))) / scale
        swapped = float(np.max(np.abs(_psi(X) - A @ _psi(Y)))) / float(np.max(np.abs(_psi(X))))
        hint = ("with an invariant dictionary the fit is exact; A solves min ||Y_lift - A "
                "X_lift||_F, so A multiplies X_lift from the left")
        if swapped < 1e-6:
            hint = "you fitted the inverse map: X are the states, Y their successors"
        case("slow manifold: an exact fit, psi(Y) = A psi(X)", res <= 1e-9,
             f"lam={lam:.3f}, mu={mu:.3f}: max relative residual {res:.2e} <= 1e-9", hint)
        N, K = 5, 200
        A_true = rng.normal(size=(N, N)) / np.sqrt(N)
        Xr = rng.normal(size=(N, K))
        Yr = A_true @ Xr
        Xr_before, Yr_before = Xr.copy(), Yr.copy()
        A = np.asarray(fn(Xr, Yr, np.asarray), dtype=float)
        err = (float(np.max(np.abs(A - A_true)) / np.max(np.abs(A_true)))
               if A.shape == (N, N) else np.inf)
        case("recovers a random linear map (psi(x) = x)", err <= 1e-9,
             f"max relative error {err:.2e} <= 1e-9",
             "with exact data y = A x your fit must return A itself; check which side of "
             "the Gram matrix X_lift X_lift^T the cross term Y_lift X_lift^T goes on")
        unchanged = np.array_equal(Xr, Xr_before) and np.array_equal(Yr, Yr_before)
        case("X and Y unchanged", unchanged,
             "the snapshots are as they were after the call" if unchanged else
             "your function changed the caller's X or Y (psi = np.asarray returns them "
             "as they are)",
             "psi(X) may be X itself: scale or center a copy (Xl = Xl / c, not Xl /= c)")
        lift = PolynomialLift(2, degree=3)
        Xp = rng.uniform(-1, 1, size=(2, 300))
        Yp = np.vstack([0.8 * Xp[0] + 0.2 * np.sin(2 * Xp[1]), 0.7 * Xp[1] - 0.3 * Xp[0] ** 3])
        A = np.asarray(fn(Xp.copy(), Yp.copy(), lift), dtype=float)
        ref = np.asarray(_EDMD.value("cubic monomials", lambda answer: answer(Xp, Yp, lift),
                                     Xp, Yp), dtype=float)
        # the cubic monomials (N = 9) on 300 uniform samples have a Gram matrix of condition
        # ~40, so lstsq, pinv and the normal equations agree to ~1e-13; 1e-7 separates them
        # from any wrong fit (which is off by 1e-2 or more)
        err = (float(np.max(np.abs(A - ref)) / np.max(np.abs(ref)))
               if A.shape == ref.shape else np.inf)
        case("no exact fit: the least-squares solution", err <= 1e-7,
             f"cubic monomials (N = {lift.n_lift}) of a nonlinear map: max relative error "
             f"vs the master's Y_lift X_lift^+ {err:.2e} <= 1e-7",
             "with a dictionary that is not invariant no A fits exactly, so every sample "
             "matters: solve the normal equations of the text on all K lifted samples (not a "
             "square subset, not the unlifted state)")

    return run_check("edmd_autonomous", body, verbose=verbose, blocks="unit01.edmd_autonomous")


def _alignment(a, b) -> float:
    """|<a, b>| / (|a| |b|): 1 if the complex vectors are multiples of each other."""
    na, nb = np.linalg.norm(a), np.linalg.norm(b)
    if na == 0 or nb == 0:
        return 0.0
    return float(abs(np.vdot(a, b)) / (na * nb))


def eigenfunctions(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(A, psi, X) -> (eigvals, Phi)``: the eigenvalues of A sorted by decreasing
    modulus, (N,), and the eigenfunctions phi_i = w_i^T psi (w_i^T A = lambda_i w_i^T, left
    eigenvectors) at the columns of X, (N, K).

    Properties: on the slow manifold, phi_i(f(x)) = lambda_i phi_i(x) at random states (to
    1e-9, relative); the eigenvalues are lam, mu, lam^2 in the stated order; each row is a
    multiple of the analytic eigenfunction x1, x1^2 or x2 - x1^2 of its eigenvalue (any
    nonzero scale counts); on the six orderings of one diagonal matrix diag(0.3, -0.8,
    0.5) the eigenvalues come back as -0.8, 0.5, 0.3 each time, so the check does not rely
    on the order np.linalg.eig happens to return; and on a random 4 x 4 matrix with a
    complex pair and a negative eigenvalue the same, with psi(x) = x, the moduli in
    decreasing order (-0.7 before 0.4), and A unchanged by the call.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        lam, mu = rng.uniform(0.75, 0.95), rng.uniform(0.2, 0.5)
        sm = SlowManifold(lam, mu)
        X = rng.uniform(-1.5, 1.5, size=(2, 30))
        out = fn(sm.koopman_matrix(), _psi, X)
        ok = isinstance(out, tuple) and len(out) == 2
        case("returns (eigvals, Phi)", ok, f"returned {type(out).__name__}",
             "return the eigenvalues and the matrix of eigenfunction values", stop=True)
        ev, Phi = np.asarray(out[0]).ravel(), np.asarray(out[1])
        case("shapes", ev.shape == (3,) and Phi.shape == (3, 30),
             f"eigvals {ev.shape}, Phi {Phi.shape}; expected (3,) and (3, 30)",
             "one eigenvalue per row of A; row i of Phi is phi_i at the 30 columns of X",
             stop=True)
        # the analytic eigenfunctions of the slow manifold (section 2 of the unit), by
        # decreasing modulus of their eigenvalue
        analytic = sorted([(lam, X[0]), (lam**2, X[0] ** 2), (mu, X[1] - X[0] ** 2)],
                          key=lambda pair: -abs(pair[0]))
        want = np.array([value for value, _ in analytic])
        err = float(np.max(np.abs(ev - want)))
        case("eigenvalues, by decreasing modulus", err <= 1e-10,
             f"{np.round(ev.real, 4)} vs {np.round(want, 4)}",
             "sort the eigenvalues (and their eigenvectors with them) by decreasing |lambda|")
        Phin = np.asarray(fn(sm.koopman_matrix(), _psi, sm.step(X, None))[1])
        scale = np.maximum(np.max(np.abs(Phi), axis=1, keepdims=True), 1e-300)
        res = float(np.max(np.abs(Phin - ev[:, None] * Phi) / scale))
        case("phi_i(f(x)) = lambda_i phi_i(x)", res <= 1e-9,
             f"max relative residual {res:.2e} <= 1e-9 at 30 random states",
             "phi = w^T psi is an eigenfunction when w^T A = lambda w^T: w is a *left* "
             "eigenvector of A (an eigenvector of A^T), and phi_i uses column i of that "
             "eigenvector matrix")
        align = min(_alignment(Phi[i], phi) for i, (_, phi) in enumerate(analytic))
        case("the analytic eigenfunctions x1, x1^2, x2 - x1^2 (up to scale)",
             align >= 1 - 1e-9, f"worst alignment {align:.10f} (1 = a multiple)",
             "row i must belong to eigenvalue i of your sorted list")
        # One diagonal matrix in all six orders: whatever order an eigensolver returns the
        # eigenvalues in, at least one of the six is not sorted by modulus, so an unsorted
        # answer fails here on any numpy; by value or real part 0.5 would come first.
        Xd = rng.normal(size=(3, 5))
        values = np.array([0.3, -0.8, 0.5])
        wrong = []
        for perm in itertools.permutations(range(3)):
            D = np.diag(values[list(perm)])
            evd, Phid = (np.asarray(a) for a in fn(D, np.asarray, Xd.copy()))
            good = (evd.shape == (3,) and Phid.shape == (3, 5)
                    and bool(np.all(np.abs(evd - [-0.8, 0.5, 0.3]) <= 1e-12)))
            if good:        # phi_i is a multiple of the coordinate whose entry is lambda_i
                rows = [list(values[list(perm)]).index(v) for v in (-0.8, 0.5, 0.3)]
                good = min(_alignment(Phid[i], Xd[r]) for i, r in enumerate(rows)) >= 1 - 1e-12
            if not good:
                wrong.append(np.round(values[list(perm)], 1).tolist())
        case("sorted whatever order the eigensolver returns", not wrong,
             "diag(0.3, -0.8, 0.5) in all 6 orders gave -0.8, 0.5, 0.3 and the matching "
             "coordinates" if not wrong else
             f"wrong eigenvalue order or rows for diag{wrong[0]} ({len(wrong)} of 6 orders)",
             "np.linalg.eig returns the eigenvalues in no particular order: sort them by "
             "decreasing modulus, np.argsort(-np.abs(eigvals)), and reorder the eigenvectors "
             "with the same index")
        Q = rng.normal(size=(4, 4))
        theta = rng.uniform(0.2, 1.0)
        D = np.array([[0.9 * np.cos(theta), -0.9 * np.sin(theta), 0, 0],
                      [0.9 * np.sin(theta), 0.9 * np.cos(theta), 0, 0],
                      [0, 0, -0.7, 0], [0, 0, 0, 0.4]])
        A4 = Q @ D @ np.linalg.inv(Q)
        A4_before = A4.copy()
        Xr = rng.normal(size=(4, 20))
        ev4, Phi4 = (np.asarray(a) for a in fn(A4, np.asarray, Xr.copy()))
        case("A unchanged", np.array_equal(A4, A4_before),
             "the caller's A is as it was" if np.array_equal(A4, A4_before) else
             "your function changed the caller's A",
             "work on a copy (A / c, not A /= c): the caller's matrix is not yours to change")
        A4 = A4_before.copy()
        Phi4n = np.asarray(fn(A4, np.asarray, A4 @ Xr)[1])
        ok = Phi4.shape == (4, 20) and ev4.shape == (4,)
        res = (float(np.max(np.abs(Phi4n - ev4[:, None] * Phi4))
                     / max(float(np.max(np.abs(Phi4))), 1e-300)) if ok else np.inf)
        case("complex eigenvalues (random 4 x 4 A, psi(x) = x)", res <= 1e-9,
             f"max relative residual {res:.2e} <= 1e-9",
             "keep the eigenvalues and eigenvectors complex: a rotation's eigenfunctions "
             "are complex, and dropping the imaginary part breaks phi(f(x)) = lambda phi(x)")
        # |0.9 e^{+-i theta}| > |-0.7| > |0.4| while the real parts order them otherwise
        # (0.9 cos(theta) in (0.49, 0.89) > 0.4 > -0.7): a sort by value or real part fails
        want4 = np.array([0.9, 0.9, 0.7, 0.4])
        mods = np.abs(ev4) if ok else np.full(4, np.nan)
        order_ok = ok and bool(np.all(np.abs(mods - want4) <= 1e-9))
        case("complex and negative eigenvalues, by decreasing modulus", order_ok,
             f"|eigvals| = {np.round(mods, 4)}, expected {want4} (A has 0.9 e^(+-i theta), "
             "-0.7 and 0.4)",
             "sort by the modulus np.abs(lambda), not by the value or the real part: -0.7 "
             "comes before 0.4, and a complex pair counts by its modulus")

    return run_check("eigenfunctions", body, verbose=verbose, blocks="unit01.eigenfunctions")


@reference_for("unit01.slow_manifold_koopman")
def _koopman_matrix_library(lam, mu):
    """The library's :meth:`koopedu.SlowManifold.koopman_matrix` with the exercise's
    signature."""
    return SlowManifold(lam, mu).koopman_matrix()


@reference_for("unit01.edmd_autonomous")
def _edmd_library(X, Y, psi):
    """The library's :func:`koopedu.edmd` with the exercise's signature: the lifted
    snapshots fitted with the identity lift (no inputs, no ridge)."""
    return edmd(Snapshots(np.asarray(psi(X), dtype=float), np.asarray(psi(Y), dtype=float),
                          np.zeros((0, np.shape(X)[1]))),
                IdentityLift(np.shape(psi(X))[0])).A


#: What the cells after an unfinished exercise use: the library's routine, with the
#: exercise's signature (:func:`koopedu.course.checks.fallback`).
_ANSWERS = {"slow_manifold_koopman": _koopman_matrix_library,
            "edmd_autonomous": _edmd_library,
            "eigenfunctions": _eigenfunctions_library}


reference = answers(_ANSWERS)
