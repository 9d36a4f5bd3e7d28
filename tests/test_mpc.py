"""Dense Koopman MPC (2.42)-(2.44) against independent formulations: the sparse problem
(2.39), the closed-form least-squares solution, the CVXPY path, and the simulated cost."""

import numpy as np
import pytest

import koopedu as ke
from koopedu.mpc import KoopmanMPC, MPCFailure, SparseMPC
from koopedu.mpc.condense import (
    condensed_cost,
    constraint_matrices,
    output_prediction_matrices,
    prediction_matrices,
    stack_reference,
    stack_weights,
)

TIGHT_CLARABEL = dict(tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)


def random_model(seed, N=6, m=2, n=3, rho=0.95):
    """A random stable predictor z+ = A z + B u, x = C z (the lift is the identity)."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(N, N))
    A *= rho / np.max(np.abs(np.linalg.eigvals(A)))
    B = rng.normal(size=(N, m))
    C = rng.normal(size=(n, N))
    return ke.KoopmanPredictor(A, B, C, ke.IdentityLift(N), dt=0.1), rng


def outputs(model, z0, U):
    """y_i = C z_i of the predictor from the lifted state z0 under U (m, T): (n, T+1)."""
    z, Y = z0, [model.C @ z0]
    for i in range(U.shape[1]):
        z = model.A @ z + model.B @ U[:, i]
        Y.append(model.C @ z)
    return np.array(Y).T


PROBLEM = dict(Q=np.diag([3.0, 1.0]), R=np.diag([0.1, 0.2]), QN=np.diag([5.0, 2.0]),
               u_min=[-0.3, -0.4], u_max=[0.5, 0.2], y_min=-0.5, y_max=0.4, output=[0, 2],
               constrained=[1])


# ----------------------------------------------------------------- condensing (2.44)
def test_prediction_matrices_reproduce_the_predictor():
    model, rng = random_model(0)
    Np = 7
    Abar, Bbar = prediction_matrices(model.A, model.B, Np)
    assert Abar.shape == (8 * 6, 6) and Bbar.shape == (8 * 6, 7 * 2)
    z0, U = rng.normal(size=6), rng.normal(size=(2, Np))
    Z = Abar @ z0 + Bbar @ U.T.reshape(-1)
    z = z0
    for i in range(Np + 1):
        np.testing.assert_allclose(Z[6 * i:6 * (i + 1)], z, atol=1e-12)
        if i < Np:
            z = model.A @ z + model.B @ U[:, i]
    # block lower-triangular: z_i does not depend on u_j for j >= i
    for i in range(Np + 1):
        assert np.all(Bbar[6 * i:6 * (i + 1), 2 * i:] == 0)


def test_condensed_cost_equals_the_simulated_cost():
    """U^T H U + (G^T z0 + D r)^T U differs from the cost (3.5) by a term free of U."""
    model, rng = random_model(1)
    Np, Cy = 5, model.C[[0, 2]]
    Q, R, QN = PROBLEM["Q"], PROBLEM["R"], PROBLEM["QN"]
    Abar, Bbar = prediction_matrices(model.A, model.B, Np)
    H, G, D = condensed_cost(Abar, Bbar, Cy, Q, R, QN, Np)
    assert H.shape == (10, 10) and G.shape == (6, 10) and D.shape == (10, 12)
    assert np.min(np.linalg.eigvalsh(H)) > 0
    z0, ref = rng.normal(size=6), rng.normal(size=(2, Np + 1))
    r = stack_reference(ref, 2, Np)

    def simulated(U):
        Y = outputs(model, z0, U)[[0, 2]]
        E = Y - ref
        return (sum(E[:, i] @ Q @ E[:, i] + U[:, i] @ R @ U[:, i] for i in range(Np))
                + E[:, Np] @ QN @ E[:, Np])

    def dense(U):
        v = U.T.reshape(-1)
        return v @ H @ v + (G.T @ z0 + D @ r) @ v

    U1, U2 = rng.normal(size=(2, Np)), rng.normal(size=(2, Np))
    assert simulated(U1) - dense(U1) == pytest.approx(simulated(U2) - dense(U2), rel=1e-10)


def test_constraint_matrices_encode_the_bounds():
    model, rng = random_model(2)
    Np, Cc = 4, model.C[[1]]
    Abar, Bbar = prediction_matrices(model.A, model.B, Np)
    L, M, c = constraint_matrices(Abar, Bbar, Cc, Np, u_min=-1.0, u_max=2.0, y_max=0.5)
    assert L.shape == (2 * 2 * Np + Np, 2 * Np) and M.shape == (L.shape[0], 6)
    z0 = rng.normal(size=6)
    Ay, By = output_prediction_matrices(Abar, Bbar, Cc, Np)
    for _ in range(20):
        U = rng.uniform(-1.5, 2.5, size=2 * Np)
        y = (Ay @ z0 + By @ U)[1:]                       # y_1 ... y_Np
        inside = np.all(U >= -1) and np.all(U <= 2) and np.all(y <= 0.5)
        assert bool(np.all(L @ U + M @ z0 <= c)) == inside


def test_constraint_matrices_block_order_is_the_documented_one():
    """Rows grouped by bound, each block time-major: [u <= u_max; -u <= -u_min] for
    i = 0..Np-1, then [y <= y_max; -y <= -y_min] for i = 1..Np (y_0 left out)."""
    model, _ = random_model(12)
    Np, m, Cc = 3, 2, model.C[[0, 1]]
    Abar, Bbar = prediction_matrices(model.A, model.B, Np)
    u_min, u_max = np.array([-1.0, -2.0]), np.array([3.0, 4.0])
    y_min, y_max = np.array([-5.0, -6.0]), np.array([7.0, 8.0])
    L, M, c = constraint_matrices(Abar, Bbar, Cc, Np, u_min=u_min, u_max=u_max, y_min=y_min,
                                  y_max=y_max)
    nu, ny = m * Np, 2 * Np
    assert L.shape == (2 * nu + 2 * ny, nu) and M.shape == (L.shape[0], 6)
    np.testing.assert_array_equal(c, np.concatenate([np.tile(u_max, Np), np.tile(-u_min, Np),
                                                     np.tile(y_max, Np), np.tile(-y_min, Np)]))
    np.testing.assert_array_equal(L[:nu], np.eye(nu))
    np.testing.assert_array_equal(L[nu:2 * nu], -np.eye(nu))
    assert np.all(M[:2 * nu] == 0)
    Ay, By = output_prediction_matrices(Abar, Bbar, Cc, Np)
    np.testing.assert_allclose(L[2 * nu:2 * nu + ny], By[2:])
    np.testing.assert_allclose(M[2 * nu:2 * nu + ny], Ay[2:])
    np.testing.assert_allclose(L[2 * nu + ny:], -By[2:])
    np.testing.assert_allclose(M[2 * nu + ny:], -Ay[2:])


def test_stack_weights_blocks():
    Qbar, Rbar = stack_weights(np.eye(2), 3 * np.eye(1), 7 * np.eye(2), 3)
    assert np.allclose(np.diag(Qbar), [1, 1, 1, 1, 1, 1, 7, 7])
    assert np.allclose(Rbar, 3 * np.eye(3))


def test_unstable_predictor_names_the_ridge():
    with pytest.raises(ValueError, match="ridge"):
        prediction_matrices(1e3 * np.eye(3), np.ones((3, 1)), 200)
    model = ke.KoopmanPredictor(50 * np.eye(2), np.ones((2, 1)), np.eye(2), ke.IdentityLift(2))
    with pytest.raises(ValueError, match="ridge"):
        KoopmanMPC(model, horizon=300, Q=1.0, R=1.0)


# ----------------------------------------------------------------- dense vs sparse
@pytest.mark.parametrize("seed", [3, 4, 5, 6])
@pytest.mark.parametrize("soft", [True, False])
def test_dense_and_sparse_give_the_same_first_input(seed, soft):
    model, rng = random_model(seed)
    Np = 8
    dense = KoopmanMPC(model, Np, soft=soft, **PROBLEM)
    sparse = SparseMPC(model, Np, soft=soft, solver_options=TIGHT_CLARABEL, **PROBLEM)
    z0 = 0.1 * rng.normal(size=6)
    ref = 2.0 * rng.normal(size=(2, Np + 1))
    u_dense = dense.control_from(z0, ref)
    u_sparse = sparse.control_from(z0, ref)
    np.testing.assert_allclose(u_dense, u_sparse, atol=1e-5)
    np.testing.assert_allclose(dense.last.u, sparse.last.u, atol=1e-5)
    np.testing.assert_allclose(dense.last.cost, sparse.last.cost, rtol=1e-6)
    # the bounds are really active, so this compares constrained solutions
    U = dense.last.u
    n_active = np.sum(np.isclose(U, np.array(PROBLEM["u_min"])[:, None], atol=1e-7)
                      | np.isclose(U, np.array(PROBLEM["u_max"])[:, None], atol=1e-7))
    assert n_active >= 1
    assert np.all(U >= np.array(PROBLEM["u_min"])[:, None])
    assert np.all(U <= np.array(PROBLEM["u_max"])[:, None])


def test_soft_output_bound_becomes_a_slack_when_violated():
    """From a state far outside the output bound the hard problem is infeasible, the soft
    one solves and reports the violation in its slack (same in both forms)."""
    model, rng = random_model(7)
    Np = 8
    z0 = 5.0 * rng.normal(size=6)
    ref = np.zeros((2, Np + 1))
    kw = dict(PROBLEM, y_min=-0.01, y_max=0.01)
    dense = KoopmanMPC(model, Np, **kw)
    sparse = SparseMPC(model, Np, solver_options=TIGHT_CLARABEL, **kw)
    np.testing.assert_allclose(dense.control_from(z0, ref), sparse.control_from(z0, ref),
                               atol=1e-5)
    assert dense.last.ok and dense.last.slack.shape == (1, Np)
    assert np.max(dense.last.slack) > 1e-3
    np.testing.assert_allclose(dense.last.slack, sparse.last.slack, atol=1e-5)
    hard = KoopmanMPC(model, Np, soft=False, **kw)
    with pytest.raises(MPCFailure):
        hard.control_from(z0, ref)


# ----------------------------------------------------------------- closed form
def test_unconstrained_dense_solution_is_the_least_squares_solution():
    """Without bounds (3.5) is a linear least-squares problem in U:
    min || [Qbar^(1/2) By; Rbar^(1/2)] U - [Qbar^(1/2) (r - Ay z0); 0] ||^2."""
    model, rng = random_model(8)
    Np = 10
    Q, R, QN = PROBLEM["Q"], PROBLEM["R"], PROBLEM["QN"]
    mpc = KoopmanMPC(model, Np, Q=Q, R=R, QN=QN, output=[0, 2])
    z0, ref = rng.normal(size=6), rng.normal(size=(2, Np + 1))
    mpc.control_from(z0, ref)
    # independent construction: simulate unit inputs to get By column by column
    Y0 = outputs(model, z0, np.zeros((2, Np)))[[0, 2]]
    cols = []
    for j in range(2 * Np):
        E = np.zeros(2 * Np)
        E[j] = 1.0
        Yj = outputs(model, np.zeros(6), E.reshape(Np, 2).T)[[0, 2]]
        cols.append(Yj.T.reshape(-1))
    By = np.array(cols).T
    w = np.concatenate([np.tile(np.sqrt(np.diag(Q)), Np), np.sqrt(np.diag(QN))])
    lhs = np.vstack([w[:, None] * By, np.kron(np.eye(Np), np.sqrt(R))])
    rhs = np.concatenate([w * (ref - Y0).T.reshape(-1), np.zeros(2 * Np)])
    U_ls = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    np.testing.assert_allclose(mpc.last.u.T.reshape(-1), U_ls, atol=1e-8)
    np.testing.assert_allclose(mpc.last.y_pred, Y0 + (By @ U_ls).reshape(Np + 1, 2).T,
                               atol=1e-8)


# ----------------------------------------------------------------- CVXPY vs direct
@pytest.mark.parametrize("soft", [True, False])
def test_cvxpy_and_direct_paths_agree(soft):
    model, rng = random_model(9)
    Np = 8
    ctrls = [KoopmanMPC(model, Np, soft=soft, path="direct", solver="daqp", **PROBLEM),
             KoopmanMPC(model, Np, soft=soft, path="direct", solver="osqp", **PROBLEM),
             KoopmanMPC(model, Np, soft=soft, path="cvxpy", **PROBLEM),
             KoopmanMPC(model, Np, soft=soft, path="cvxpy", solver="CLARABEL",
                        solver_options=TIGHT_CLARABEL, **PROBLEM)]
    for _ in range(3):                                   # warm-started repeated solves
        z0, ref = 0.1 * rng.normal(size=6), 2.0 * rng.normal(size=(2, Np + 1))
        us = [c.control_from(z0, ref) for c in ctrls]
        for c in ctrls:
            assert c.last.ok, c.last.status
        for u, c in zip(us[1:], ctrls[1:], strict=True):
            np.testing.assert_allclose(u, us[0], atol=1e-5, err_msg=repr(c))


def test_input_box_only_warm_solves_agree_with_the_sparse_form():
    """Without output rows the direct DAQP path updates only the linear term between
    solves; repeated warm solves from new states must still match the sparse problem."""
    model, rng = random_model(13)
    Np = 8
    kw = {k: PROBLEM[k] for k in ("Q", "R", "QN", "u_min", "u_max", "output")}
    dense = KoopmanMPC(model, Np, **kw)
    sparse = SparseMPC(model, Np, solver_options=TIGHT_CLARABEL, **kw)
    for _ in range(4):
        z0, ref = 0.1 * rng.normal(size=6), 2.0 * rng.normal(size=(2, Np + 1))
        dense.control_from(z0, ref)
        sparse.control_from(z0, ref)
        np.testing.assert_allclose(dense.last.u, sparse.last.u, atol=1e-5)
    lo, hi = np.array(kw["u_min"])[:, None], np.array(kw["u_max"])[:, None]
    assert np.any(np.isclose(dense.last.u, lo) | np.isclose(dense.last.u, hi))   # box active


def test_control_lifts_the_state_and_records_the_solve():
    model, rng = random_model(10)
    mpc = KoopmanMPC(model, 6, **PROBLEM)
    x = 0.2 * rng.normal(size=6)
    u0 = mpc.control(x, [0.1, -0.2])                      # (p,) reference held constant
    assert u0.shape == (2,)
    sol = mpc.last
    assert sol.u.shape == (2, 6) and sol.y_pred.shape == (2, 7)
    assert sol.status == "solved" and sol.ok and not sol.fallback and sol.solve_time > 0
    np.testing.assert_allclose(sol.u0, u0)
    np.testing.assert_allclose(sol.y_pred[:, 0], model.C[[0, 2]] @ x)
    assert np.isfinite(sol.cost)


# ----------------------------------------------------------------- failures
def infeasible_setup(**kw):
    """|u| <= 0.01 cannot move y_1 = C z_1 of a state far from the hard bound y <= -5."""
    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    B = np.array([[0.0], [0.1]])
    model = ke.KoopmanPredictor(A, B, np.eye(2), ke.IdentityLift(2), dt=0.1)
    return KoopmanMPC(model, 5, Q=1.0, R=1.0, u_min=-0.01, u_max=0.01, y_max=-5.0,
                      output=[0], soft=False, **kw)


@pytest.mark.parametrize("path,solver", [("direct", "daqp"), ("direct", "osqp"),
                                         ("cvxpy", None)])
def test_infeasible_hard_problem_reports_its_status(path, solver):
    mpc = infeasible_setup(path=path, solver=solver)
    with pytest.raises(MPCFailure, match="infeasible") as err:
        mpc.control(np.zeros(2), [0.0])
    assert not err.value.solution.ok
    assert "infeasible" in err.value.solution.status
    assert np.all(np.isnan(err.value.solution.u))        # no garbage input
    fb = infeasible_setup(path=path, solver=solver, on_failure="fallback")
    u0 = fb.control(np.zeros(2), [0.0])
    assert fb.last.fallback and not fb.last.ok and "infeasible" in fb.last.status
    np.testing.assert_allclose(u0, [0.0])                 # no previous plan: zero input
    # the soft version of the same problem is always solvable
    soft = KoopmanMPC(fb.model, 5, Q=1.0, R=1.0, u_min=-0.01, u_max=0.01, y_max=-5.0,
                      output=[0], path=path, solver=solver)
    soft.control(np.zeros(2), [0.0])
    assert soft.last.ok and np.all(soft.last.slack[0] > 4.9)   # every step, by its own slack


# ----------------------------------------------------------------- argument checks
def test_bad_arguments_raise_value_error():
    model, _ = random_model(11)
    ok = dict(Q=1.0, R=1.0, output=[0])
    with pytest.raises(ValueError, match="horizon"):
        KoopmanMPC(model, 0, **ok)
    with pytest.raises(ValueError, match="u_min"):
        KoopmanMPC(model, 5, u_min=1.0, u_max=-1.0, **ok)
    with pytest.raises(ValueError, match="y_min"):
        KoopmanMPC(model, 5, y_min=1.0, y_max=0.0, **ok)
    with pytest.raises(ValueError, match="`Q`.*positive semidefinite"):
        KoopmanMPC(model, 5, Q=-1.0, R=1.0)
    with pytest.raises(ValueError, match="`Q`"):
        KoopmanMPC(model, 5, Q=np.array([[1.0, 2.0], [2.0, 1.0]]), R=1.0, output=[0, 1])
    with pytest.raises(ValueError, match="`R`"):
        KoopmanMPC(model, 5, Q=1.0, R=np.ones((3, 3)))
    with pytest.raises(ValueError, match="output"):
        KoopmanMPC(model, 5, Q=1.0, R=1.0, output=[7])
    with pytest.raises(ValueError, match="solver"):
        KoopmanMPC(model, 5, solver="qpoases", **ok)
    with pytest.raises(ValueError, match="path"):
        KoopmanMPC(model, 5, path="sparse", **ok)
    with pytest.raises(ValueError, match="on_failure"):
        KoopmanMPC(model, 5, on_failure="ignore", **ok)
    for solver in ("daqp", "osqp"):                       # DAQP alone would ignore it
        with pytest.raises(ValueError, match="bogus"):
            KoopmanMPC(model, 5, solver=solver, solver_options={"bogus": 1}, **ok)
    for bad in (float("nan"), -1.0):                      # NaN must not slip past `< 0`
        with pytest.raises(ValueError, match="soft_linear"):
            KoopmanMPC(model, 5, y_max=1.0, soft_linear=bad, **ok)
    with pytest.raises(ValueError, match="model"):
        KoopmanMPC(object(), 5, **ok)
    with pytest.raises(TypeError):
        KoopmanMPC(model, 5, Qn=1.0, **ok)                # misspelt keyword
    mpc = KoopmanMPC(model, 5, **ok)
    with pytest.raises(ValueError, match="y_ref"):
        mpc.control(np.zeros(6), np.zeros((1, 4)))        # wrong horizon length
    with pytest.raises(ValueError, match="y_ref"):
        mpc.control(np.zeros(6), np.zeros((2, 6)))        # wrong number of outputs
    with pytest.raises(ValueError, match="x"):
        mpc.control(np.zeros((6, 2)), [0.0])
    with pytest.raises(ValueError, match="z0"):
        mpc.control_from(np.zeros(5), [0.0])


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_hard_output_bound_on_a_double_integrator(solver):
    """y_1 of a double integrator cannot be moved by u_0 (a zero row of the condensed
    constraints); the hard bound is met from step 2 on, as in the sparse form."""
    A = np.array([[1.0, 0.1], [0.0, 1.0]])
    model = ke.KoopmanPredictor(A, np.array([[0.0], [0.1]]), np.eye(2), ke.IdentityLift(2))
    kw = dict(Q=10.0, R=0.01, u_min=-2.0, u_max=2.0, y_max=0.3, output=[0], soft=False)
    dense = KoopmanMPC(model, 12, solver=solver, **kw)
    sparse = SparseMPC(model, 12, solver_options=TIGHT_CLARABEL, **kw)
    z0 = np.array([0.0, 1.0])                         # moving towards the bound
    np.testing.assert_allclose(dense.control_from(z0, [1.0]), sparse.control_from(z0, [1.0]),
                               atol=1e-5)
    assert dense.last.ok
    assert np.max(dense.last.y_pred[0, 1:]) <= 0.3 + 1e-6
    assert np.max(dense.last.y_pred[0, 1:]) >= 0.3 - 1e-6   # the bound is active
