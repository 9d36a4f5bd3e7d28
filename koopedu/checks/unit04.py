"""Checks for unit 04 (dense MPC): the prediction matrices (2.44) and the condensed cost
(2.42)-(2.43).

Each check compares the learner's function with :mod:`koopedu.mpc.condense` on random,
seeded predictors, and tests the property the matrices exist for: stacked predictions
that equal a step-by-step simulation, and a quadratic in U that equals the tracking cost
(3.5) of that simulation.
"""

from __future__ import annotations

import numpy as np

from ..mpc import condense
from ._core import CheckReport, run_check

__all__ = ["prediction_matrices", "condensed_cost"]

TOL = 1e-8


def _random_predictor(rng, N, m, rho=0.95):
    """A random (A, B) with spectral radius rho, so A^Np stays O(1)."""
    A = rng.normal(size=(N, N))
    A *= rho / max(abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(N, m))
    return A, B


def _rel_err(a, b):
    return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))


def _as_pair(out, what):
    if not isinstance(out, (tuple, list)) or len(out) != len(what):
        raise ValueError(f"your function must return a tuple ({', '.join(what)}), "
                         f"got {type(out).__name__}")
    return [np.asarray(o, dtype=float) for o in out]


def prediction_matrices(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(A, B, horizon) -> (Abar, Bbar)`` against (2.44).

    Cases: shapes ((Np+1) N, N) and ((Np+1) N, m Np); Abar and Bbar equal
    :func:`koopedu.mpc.condense.prediction_matrices` (max relative error <= 1e-8) for
    one and for two inputs; Z = Abar z_0 + Bbar U equals the simulation
    z_{i+1} = A z_i + B u_i of a random input sequence.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        A, B = _random_predictor(rng, 5, 1)
        Np = 7
        Abar, Bbar = _as_pair(fn(A.copy(), B.copy(), Np), ("Abar", "Bbar"))
        want_a, want_b = ((Np + 1) * 5, 5), ((Np + 1) * 5, Np)
        case("shapes", Abar.shape == want_a and Bbar.shape == want_b,
             f"Abar {Abar.shape} (want {want_a}), Bbar {Bbar.shape} (want {want_b})",
             "Z = [z_0; z_1; ...; z_Np] has Np+1 blocks of N rows; U has m Np entries",
             stop=True)
        ref_a, ref_b = condense.prediction_matrices(A, B, Np)
        ea, eb = _rel_err(Abar, ref_a), _rel_err(Bbar, ref_b)
        case("Abar = [I; A; A^2; ...; A^Np]", ea <= TOL, f"max error {ea:.1e} (tolerance {TOL:g})",
             "block i is A to the power i, starting with the identity for z_0 itself")
        case("Bbar is block lower-triangular with A^(i-1-j) B", eb <= TOL,
             f"max error {eb:.1e} (tolerance {TOL:g})",
             "block row 0 is zero; block (i, j) is A^(i-1-j) B for j < i (u_j first "
             "acts on z_{j+1})")
        # The property: stacked prediction = simulation.
        z0 = rng.normal(size=5)
        U = rng.normal(size=(1, Np))
        z = [z0]
        for i in range(Np):
            z.append(A @ z[-1] + B @ U[:, i])
        Z_sim = np.concatenate(z)
        Z = Abar @ z0 + Bbar @ U.T.reshape(-1)
        es = _rel_err(Z, Z_sim)
        case("Abar z_0 + Bbar U equals the simulation z_{i+1} = A z_i + B u_i", es <= TOL,
             f"max error {es:.1e} (tolerance {TOL:g})",
             "U is time-major: U = [u_0; u_1; ...; u_{Np-1}]")
        # Two inputs: block columns of width m.
        A2, B2 = _random_predictor(rng, 4, 2)
        Abar2, Bbar2 = _as_pair(fn(A2.copy(), B2.copy(), 5), ("Abar", "Bbar"))
        ref_a2, ref_b2 = condense.prediction_matrices(A2, B2, 5)
        ok = Abar2.shape == ref_a2.shape and Bbar2.shape == ref_b2.shape
        e2 = max(_rel_err(Abar2, ref_a2), _rel_err(Bbar2, ref_b2)) if ok else np.inf
        case("two inputs (m = 2)", ok and e2 <= TOL,
             f"shapes {Abar2.shape}, {Bbar2.shape}; max error {e2:.1e} (tolerance {TOL:g})",
             "with m inputs each block column of Bbar is m wide")

    return run_check("prediction_matrices", body, verbose=verbose)


def _tracking_cost(A, B, Cy, Q, R, z0, U, r):
    """(3.5) by simulation, terminal weight Q; U (m, Np), r (p, Np+1)."""
    z = z0
    J = 0.0
    Np = U.shape[1]
    for i in range(Np + 1):
        e = Cy @ z - r[:, i]
        J += e @ Q @ e
        if i < Np:
            J += U[:, i] @ R @ U[:, i]
            z = A @ z + B @ U[:, i]
    return float(J)


def condensed_cost(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(A, B, Cy, Q, R, horizon) -> (H, G, D)`` against (2.42)-(2.43).

    The tracking cost (3.5) with terminal weight Q must equal
    U^T H U + (G^T z_0 + D r)^T U + (terms without U).

    Cases: shapes; H symmetric; H, G, D equal
    :func:`koopedu.mpc.condense.condensed_cost` (max relative error <= 1e-8); and the
    property J(U) - J(0) = U^T H U + (G^T z_0 + D r)^T U for random z_0, r, U, with J
    computed by simulating the predictor (relative error <= 1e-8).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        N, m, p, Np = 6, 1, 2, 8
        A, B = _random_predictor(rng, N, m)
        Cy = rng.normal(size=(p, N))
        Q = np.diag(rng.uniform(1.0, 3.0, size=p))
        R = np.diag(rng.uniform(0.1, 0.5, size=m))
        H, G, D = _as_pair(fn(A.copy(), B.copy(), Cy.copy(), Q.copy(), R.copy(), Np),
                           ("H", "G", "D"))
        want = {"H": (m * Np, m * Np), "G": (N, m * Np), "D": (m * Np, (Np + 1) * p)}
        got = {"H": H.shape, "G": G.shape, "D": D.shape}
        case("shapes", got == want, f"found {got}, want {want}",
             "H is m Np x m Np (independent of N), G is N x m Np, D is m Np x (Np+1) p",
             stop=True)
        asym = float(np.max(np.abs(H - H.T)))
        case("H is symmetric", asym <= TOL * max(1.0, np.max(np.abs(H))),
             f"max |H - H^T| = {asym:.1e}", "H = Rbar + By^T Qbar By is symmetric")
        Abar, Bbar = condense.prediction_matrices(A, B, Np)
        rH, rG, rD = condense.condensed_cost(Abar, Bbar, Cy, Q, R, Q, Np)
        for name, mine, ref, hint in [
            ("H = Rbar + By^T Qbar By (2.43)", H, rH,
             "By = (I_{Np+1} kron Cy) Bbar; Qbar = I_{Np+1} kron Q (terminal weight Q too)"),
            ("G = 2 Ay^T Qbar By (2.43)", G, rG,
             "the cross term 2 z_0^T Ay^T Qbar By U has a factor 2; Ay = (I kron Cy) Abar"),
            ("D = -2 By^T Qbar", D, rD,
             "expanding (By U - r)^T Qbar (By U - r) gives the linear term -2 r^T Qbar By U"),
        ]:
            e = _rel_err(mine, ref)
            case(name, e <= TOL, f"max error {e:.1e} (tolerance {TOL:g})", hint)
        # Property: the quadratic in U is the tracking cost of the simulated prediction.
        worst = 0.0
        for _ in range(3):
            z0 = rng.normal(size=N)
            r = rng.normal(size=(p, Np + 1))
            U = rng.normal(size=(m, Np))
            Uv = U.T.reshape(-1)
            dJ = (_tracking_cost(A, B, Cy, Q, R, z0, U, r)
                  - _tracking_cost(A, B, Cy, Q, R, z0, np.zeros_like(U), r))
            quad = float(Uv @ H @ Uv + (G.T @ z0 + D @ r.T.reshape(-1)) @ Uv)
            worst = max(worst, abs(quad - dJ) / max(1.0, abs(dJ)))
        case("U^T H U + (G^T z_0 + D r)^T U equals J(U) - J(0) of (3.5)", worst <= TOL,
             f"max relative error {worst:.1e} (tolerance {TOL:g}) over 3 random (z_0, r, U)",
             "J sums (y_i - r_i)^T Q (y_i - r_i) for i = 0..Np and u_i^T R u_i for i < Np; "
             "r is stacked time-major, r = [r_0; r_1; ...]")

    return run_check("condensed_cost", body, verbose=verbose)
