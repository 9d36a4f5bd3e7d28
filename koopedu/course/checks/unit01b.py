"""Checks for unit 01b (Koopman from data): exact DMD by the SVD, the block Hankel matrix
of a delay embedding, and the cross-validated error split by trajectory.

Each check tests properties that need no answer (eigenvalues and eigenvectors of a known
linear system, the exact modes' eigen-equation, the Hankel structure at its edges, the
folds a fit is given, the caller's inputs left as they were) and compares with the values
the master's answer gave on the same inputs (stored by ``koopedu release``,
:mod:`._expected`). See :mod:`koopedu.course.checks._core`.
"""

from __future__ import annotations

from operator import attrgetter

import numpy as np

from koopedu.course.guard import reference_for
from koopedu.crossval import cv_error as _cv_error_library
from koopedu.data import Snapshots, measurement_noise
from koopedu.decomposition import dmd as _dmd
from koopedu.delay import hankel as _hankel_library
from koopedu.lifting import IdentityLift, RBFLift, select_centers
from koopedu.regression import edmd
from koopedu.systems import SlowManifold

from ._core import CheckReport, answers, run_check
from ._expected import Answer

_DMD = Answer("unit01b.dmd")
_HANKEL = Answer("unit01b.hankel")
_CV = Answer("unit01b.cv_error")

__all__ = ["dmd", "hankel", "cv_error", "reference"]


def _set_gap(a, b) -> float:
    """Distance between two eigenvalue sets (nearest-neighbour, both ways); inf on a size
    mismatch."""
    a, b = np.ravel(a), np.ravel(b)
    if a.shape != b.shape or a.size == 0:
        return np.inf
    return float(max(np.max([np.min(np.abs(b - x)) for x in a]),
                     np.max([np.min(np.abs(a - x)) for x in b])))


def _pair(out):
    if not (isinstance(out, tuple) and len(out) == 2):
        return None, None
    return np.asarray(out[0], dtype=complex).ravel(), np.asarray(out[1], dtype=complex)


def _eigen_residual(A, lam, Phi) -> float:
    """max |A phi_i - lambda_i phi_i| over unit-norm modes (inf if the shapes do not fit):
    mode i must belong to eigenvalue i."""
    if lam is None or Phi.ndim != 2 or Phi.shape != (A.shape[0], lam.size):
        return np.inf
    Pn = Phi / np.maximum(np.linalg.norm(Phi, axis=0), 1e-300)
    return float(np.max(np.abs(A @ Pn - Pn * lam)))


def dmd(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(X, Y, rank) -> (eigvals, modes)``, exact DMD by the thin SVD
    (Tu et al. 2014): eigvals (r,) of A_tilde = U_r^H Y V_r S_r^-1 and the exact modes
    Phi = Y V_r S_r^-1 W (n, r), W the eigenvectors of A_tilde.

    Properties: a random linear system's eigenvalues (complex pairs and negative ones, to
    1e-8) and eigenvectors (A phi_i = lambda_i phi_i for mode i with eigenvalue i, to 1e-8
    relative), with X and Y unchanged by the call; complex snapshots of a complex system
    whose eigenvalues are not closed under conjugation (U^H, not U^T; to 1e-8); rank
    truncation on noisy data (the master's eigenvalues on the same data, to 1e-8, and modes
    of shape (n, r)); exact, not projected, modes when Y leaves the range of X
    (A_r phi_i = lambda_i phi_i with A_r = Y V_r S_r^-1 U_r^H, to 1e-8), for rank 4 and
    for the largest rank, r = K.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        n = 6
        A = rng.normal(size=(n, n)) / np.sqrt(n)
        X = rng.normal(size=(n, 30))
        Y = A @ X
        X_before, Y_before = X.copy(), Y.copy()
        lam, Phi = _pair(fn(X, Y, n))
        case("returns (eigvals, modes)", lam is not None and Phi.shape == (n, lam.size),
             f"got {type(lam).__name__ if lam is None else (lam.shape, Phi.shape)}, expected "
             f"a pair of shapes ({n},) and ({n}, {n})",
             "return the eigenvalues (r,) and the modes as columns (n, r)", stop=True)
        unchanged = np.array_equal(X, X_before) and np.array_equal(Y, Y_before)
        case("X and Y unchanged", unchanged,
             "the snapshots are as they were after the call" if unchanged else
             "your function changed the caller's X or Y",
             "scale or center copies (X = X / c, not X /= c): the data are the caller's")
        X, Y = X_before, Y_before
        # A / sqrt(6) of a normal matrix, cond(X) ~ 2.5: DMD of exact data gives A's
        # eigenvalues to ~cond(eigenvectors) * 1e-15 (cond 5 at seed 0, 340 at seed 5,
        # where two eigenvalues are 0.006 apart), far below 1e-8
        gap = _set_gap(lam, np.linalg.eigvals(A))
        case("eigenvalues of a random linear system", gap <= 1e-8,
             f"max distance to eig(A) {gap:.2e} <= 1e-8 (A has complex pairs)",
             "A_tilde = U^H Y V S^-1 (thin SVD of X, S^-1 on the right); its eigenvalues are "
             "the DMD eigenvalues")
        res = _eigen_residual(A, lam, Phi)
        case("modes are eigenvectors of A, mode i with eigenvalue i", res <= 1e-8,
             f"max |A phi_i - lambda_i phi_i| {res:.2e} <= 1e-8 (unit-norm modes)",
             "mode i goes with eigenvalue i: keep the eigenvectors W in the same order as "
             "the eigenvalues (sort both or neither), do not conjugate one of them, and map "
             "W back to state space with Y V S^-1 (S^-1 on the right of V)")
        # a complex system: eigenvalues 0.9i, -0.5, 0.3 + 0.4i, 0.7 (no conjugate pairs),
        # complex Q of condition 4-30 at the seeds used, and complex snapshots
        Qc = rng.normal(size=(4, 4)) + 1j * rng.normal(size=(4, 4)) + 3 * np.eye(4)
        evc = np.array([0.9j, -0.5, 0.3 + 0.4j, 0.7])
        Ac = Qc @ np.diag(evc) @ np.linalg.inv(Qc)
        Xc = rng.normal(size=(4, 12)) + 1j * rng.normal(size=(4, 12))
        lamc, Phic = _pair(fn(Xc.copy(), Ac @ Xc, 4))
        gapc = _set_gap(lamc, evc)
        resc = _eigen_residual(Ac, lamc, Phic) if lamc is not None else np.inf
        case("complex snapshots", gapc <= 1e-8 and resc <= 1e-8,
             f"eigenvalues 0.9i, -0.5, 0.3+0.4i, 0.7: max eigenvalue error {gapc:.2e}, "
             f"max |A phi - lambda phi| {resc:.2e} (both <= 1e-8)",
             "use the conjugate transposes U^H = U.conj().T and V = Vh.conj().T: with "
             "complex data the plain transpose gives another matrix")
        Xn = rng.normal(size=(8, 30))
        Yn = 0.9 * Xn + 0.3 * rng.normal(size=(8, 30))
        lam3, Phi3 = _pair(fn(Xn.copy(), Yn.copy(), 3))
        ref = _DMD.value("rank 3, noisy data: eigenvalues",
                         lambda answer: np.asarray(answer(Xn, Yn, 3)[0], dtype=complex),
                         Xn, Yn, 3)
        gap = _set_gap(lam3, ref)
        case("rank truncation", gap <= 1e-8 and lam3 is not None and Phi3.shape == (8, 3),
             f"rank=3 on noisy (8, 30) data: {0 if lam3 is None else lam3.size} eigenvalues, "
             f"max distance to the master's rank-3 DMD {gap:.2e} <= 1e-8, modes "
             f"{None if Phi3 is None else Phi3.shape} (expected (8, 3))",
             "keep only the first `rank` columns of U and V and the first `rank` singular "
             "values before forming A_tilde; the modes are columns, one per eigenvalue")
        Xw, Yw = rng.normal(size=(10, 6)), rng.normal(size=(10, 6))
        U, s, Vh = np.linalg.svd(Xw, full_matrices=False)
        worst = 0.0
        for r in (4, 6):
            lamw, Phiw = _pair(fn(Xw.copy(), Yw.copy(), r))
            Ar = Yw @ Vh[:r].conj().T @ np.diag(1 / s[:r]) @ U[:, :r].conj().T
            worst = max(worst, _eigen_residual(Ar, lamw, Phiw) if lamw is not None else np.inf)
        case("exact modes (Y leaves the range of X)", worst <= 1e-8,
             f"n=10 > K=6, rank 4 and rank 6 = K: max |A_r phi - lambda phi| {worst:.2e} "
             "<= 1e-8",
             "the exact modes are Y V S^-1 W (Tu et al. 2014), not the projected U W")

    return run_check("dmd", body, verbose=verbose, blocks="unit01b.dmd")


def hankel(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(Y, n_delays) -> H``, the block Hankel matrix (p d, T - d + 1) whose
    column j is [y_j; y_{j+1}; ...; y_{j+d-1}], for Y (p, T) and for a 1-d Y (one output).

    Compared exactly with the master's matrix on random outputs (2 outputs and one 1-d
    output); the edges d = 1 (Y itself) and d = T (one column, the samples stacked in time
    order); Y unchanged by the call; and on a 4th-order linear system seen through one
    output, DMD of consecutive columns recovers its 4 eigenvalues (to 1e-6).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        p, T, d = 2, 12, 3
        Y = rng.normal(size=(p, T))
        Y_before = Y.copy()
        H = np.asarray(fn(Y, d), dtype=float)
        case("shape", H.shape == (p * d, T - d + 1),
             f"Y (2, 12), 3 delays gave {H.shape}, expected (6, 10)",
             "p * n_delays rows; T - n_delays + 1 columns (the last column ends at y_{T-1})",
             stop=True)
        case("Y unchanged", np.array_equal(Y, Y_before),
             "the outputs are as they were" if np.array_equal(Y, Y_before) else
             "your function changed the caller's Y",
             "build H from slices or copies of Y; do not change Y in place")
        Y = Y_before
        ref = np.asarray(_HANKEL(Y, d), dtype=float)
        case("column j is [y_j; y_{j+1}; y_{j+2}]", np.array_equal(H, ref),
             f"max difference from the master's H {np.max(np.abs(H - ref)):.2e}",
             "rows 0..p-1 hold y_j, rows p..2p-1 hold y_{j+1}: stack whole time-shifted "
             "copies of Y, oldest first, not one output after the other")
        y1 = rng.normal(size=9)
        H1 = np.asarray(fn(y1.copy(), 4), dtype=float)
        ok = H1.shape == (4, 6) and np.array_equal(H1, np.asarray(_HANKEL(y1, 4), dtype=float))
        case("one output, a 1-d array", ok, f"y (9,), 4 delays gave {H1.shape}, expected (4, 6)",
             "treat a 1-d y as one row, p = 1")
        Y3 = rng.normal(size=(3, 7))
        Ha = np.asarray(fn(Y3.copy(), 1), dtype=float)
        Y4 = rng.normal(size=(2, 4))
        Hb = np.asarray(fn(Y4.copy(), 4), dtype=float)
        edge_one = Ha.shape == Y3.shape and np.array_equal(Ha, Y3)
        edge_all = Hb.shape == (8, 1) and np.array_equal(Hb[:, 0], Y4.T.ravel())
        case("edges: d = 1 and d = T", edge_one and edge_all,
             f"Y (3, 7), d = 1 gave {Ha.shape} (expected Y itself, (3, 7)); Y (2, 4), "
             f"d = 4 gave {Hb.shape} (expected one column [y_0; y_1; y_2; y_3], (8, 1))",
             "T - d + 1 columns for every 1 <= d <= T: one delay is Y itself, T delays one "
             "column")
        ev = np.array([0.9, -0.6, 0.7 * np.exp(0.5j), 0.7 * np.exp(-0.5j)])
        R = 0.7 * np.array([[np.cos(0.5), -np.sin(0.5)], [np.sin(0.5), np.cos(0.5)]])
        V = rng.normal(size=(4, 4))
        Asys = V @ np.block([[np.diag([0.9, -0.6]), np.zeros((2, 2))],
                             [np.zeros((2, 2)), R]]) @ np.linalg.inv(V)
        c, x, ys = rng.normal(size=4), rng.normal(size=4), []
        for _ in range(50):
            ys.append(c @ x)
            x = Asys @ x
        Hs = np.asarray(fn(np.array(ys), 6), dtype=float)
        gap = np.inf
        if Hs.shape == (6, 45):
            gap = _set_gap(_dmd(Hs[:, :-1], Hs[:, 1:], rank=4).eigvals, ev)
        case("delay DMD recovers a 4th-order system's eigenvalues", gap <= 1e-6,
             f"one output, 6 delays, rank 4: max eigenvalue error {gap:.2e} <= 1e-6",
             "consecutive columns of H must be one step apart")

    return run_check("hankel", body, verbose=verbose, blocks="unit01b.hankel")


def cv_error(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(S, fit, n_folds) -> float``, the mean held-out free-run error over folds
    of trajectories (``np.array_split(arange(n_traj), n_folds)``).

    Properties: a float is returned; ``fit`` is called once per fold with Snapshots that
    never contain a held-out trajectory, every trajectory is held out exactly once, S is
    unchanged by the call; and the value matches the master's on the same data (to 1e-10
    relative) for three fits on noisy slow-manifold data: the identity lift with 3 folds
    of unequal size (3, 2, 2), leave one trajectory out (7 folds) and an RBF lift with 2
    folds.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        sm = SlowManifold(0.9, 0.5)
        n_traj, T = 7, 15
        S = sm.simulate(rng.uniform(-1, 1, size=(2, n_traj)), np.zeros((0, n_traj, T)))
        S = measurement_noise(S, 0.01, seed=rng)
        S_before = S.copy()
        calls = []

        def fit(data):
            if not isinstance(data, Snapshots):
                raise TypeError(f"fit expects Snapshots, got {type(data).__name__}")
            calls.append(data.X)
            return edmd(data, IdentityLift(2))

        value = fn(S, fit, 3)
        case("returns a number", np.ndim(value) == 0 and np.isfinite(float(value)),
             f"got {value!r}", "return the mean of the fold errors, a float", stop=True)
        case("a float", isinstance(value, (float, np.floating)),
             f"got a {type(value).__name__}",
             "the specification asks for a Python float: convert the mean of the fold "
             "errors, which numpy gives as an array or a numpy scalar")
        case("S unchanged", np.array_equal(S, S_before),
             "the trajectories are as they were" if np.array_equal(S, S_before) else
             "your function changed the caller's S",
             "select and scale copies of the trajectories; S is the caller's")
        S = S_before
        case("one fit per fold", len(calls) == 3, f"fit called {len(calls)} times for 3 folds",
             "loop over the folds; fit once on the trajectories outside each fold")
        folds = [set(f.tolist()) for f in np.array_split(np.arange(n_traj), 3)]
        owner = {tuple(S[:, i, j]): i for i in range(n_traj) for j in range(T)}
        untouched = [set(range(n_traj)) - {owner.get(tuple(col), -1) for col in X.T}
                     for X in calls]
        held_out = np.array([sum(i in u for u in untouched) for i in range(n_traj)])
        bad = sum(u not in folds for u in untouched)
        case("held-out trajectories are not trained on", bad == 0,
             f"{bad} of {len(calls)} fits saw part of a trajectory of the held-out fold"
             if bad else "each fit leaves out exactly one fold's trajectories",
             "split the trajectories (the second axis of S), not the snapshots: samples of one "
             "trajectory are correlated, so a snapshot split leaks the test data into the fit")
        case("each trajectory held out once", np.array_equal(held_out, np.ones(n_traj, int)),
             f"times each trajectory was held out: {held_out.tolist()}",
             "the folds are np.array_split(np.arange(n_traj), n_folds)")
        # relative free-run errors of 0.3-0.7 (a linear or RBF fit of a nonlinear map run
        # freely); a correct loop makes the same fits on the same samples, so it agrees to
        # rounding (0 difference for the master, the library and the RIGHT alternatives);
        # 1e-10 leaves room for another summation order, while the typical wrong splits
        # and scores (by snapshot, interleaved, size-weighted, one-step) differ by 3 % or more
        ref = _CV.value("identity lift, 3 folds", lambda answer: answer(S, fit, 3), S)
        err = abs(float(value) - ref) / ref
        case("matches the master (identity lift, folds of 3, 2, 2)", err <= 1e-10,
             f"{float(value):.6g} vs {ref:.6g}, relative difference {err:.1e}",
             "score the free run of the held-out trajectories from their first states "
             "(ke.free_run_errors(model, S_test).relative_error) and average the folds' "
             "errors, each fold counting once whatever its size")
        v7 = float(fn(S.copy(), fit, n_traj))
        r7 = _CV.value("identity lift, leave one out", lambda answer: answer(S, fit, n_traj),
                       S, n_traj)
        err7 = abs(v7 - r7) / r7
        case("leave one trajectory out (n_folds = n_traj)", err7 <= 1e-10,
             f"7 folds of one trajectory: {v7:.6g} vs {r7:.6g}, relative difference {err7:.1e}",
             "n_folds may equal the number of trajectories: each fold is one trajectory")

        centers = select_centers(S.reshape(2, -1), 5, seed=0)

        def fit_rbf(data):
            return edmd(data, RBFLift(centers, "gauss", eps=1.0), 1e-8)

        v2 = float(fn(S.copy(), fit_rbf, 2))
        r2 = _CV.value("RBF lift, 2 folds", lambda answer: answer(S, fit_rbf, 2), S, centers)
        err2 = abs(v2 - r2) / r2
        case("matches the master (RBF lift, 2 folds)", err2 <= 1e-10,
             f"{v2:.6g} vs {r2:.6g}, relative difference {err2:.1e}",
             "use the n_folds argument and the fit you are given")

    return run_check("cv_error", body, verbose=verbose, blocks="unit01b.cv_error")


@reference_for("unit01b.dmd")
def _dmd_library(X, Y, rank):
    """The library's :func:`koopedu.dmd` with the exercise's signature: (eigvals (r,),
    modes (n, r))."""
    return attrgetter("eigvals", "modes")(_dmd(X, Y, rank=rank))


#: What the cells after an unfinished exercise use: the library's routine, with the
#: exercise's signature (:func:`koopedu.course.checks.fallback`).
_ANSWERS = {"dmd": _dmd_library, "hankel": _hankel_library, "cv_error": _cv_error_library}


reference = answers(_ANSWERS)
