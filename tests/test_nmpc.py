"""Nonlinear MPC baselines (2.41): IPOPT multiple shooting and SLSQP single shooting, and
the thesis's comparison with Koopman MPC on the cart-pendulum (3.4-3.6)."""

import numpy as np
import pytest

import koopedu as ke
from koopedu.systems import ops

DT = 0.05


def cart(friction: float = 2.0) -> ke.ControlSystem:
    return ke.ControlSystem(lambda x, u: ops.vstack([x[1], -friction * x[1] + u[0]]),
                            n_states=2, n_inputs=1)


def exact_model(system, seed=0):
    rng = np.random.default_rng(seed)
    X, U = rng.normal(size=(2, 40)), rng.normal(size=(1, 40))
    return ke.edmd(ke.Snapshots(X, system.step(X, U, DT), U, dt=DT), ke.IdentityLift(2))


KW = dict(Q=10.0, R=0.1, u_min=-0.5, u_max=0.5, output=[0])


def test_ipopt_equals_koopman_mpc_on_a_linear_plant():
    """On a linear plant with an exact model, (2.41) and (2.42) are the same convex QP."""
    plant = cart()
    kmpc = ke.KoopmanMPC(exact_model(plant), 20, **KW)
    nmpc = ke.NonlinearMPC(plant, DT, 20, **KW)
    ref = np.linspace(0.0, 1.0, 21)[None, :]
    for x in ([0.0, 0.0], [0.3, -0.2]):
        u_k = kmpc.control(np.array(x), ref)
        u_n = nmpc.control(np.array(x), ref)
        assert nmpc.last.ok and nmpc.last.status == "Solve_Succeeded"
        np.testing.assert_allclose(u_n, u_k, atol=1e-5)
        np.testing.assert_allclose(nmpc.last.u, kmpc.last.u, atol=1e-4)
        np.testing.assert_allclose(nmpc.last.y_pred, kmpc.last.y_pred, atol=1e-5)
    assert np.any(np.isclose(np.abs(kmpc.last.u), 0.5))        # input bounds are active


def test_slsqp_single_shooting_agrees_with_ipopt():
    plant = cart()
    ref = np.full((1, 11), 0.4)
    ip = ke.NonlinearMPC(plant, DT, 10, **KW)
    sq = ke.NonlinearMPC(plant, DT, 10, method="slsqp", solver_options={"ftol": 1e-10}, **KW)
    u_ip = ip.control(np.zeros(2), ref)
    u_sq = sq.control(np.zeros(2), ref)
    assert sq.last.ok, sq.last.status
    np.testing.assert_allclose(u_sq, u_ip, atol=1e-3)
    assert sq.last.cost == pytest.approx(ip.last.cost, rel=1e-4)


def test_nonlinear_mpc_in_the_loop_and_its_open_loop_mode():
    """The internal state of NonlinearMPC is the predicted plant state; with the true model
    the open-loop mode (3.5) reproduces full feedback."""
    plant = cart()
    ctrl = ke.NonlinearMPC(plant, DT, 15, **KW)
    ref = ke.signals.step_reference(60, DT, t_switch=0.5, before=0.0, after=0.3)
    fb = ke.closed_loop(plant, ctrl, np.zeros(2), ref, 60, DT, progress=False)
    ctrl.reset()
    ol = ke.closed_loop(plant, ctrl, np.zeros(2), ref, 60, DT, reinit_every=None,
                        progress=False)
    np.testing.assert_allclose(ol.x, fb.x, atol=1e-6)
    assert fb.n_failed == 0 and abs(fb.x[0, -1] - 0.3) < 5e-3
    assert np.all(np.abs(fb.u) <= 0.5)


def test_soft_and_hard_output_bounds():
    plant = cart()
    soft = ke.NonlinearMPC(plant, DT, 20, y_max=0.2, **KW)
    run = ke.closed_loop(plant, soft, np.zeros(2), [[0.5]], 40, DT, progress=False)
    assert np.max(run.x[0]) <= 0.2 + 1e-5                       # exact penalty: the bound holds
    assert np.max(run.x[0]) >= 0.2 - 1e-3                       # ... and is active
    hard = ke.NonlinearMPC(plant, DT, 5, Q=1.0, R=1.0, u_min=-0.01, u_max=0.01, y_max=-5.0,
                           output=[0], soft=False)
    with pytest.raises(ke.MPCFailure) as err:
        hard.control(np.zeros(2), [0.0])
    assert not err.value.solution.ok and "Infeasible" in err.value.solution.status


def test_nonlinear_mpc_argument_checks():
    plant = cart()
    with pytest.raises(ValueError, match="method"):
        ke.NonlinearMPC(plant, DT, 10, method="fmincon", **KW)
    with pytest.raises(ValueError, match="horizon"):
        ke.NonlinearMPC(plant, DT, 0, **KW)
    with pytest.raises(ValueError, match="dt"):
        ke.NonlinearMPC(plant, 0.0, 10, **KW)
    with pytest.raises(ValueError, match="Q"):
        ke.NonlinearMPC(plant, DT, 10, Q=-1.0, R=1.0)
    with pytest.raises(ValueError, match="u_min"):
        ke.NonlinearMPC(plant, DT, 10, Q=1.0, R=1.0, u_min=1, u_max=0)
    with pytest.raises(ValueError, match="system"):
        ke.NonlinearMPC(object(), DT, 10, **KW)
    with pytest.raises(ValueError, match="soft_linear"):
        ke.NonlinearMPC(plant, DT, 10, y_max=1.0, soft_linear=float("nan"), **KW)
    ctrl = ke.NonlinearMPC(plant, DT, 10, **KW)
    with pytest.raises(ValueError, match="y_ref"):
        ctrl.control(np.zeros(2), np.zeros((1, 5)))


@pytest.fixture(scope="module")
def pendulum_model():
    """The thesis recipe (3.3-3.4): 20 x 1000 steps of sinusoids (3.3) from [0, 0, pi, 0],
    100 inverse-quadratic RBFs (eps = 1) centred on random data points, ridge 1e-8."""
    pend = ke.CartPendulum()
    Us = ke.signals.sinusoids(20, 1000, 0.01, seed=0)
    data = ke.collect(pend, np.array([0.0, 0.0, np.pi, 0.0]), Us, 0.01)
    lift = ke.RBFLift.from_data(data.X, 100, "inverse_quadratic", eps=1.0, seed=0)
    return pend, ke.edmd(data, lift, ridge=1e-8)


def test_koopman_mpc_tracks_the_step_like_ipopt_on_the_pendulum(pendulum_model):
    """Full-feedback Koopman MPC against IPOPT on the true model (Np = 100, Q = 120,
    R = 0.01, |u| <= 1), on a shortened thesis step (-0.3 m to +0.3 m, here at 0.5 s, 2.5 s
    in all; the full 10 s run is in benchmarks/mpc_speed.py, whose results table records
    the RMSE of both on it)."""
    pend, model = pendulum_model
    x0 = np.array([0.0, 0.0, np.pi, 0.0])
    ref = ke.signals.step_reference(250, 0.01, t_switch=0.5)
    kw = dict(Q=120.0, R=0.01, u_min=-1.0, u_max=1.0, output=[0])
    run_k = ke.closed_loop(pend, ke.KoopmanMPC(model, 100, **kw), x0, ref, 250, 0.01,
                           progress=False)
    run_n = ke.closed_loop(pend, ke.NonlinearMPC(pend, 0.01, 100, **kw), x0, ref, 250, 0.01,
                           progress=False)
    assert run_k.n_failed == 0 and run_n.n_failed == 0
    assert np.max(np.abs(run_k.u)) <= 1.0
    assert run_k.rmse() <= 1.2 * run_n.rmse()
    assert run_k.rmse() < 0.2                               # it really tracks the step
    assert abs(run_k.x[0, -1] - 0.3) < 0.05
