"""Typical wrong answers to unit 05's exercises (see ``tests/wrong_answers/__init__.py``)."""

WRONG = {
    "unit05.reference_window": {
        "the window starts one step late (k+1)": '''
def reference_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    idx = np.minimum(np.arange(k + 1, k + horizon + 2), T - 1)
    return y_ref[:, idx]
''',
        "the reference wraps around instead of holding its last value": '''
def reference_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    return y_ref[:, np.arange(k, k + horizon + 1) % T]
''',
        "Np columns instead of Np+1": '''
def reference_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    return y_ref[:, np.minimum(np.arange(k, k + horizon), T - 1)]
''',
        "wrapper of the library's reference": '''
def reference_window(y_ref, k, horizon):
    return ke.loop.reference_window(y_ref, k, horizon)
''',
    },
    "unit05.open_loop_run": {
        "re-lifting z = psi(x_k) at every step (full feedback, not 3.5)": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x], []
    for k in range(n_steps):
        z = controller.initial_state(x)
        u = controller.control_from(z, ke.loop.reference_window(y_ref, k, controller.horizon))
        x = system.step(x, u, dt)
        X.append(x)
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "the reference window one step late": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x], []
    z = controller.initial_state(x)
    for k in range(n_steps):
        u = controller.control_from(z, ke.loop.reference_window(y_ref, k + 1, controller.horizon))
        x = system.step(x, u, dt)
        z = controller.predict_state(z, u)
        X.append(x)
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "the belief never propagated (plans from psi(x_0) at every step)": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x], []
    z = controller.initial_state(x)
    for k in range(n_steps):
        u = controller.control_from(z, ke.loop.reference_window(y_ref, k, controller.horizon))
        x = system.step(x, u, dt)
        X.append(x)
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "wrapper of the library's reference": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    run = ke.closed_loop(system, controller, x0, y_ref, n_steps, dt, reinit_every=None,
                         progress=False)
    return run.x, run.u
''',
    },
    "unit05.belief_rollout": {
        "the belief one step ahead (y_{k+1} in column k)": '''
def belief_rollout(controller, x0, U):
    z = controller.initial_state(x0)
    Y = []
    for k in range(U.shape[1]):
        z = controller.predict_state(z, U[:, k])
        Y.append(controller.output_of(z))
    return np.array(Y).T
''',
        "the lifted state z instead of the outputs C z": '''
def belief_rollout(controller, x0, U):
    z = controller.initial_state(x0)
    Z = []
    for k in range(U.shape[1]):
        Z.append(z)
        z = controller.predict_state(z, U[:, k])
    return np.array(Z).T
''',
        "propagated without the input (z+ = A z)": '''
def belief_rollout(controller, x0, U):
    z = controller.initial_state(x0)
    Y = []
    for k in range(U.shape[1]):
        Y.append(controller.output_of(z))
        z = controller.predict_state(z, 0.0 * U[:, k])
    return np.array(Y).T
''',
        "wrapper of the library's reference": '''
def belief_rollout(controller, x0, U):
    return ke.belief.belief(controller, x0, U)
''',
    },
}
