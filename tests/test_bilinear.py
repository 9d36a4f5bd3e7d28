"""Bilinear lifts: the fit z+ = A z + B u + sum_j u_j H_j z
(koopedu.bilinear, ke.edmd(..., bilinear=True)) and its MPC, one QP per step
(koopedu.mpc.bilinear)."""

import numpy as np
import pytest

import koopedu as ke
from koopedu.bilinear import bilinear_normal_equations
from koopedu.systems import DiscreteSystem, ops

DT = 0.1


def random_bilinear(seed, n=3, m=2):
    rng = np.random.default_rng(seed)
    A = 0.9 * np.linalg.qr(rng.normal(size=(n, n)))[0]
    B = rng.normal(size=(n, m))
    H = 0.3 * rng.normal(size=(m, n, n))
    return A, B, H


def bilinear_map(A, B, H):
    """x+ = A x + B u + sum_j u_j H_j x, written entry by entry so that the same map is
    numpy and CasADi (a DiscreteSystem with exact Jacobians for IPOPT)."""
    n, m = B.shape

    def F(x, u):
        return ops.vstack([
            sum(A[i, k] * x[k] for k in range(n)) + sum(B[i, j] * u[j] for j in range(m))
            + sum(H[j, i, k] * u[j] * x[k] for j in range(m) for k in range(n))
            for i in range(n)])

    return DiscreteSystem(F, n, m, dt=DT)


def bilinear_data(A, B, H, seed=1, n_traj=30, n_steps=20):
    rng = np.random.default_rng(seed)
    n, m = B.shape
    plant = bilinear_map(A, B, H)
    return ke.collect(plant, rng.uniform(-1, 1, (n, n_traj)),
                      rng.uniform(-1, 1, (m, n_traj, n_steps)), DT)


# ---------------------------------------------------------------- the fit
def test_bilinear_edmd_recovers_an_exactly_bilinear_system():
    """Must show: the fit recovers A, B and H of an exactly bilinear system to 1e-8."""
    A, B, H = random_bilinear(0)
    data = bilinear_data(A, B, H)
    model = ke.edmd(data, ke.IdentityLift(3), bilinear=True)
    assert isinstance(model, ke.BilinearPredictor)
    assert model.H.shape == (2, 3, 3) and model.A.shape == (3, 3) and model.B.shape == (3, 2)
    assert np.max(np.abs(model.A - A)) < 1e-8
    assert np.max(np.abs(model.B - B)) < 1e-8
    assert np.max(np.abs(model.H - H)) < 1e-8
    assert np.array_equal(model.C, np.eye(3)) and model.dt == DT


class Square(ke.Lift):
    """psi(x) = (x1, x2, x1^2)."""

    def __init__(self):
        self.n_states = 2
        self._freeze()

    def features(self, X):
        return X[:1] ** 2


def test_a_control_affine_system_is_exactly_bilinear_in_its_lift_and_not_linear():
    """x1+ = 0.9 x1, x2+ = 0.8 x2 + 0.5 x1^2 + u x1^2 (control-affine, input gain x1^2):
    with psi = (x1, x2, x1^2), (x1^2)+ = 0.81 x1^2 and x2+ = 0.8 x2 + 0.5 psi_3 + u psi_3,
    so the lifted system is exactly bilinear (H_1 = e_2 e_3^T) and no z+ = A z + B u on the
    same dictionary is exact (the module notes)."""
    plant = DiscreteSystem(lambda x, u: ops.vstack([0.9 * x[0],
                                                    0.8 * x[1] + (0.5 + u[0]) * x[0] ** 2]),
                           2, 1, dt=DT)
    rng = np.random.default_rng(2)
    data = ke.collect(plant, rng.uniform(-1, 1, (2, 20)), rng.uniform(-1, 1, (1, 20, 10)), DT)
    model = ke.edmd(data, Square(), bilinear=True)
    H = np.zeros((1, 3, 3))
    H[0, 1, 2] = 1.0
    A = np.array([[0.9, 0, 0], [0, 0.8, 0.5], [0, 0, 0.81]])
    assert np.max(np.abs(model.H - H)) < 1e-8 and np.max(np.abs(model.A - A)) < 1e-8
    assert np.max(np.abs(model.B)) < 1e-8
    x0s, Us = rng.uniform(-1, 1, (2, 5)), rng.uniform(-1, 1, (1, 5, 30))
    truth = plant.simulate(x0s, Us)
    assert np.max(np.abs(model.simulate(x0s, Us) - truth)) < 1e-8
    linear = ke.edmd(data, Square())
    assert np.max(np.abs(linear.simulate(x0s, Us) - truth)) > 1e-2


def test_on_a_linear_system_the_bilinear_terms_vanish_to_round_off():
    rng = np.random.default_rng(3)
    A, B, _ = random_bilinear(3)
    X, U = rng.normal(size=(3, 200)), rng.normal(size=(2, 200))
    data = ke.Snapshots(X, A @ X + B @ U, U, dt=DT)
    model = ke.edmd(data, ke.IdentityLift(3), bilinear=True)
    linear = ke.edmd(data, ke.IdentityLift(3))
    assert np.max(np.abs(model.H)) < 1e-12
    assert np.max(np.abs(model.A - linear.A)) < 1e-12
    assert np.max(np.abs(model.B - linear.B)) < 1e-12


def test_the_ridge_is_the_one_of_edmd_on_the_wider_regressor():
    """[A B H] = Z+ W^T (W W^T / K + ridge I)^-1 / K with W = [Z; U; u_1 Z; ...]."""
    A, B, H = random_bilinear(4)
    data = bilinear_data(A, B, H, n_traj=5, n_steps=8)
    ridge = 0.3
    model = ke.edmd(data, ke.IdentityLift(3), ridge=ridge, bilinear=True)
    Z, U, K = data.X, data.U, data.n_samples
    W = np.vstack([Z, U, U[0] * Z, U[1] * Z])
    M = (data.Y @ W.T / K) @ np.linalg.inv(W @ W.T / K + ridge * np.eye(W.shape[0]))
    assert np.max(np.abs(model.A - M[:, :3])) < 1e-12
    assert np.max(np.abs(model.B - M[:, 3:5])) < 1e-12
    assert np.max(np.abs(model.H[0] - M[:, 5:8])) < 1e-12
    assert np.max(np.abs(model.H[1] - M[:, 8:11])) < 1e-12
    assert model.info["ridge"] == ridge and model.info["n_samples"] == K
    G, V = bilinear_normal_equations(data, ke.IdentityLift(3))
    assert G.shape == (11, 11) and V.shape == (3, 11)


def test_free_runs_of_the_fitted_model_follow_the_plant_in_every_shape():
    A, B, H = random_bilinear(5)
    plant = bilinear_map(A, B, H)
    model = ke.edmd(bilinear_data(A, B, H), ke.IdentityLift(3), bilinear=True)
    rng = np.random.default_rng(6)
    x0s, Us = rng.uniform(-1, 1, (3, 4)), rng.uniform(-0.5, 0.5, (2, 4, 7))
    batch = model.simulate(x0s, Us)
    assert batch.shape == (3, 4, 8)
    assert np.max(np.abs(batch - plant.simulate(x0s, Us))) < 1e-8
    one = model.simulate(x0s[:, 1], Us[:, 1])
    assert one.shape == (3, 8) and np.allclose(one, batch[:, 1], atol=1e-14)
    z = model.lift(x0s[:, 0])
    assert np.allclose(model.step(z, Us[:, 0, 0]),
                       model.state_matrix(Us[:, 0, 0]) @ z + model.B @ Us[:, 0, 0])
    assert np.allclose(model.step(z, Us[:, 0, 0]),
                       model.A @ z + model.input_matrix(z) @ Us[:, 0, 0])
    assert "BilinearPredictor(N=3, n=3, m=2" in repr(model)
    with pytest.raises(ValueError, match="read-only"):
        model.H[0, 0, 0] = 1.0


@pytest.mark.parametrize(("call", "name"), [
    (lambda d, lift: ke.edmd(d.X, lift, bilinear=True), "`data`"),
    (lambda d, lift: ke.edmd(d, "psi", bilinear=True), "`lift`"),
    (lambda d, lift: ke.edmd(d, ke.IdentityLift(2), bilinear=True), "`lift`"),
    (lambda d, lift: ke.edmd(d, lift, ridge=-1.0, bilinear=True), "`ridge`"),
    (lambda d, lift: ke.edmd(d, lift, spectral_tol=np.nan, bilinear=True), "`spectral_tol`"),
    (lambda d, lift: ke.edmd(ke.Snapshots(d.X, d.Y), lift, bilinear=True), "`data`"),
])
def test_bad_inputs_of_the_fit_name_the_argument(call, name):
    A, B, H = random_bilinear(7)
    data = bilinear_data(A, B, H, n_traj=3, n_steps=5)
    with pytest.raises(ValueError, match=name):
        call(data, ke.IdentityLift(3))


def test_bilinear_must_be_a_bool():
    A, B, H = random_bilinear(7)
    with pytest.raises(TypeError, match="`bilinear`"):
        ke.edmd(bilinear_data(A, B, H, n_traj=3, n_steps=5), ke.IdentityLift(3), bilinear="yes")


def test_too_few_samples_warn():
    A, B, H = random_bilinear(7)
    data = bilinear_data(A, B, H, n_traj=1, n_steps=5)       # 5 < 3 + 2 + 6 unknowns
    with pytest.warns(UserWarning, match="fewer than the N \\+ m \\+ m N = 11"):
        ke.edmd(data, ke.IdentityLift(3), bilinear=True, ridge=1e-6)


@pytest.mark.parametrize(("kwargs", "name"), [
    (dict(H=np.zeros((2, 3, 3))), "`H`"),
    (dict(H=np.zeros((1, 3))), "`H`"),
    (dict(B=np.zeros((3, 0)), H=np.zeros((0, 3, 3))), "`B`"),
    (dict(C=np.zeros((3, 2))), "`C`"),
    (dict(A=np.zeros((3, 2))), "`A`"),
    (dict(lift=ke.IdentityLift(2)), "`lift`"),
    (dict(dt=-1.0), "`dt`"),
])
def test_bad_predictor_arrays_name_the_argument(kwargs, name):
    parts = dict(A=np.eye(3), B=np.ones((3, 1)), H=np.zeros((1, 3, 3)), C=np.eye(3),
                 lift=ke.IdentityLift(3), dt=DT)
    parts.update(kwargs)
    with pytest.raises(ValueError, match=name):
        ke.BilinearPredictor(**parts)


def test_bad_simulate_arguments_name_them():
    model = ke.BilinearPredictor(np.eye(3), np.ones((3, 2)), np.zeros((2, 3, 3)), np.eye(3),
                                 ke.IdentityLift(3))
    with pytest.raises(ValueError, match="`x0`"):
        model.simulate(np.zeros(2), np.zeros((2, 4)))
    with pytest.raises(ValueError, match="`U`"):
        model.simulate(np.zeros(3), np.zeros((1, 4)))
    with pytest.raises(ValueError, match="`U`"):
        model.simulate(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="`u`"):
        model.state_matrix(np.zeros(3))
    with pytest.raises(ValueError, match="`z`"):
        model.input_matrix(np.zeros(2))


# ---------------------------------------------------------------- the MPC
def small_plant():
    """x1+ = x1 + 0.1 x2, x2+ = 0.9 x2 + (0.1 + 0.3 x1) u: the input's gain grows with x1."""
    A = np.array([[1.0, 0.1], [0.0, 0.9]])
    B = np.array([[0.0], [0.1]])
    H = np.array([[[0.0, 0.0], [0.3, 0.0]]])
    return A, B, H


def small_model():
    A, B, H = small_plant()
    return ke.BilinearPredictor(A, B, H, np.eye(2), ke.IdentityLift(2), dt=DT)


TRACK = dict(Q=10.0, R=0.01, u_min=-1.0, u_max=1.0, output=[0])


def test_the_linearization_is_exact_at_the_plan_and_has_its_jacobian():
    mpc = ke.BilinearMPC(small_model(), horizon=6, **TRACK)
    rng = np.random.default_rng(8)
    z0, Ubar = rng.normal(size=2), rng.uniform(-1, 1, (1, 6))
    F, M = mpc.linearization(z0, Ubar)
    assert F.shape == (7, 1) and M.shape == (7, 1, 6)
    Y = lambda U: mpc._predict_outputs(z0, U)[0]                    # noqa: E731
    assert np.max(np.abs(F[:, 0] + M[:, 0] @ Ubar[0] - Y(Ubar))) < 1e-14
    h = 1e-6
    J = np.column_stack([(Y(Ubar + h * e[None]) - Y(Ubar - h * e[None])) / (2 * h)
                         for e in np.eye(6)])
    assert np.max(np.abs(J - M[:, 0])) < 1e-8
    assert np.all(np.triu(M[:, 0], 0)[:6] == 0)                    # y_i sees only u_j, j < i


@pytest.mark.parametrize("bounds", [{}, dict(y_min=-0.2, y_max=0.45),
                                    dict(y_max=0.45, soft=False),
                                    dict(y_max=0.3, constrained=[1]),
                                    dict(y_max=[0.45, 0.3], constrained=[0, 1], QN=50.0)])
def test_on_a_linear_model_it_is_the_dense_koopman_mpc(bounds):
    """H = 0: the linearization is the model, so the QP is KoopmanMPC's (2.42)."""
    A, B, _ = small_plant()
    lin = ke.KoopmanPredictor(A, B, np.eye(2), ke.IdentityLift(2), dt=DT)
    bil = ke.BilinearPredictor(A, B, np.zeros((1, 2, 2)), np.eye(2), ke.IdentityLift(2), dt=DT)
    kw = {**TRACK, **bounds}
    ref = np.full((1, 13), 0.5)
    for x in ([0.0, 0.0], [0.3, 0.4], [-0.1, 1.0]):
        u_lin = ke.KoopmanMPC(lin, horizon=12, **kw).control(np.array(x), ref)
        mpc = ke.BilinearMPC(bil, horizon=12, **kw)
        u_bil = mpc.control(np.array(x), ref)
        assert np.max(np.abs(u_bil - u_lin)) < 1e-7
        assert mpc.n_linearizations == 1


def test_iterated_to_convergence_it_equals_ipopt_on_the_bilinear_problem():
    """The fixed point of the re-linearization is a KKT point of the bilinear problem: the
    first input equals IPOPT's on the same problem (NonlinearMPC on the exact bilinear map,
    which is the same cost, bounds and model)."""
    A, B, H = small_plant()
    plant = bilinear_map(A, B, H)
    Np = 15
    mpc = ke.BilinearMPC(small_model(), horizon=Np, iterations=100, tol=1e-11, **TRACK)
    nmpc = ke.NonlinearMPC(plant, DT, horizon=Np, **TRACK)
    ref = np.full((1, Np + 1), 0.6)
    for x in ([0.0, 0.0], [0.5, -0.5], [-0.3, 0.2]):
        mpc.reset(), nmpc.reset(np.array(x))
        u_b = mpc.control(np.array(x), ref)
        u_n = nmpc.control(np.array(x), ref)
        assert 1 < mpc.n_linearizations < 100                        # converged
        assert np.max(np.abs(mpc.last.u - nmpc.last.u)) < 1e-5
        assert abs(u_b[0] - u_n[0]) < 1e-6
        assert mpc.last.cost == pytest.approx(nmpc.last.cost, rel=1e-7, abs=1e-9)


def test_one_qp_per_step_tracks_the_reference_in_closed_loop():
    A, B, H = small_plant()
    plant = bilinear_map(A, B, H)
    mpc = ke.BilinearMPC(small_model(), horizon=20, **TRACK)
    assert isinstance(mpc, ke.Controller) and isinstance(mpc, ke.mpc.PredictiveController)
    assert (mpc.n_states, mpc.n_inputs, mpc.n_outputs, mpc.horizon, mpc.dt) == (2, 1, 1, 20, DT)
    t = np.arange(121)
    ref = np.where(t < 60, 0.5, -0.2)[None, :]   # x1 = -1/3 would cancel the gain
    run = ke.closed_loop(plant, mpc, np.zeros(2), ref, 120, DT, progress=False)
    assert run.ok.all() and np.all(np.abs(run.u) <= 1 + 1e-12)
    assert abs(run.x[0, 39] - 0.5) < 1e-3 and abs(run.x[0, -1] + 0.2) < 1e-3   # (Np = 20 previews)
    # the QP per step is a linearization: iterating it to convergence changes little
    full = ke.BilinearMPC(small_model(), horizon=20, iterations=50, tol=1e-10, **TRACK)
    run_full = ke.closed_loop(plant, full, np.zeros(2), ref, 120, DT, progress=False)
    assert abs(run.rmse() - run_full.rmse()) < 0.02 * run_full.rmse()
    # the model is exact, so the open-loop mode (never re-initialized) is the same run
    mpc.reset()
    run_open = ke.closed_loop(plant, mpc, np.zeros(2), ref, 120, DT, reinit_every=None,
                              progress=False)
    assert np.max(np.abs(run_open.x - run.x)) < 1e-9


def test_the_soft_output_bound_is_held_in_closed_loop():
    A, B, H = small_plant()
    plant = bilinear_map(A, B, H)
    mpc = ke.BilinearMPC(small_model(), horizon=20, y_max=0.4, **TRACK)
    run = ke.closed_loop(plant, mpc, np.zeros(2), np.full((1, 81), 0.5), 80, DT,
                         progress=False)
    assert run.ok.all() and np.max(run.x[0]) < 0.4 + 1e-6
    assert abs(run.x[0, -1] - 0.4) < 1e-3                           # pressed against it


def test_a_failed_solve_falls_back_to_the_shifted_plan():
    mpc = ke.BilinearMPC(small_model(), horizon=5, y_min=0.5, soft=False,
                         on_failure="fallback", **TRACK)
    u = mpc.control(np.array([0.0, 0.0]), [0.5])                     # y_1 = 0 < 0.5: infeasible
    assert not mpc.last.ok and mpc.last.fallback and u.tolist() == [0.0]
    mpc = ke.BilinearMPC(small_model(), horizon=5, y_min=0.5, soft=False, **TRACK)
    with pytest.raises(ke.MPCFailure):
        mpc.control(np.array([0.0, 0.0]), [0.5])


@pytest.mark.parametrize(("kwargs", "name"), [
    (dict(iterations=0), "`iterations`"),
    (dict(tol=-1.0), "`tol`"),
    (dict(solver_options={"no_such_key": 1}), "`solver_options`"),
    (dict(horizon=0), "`horizon`"),
    (dict(on_failure="retry"), "`on_failure`"),
])
def test_bad_mpc_arguments_name_them(kwargs, name):
    kw = dict(horizon=5, **TRACK)
    kw.update(kwargs)
    with pytest.raises(ValueError, match=name):
        ke.BilinearMPC(small_model(), **kw)


def test_a_linear_predictor_is_not_a_bilinear_model():
    A, B, _ = small_plant()
    with pytest.raises(ValueError, match="`model` must be a BilinearPredictor"):
        ke.BilinearMPC(ke.KoopmanPredictor(A, B, np.eye(2), ke.IdentityLift(2)), 5, **TRACK)


def test_the_controller_rejects_a_wrong_state_and_reference():
    mpc = ke.BilinearMPC(small_model(), horizon=5, **TRACK)
    with pytest.raises(ValueError, match="`x` must be a plant state of shape"):
        mpc.control(np.zeros(3), [0.5])
    with pytest.raises(ValueError, match="`y_ref`"):
        mpc.control(np.zeros(2), np.zeros((2, 6)))


def test_the_normal_equations_of_trajectories_equal_those_of_loose_snapshots():
    """Whole trajectories lift each state once; the same numbers as the columns taken one
    by one (Snapshots without n_traj)."""
    A, B, H = random_bilinear(9)
    data = bilinear_data(A, B, H, n_traj=4, n_steps=6)
    assert data.n_traj == 4
    loose = ke.Snapshots(data.X, data.Y, data.U, dt=DT)
    lift = ke.RBFLift(np.random.default_rng(0).uniform(-1, 1, (3, 5)), kind="thin_plate")
    G1, V1 = bilinear_normal_equations(data, lift)
    G2, V2 = bilinear_normal_equations(loose, lift)
    assert np.allclose(G1, G2, rtol=1e-13, atol=1e-15) and np.allclose(V1, V2, rtol=1e-13,
                                                                        atol=1e-15)


def test_free_run_errors_score_a_bilinear_predictor():
    A, B, H = random_bilinear(10)
    plant = bilinear_map(A, B, H)
    model = ke.edmd(bilinear_data(A, B, H), ke.IdentityLift(3), bilinear=True)
    rng = np.random.default_rng(11)
    x0s, Us = rng.uniform(-1, 1, (3, 4)), rng.uniform(-0.5, 0.5, (2, 4, 6))
    err = ke.free_run_errors(model, plant.simulate(x0s, Us), Us)
    assert err.relative_error < 1e-9 and err.rmse.shape == (3, 4)


def test_where_the_input_gain_changes_sign_only_the_bilinear_model_tracks():
    """x2+ = 0.9 x2 + (0.1 + 0.3 x1) u: below x1 = -1/3 the input pushes the other way.
    EDMD's z+ = A z + B u averages the gain into one positive B, and its MPC drives the
    plant away at the reference -0.6; the bilinear model has the gain right and its MPC
    (one QP per step) tracks as well as IPOPT on the true model."""
    A, B, H = small_plant()
    plant = bilinear_map(A, B, H)
    rng = np.random.default_rng(0)
    data = ke.collect(plant, rng.uniform(-1, 1, (2, 50)), rng.uniform(-1, 1, (1, 50, 40)), DT)
    linear = ke.edmd(data, ke.IdentityLift(2))
    bil = ke.edmd(data, ke.IdentityLift(2), bilinear=True)
    assert linear.B[1, 0] > 0.1
    t = np.arange(201)
    ref = (0.6 * np.sign(np.sin(2 * np.pi * t / 100)))[None, :]
    kw = dict(Q=10.0, R=0.01, u_min=-1.0, u_max=1.0, output=[0])
    runs = {name: ke.closed_loop(plant, ctrl, np.zeros(2), ref, 200, DT, progress=False)
            for name, ctrl in [("linear", ke.KoopmanMPC(linear, horizon=20, **kw)),
                               ("bilinear", ke.BilinearMPC(bil, horizon=20, **kw)),
                               ("nonlinear", ke.NonlinearMPC(plant, DT, horizon=20, **kw))]}
    assert runs["bilinear"].rmse() < 1.01 * runs["nonlinear"].rmse()
    assert runs["linear"].rmse() > 10 * runs["bilinear"].rmse()
