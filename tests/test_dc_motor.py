"""Korda and Mezic's (2018, section 8.2) DC motor: the scaled model of their code, and a
Koopman MPC fitted from input-output data run by ``closed_loop`` through the measured
output."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import koopedu as ke


def test_the_scaled_motor_has_the_coefficients_of_the_authors_code():
    """Their dyn_motor_scaled: x1' = 19.10828025 - 39.3153 x1 - 32.2293 x2 u,
    x2' = -3.333333333 - 1.6599 x2 + 22.9478 x1 u (from La, Ra, km, J, B, tau_l, ua and
    the scaling x1 = i/10, x2 = w/100, u = v/4)."""
    motor = ke.DCMotor()
    rng = np.random.default_rng(0)
    x, u = rng.uniform(-1, 1, (2, 50)), rng.uniform(-1, 1, (1, 50))
    want = np.vstack([19.10828025 - 39.3153 * x[0] - 32.2293 * x[1] * u[0],
                      -3.333333333 - 1.6599 * x[1] + 22.9478 * x[0] * u[0]])
    # the code prints 4 decimals: each coefficient is off by up to 5e-5, |x|, |u| <= 1
    np.testing.assert_allclose(motor.f(x, u), want, rtol=0, atol=1.5e-4)
    assert motor.output_rows == (1,) and motor.measure(np.array([0.1, 0.2])).tolist() == [0.2]
    with pytest.raises(TypeError, match="`params`"):
        ke.DCMotor(params={"La": 1.0})


def test_the_physical_parameters_give_the_scaled_model():
    p = ke.DCMotorParams()
    motor, x, u = ke.DCMotor(), np.array([0.2, -0.3]), np.array([0.5])
    i, w, v = 10 * x[0], 100 * x[1], 4 * u[0]
    di = (-p.Ra * i - p.km * w * v + p.ua) / p.La
    dw = (-p.B * w + p.km * i * v - p.tau_l) / p.J
    np.testing.assert_allclose(motor.f(x, u), [di / 10, dw / 100], rtol=1e-12)


def _fit(seed=0, n_traj=60, n_steps=300, n_centers=40):
    motor = ke.DCMotor()
    rng = np.random.default_rng(seed)
    Us = rng.uniform(-1, 1, (1, n_traj, n_steps))
    X = motor.simulate(rng.uniform(-1, 1, (2, n_traj)), Us, 0.01)
    data = ke.delay_snapshots(X[list(motor.output_rows)], Us, delays=1, dt=0.01)
    C = ke.select_centers(data.X, n_centers, method="uniform", seed=rng,
                          bounds=np.tile([-1.0, 1.0], (3, 1)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ke.ConditioningWarning)   # the authors' fit: no ridge
        model = ke.edmd(data, ke.RBFLift(C, "thin_plate"))
    return model, data.delay


def test_closed_loop_runs_an_output_feedback_koopman_mpc_on_the_dc_motor():
    """The authors' scenario 2 (0.5 cos(2 pi t / 3), |y| <= 0.4, hard bounds, the next
    sample held), 1.5 s of it, on a smaller fit: the measured-output controller holds the
    bound and tracks the reference where it lies inside it."""
    model, emb = _fit()
    assert emb == ke.DelayEmbedding(1, 1, 1) and model.lift.n_states == 3
    mpc = ke.KoopmanMPC(model, 100, Q=1.0, R=0.01, u_min=-1, u_max=1, output=[0],
                        constrained=[0], y_min=-0.4, y_max=0.4, soft=False,
                        on_failure="fallback")
    motor = ke.DCMotor()
    n = 150
    ref = 0.5 * np.cos(2 * np.pi * (np.arange(n + 1) - 1) / 300)[None, :]
    run = ke.closed_loop(motor, ke.OutputFeedbackMPC(mpc, emb), [-0.1, 0.1], ref, n, 0.01,
                         measure=motor.output_rows, preview="hold", progress=False)
    assert run.status[0] == ke.mpc.output_feedback.START_UP and run.output == [1]
    assert run.ok.mean() > 0.95
    assert np.max(np.abs(run.x[1])) <= 0.4 + 0.01                      # the bound held
    inside = np.abs(ref[0, 50:n + 1]) < 0.35
    err = np.abs(run.x[1, 50:] - ref[0, 50:n + 1])[inside]
    assert err.mean() < 0.05
    assert (run.info["lift_times"][1:] > 0).all() and (run.info["qp_times"][1:] > 0).all()


def test_a_wrong_delay_order_is_refused_on_the_dc_motor():
    model, emb = _fit(n_traj=10, n_steps=100, n_centers=10)
    mpc = ke.KoopmanMPC(model, 10, Q=1.0, R=0.01, output=[0])
    with pytest.raises(ValueError, match="`order` differs"):
        ke.OutputFeedbackMPC(mpc, ke.DelayEmbedding(1, 1, 1, order="interleaved"))
