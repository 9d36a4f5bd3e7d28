"""Typical wrong answers to unit 05's exercises (see ``tests/wrong_answers/__init__.py``)."""

WRONG = {
    "unit05.preview_window": {
        "the window starts one step late (k+1)": '''
def preview_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    idx = np.minimum(np.arange(k + 1, k + horizon + 2), T - 1)
    return y_ref[:, idx]
''',
        "the reference wraps around instead of holding its last value": '''
def preview_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    return y_ref[:, np.arange(k, k + horizon + 1) % T]
''',
        "Np columns instead of Np+1": '''
def preview_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    return y_ref[:, np.minimum(np.arange(k, k + horizon), T - 1)]
''',
        "pads with zeros past the end (np.pad's default constant mode)": '''
def preview_window(y_ref, k, horizon):
    w = y_ref[:, k:k + horizon + 1]
    return np.pad(w, ((0, 0), (0, horizon + 1 - w.shape[1])))
''',
        "slicing only: fewer columns near the end of the reference": '''
def preview_window(y_ref, k, horizon):
    return y_ref[:, k:k + horizon + 1]
''',
        "the first output only (right for a single output)": '''
def preview_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    return y_ref[0, np.minimum(np.arange(k, k + horizon + 1), T - 1)][None, :]
''',
        "holds the column before the end (T - 2), an off-by-one at the end": '''
def preview_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    return y_ref[:, np.clip(np.arange(k, k + horizon + 1), 0, max(T - 2, 0))]
''',
        "wrapper of the library's reference": '''
def preview_window(y_ref, k, horizon):
    return ke.loop.preview_window(y_ref, k, horizon)
''',
    },
    "unit05.open_loop_run": {
        "re-lifting z = psi(x_k) at every step (full feedback, not 3.5)": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x], []
    for k in range(n_steps):
        z = controller.initial_state(x)
        u = controller.control_from(z, ke.loop.preview_window(y_ref, k, controller.horizon))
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
        u = controller.control_from(z, ke.loop.preview_window(y_ref, k + 1, controller.horizon))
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
        u = controller.control_from(z, ke.loop.preview_window(y_ref, k, controller.horizon))
        x = system.step(x, u, dt)
        X.append(x)
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "the state updated in place (x[:] = ...), overwriting the caller's x0": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x.copy()], []
    z = controller.initial_state(x)
    for k in range(n_steps):
        u = controller.control_from(z, ke.loop.preview_window(y_ref, k, controller.horizon))
        x[:] = system.step(x, u, dt)
        z = controller.predict_state(z, u)
        X.append(x.copy())
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "no preview: the reference r_k held over the whole horizon": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x], []
    z = controller.initial_state(x)
    for k in range(n_steps):
        u = controller.control_from(z, y_ref[:, min(k, y_ref.shape[1] - 1)])
        x = system.step(x, u, dt)
        z = controller.predict_state(z, u)
        X.append(x)
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "stops at the end of the reference instead of holding its last value": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x], []
    z = controller.initial_state(x)
    for k in range(min(n_steps, y_ref.shape[1])):
        u = controller.control_from(z, ke.loop.preview_window(y_ref, k, controller.horizon))
        x = system.step(x, u, dt)
        z = controller.predict_state(z, u)
        X.append(x)
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "the window of the first output only (right for a single output)": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.asarray(x0, dtype=float)
    X, U = [x], []
    z = controller.initial_state(x)
    T = y_ref.shape[1]
    for k in range(n_steps):
        r = y_ref[0, np.minimum(np.arange(k, k + controller.horizon + 1), T - 1)]
        u = controller.control_from(z, r)
        x = system.step(x, u, dt)
        z = controller.predict_state(z, u)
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
        "a reshape instead of a transpose (rows mixed when p > 1)": '''
def belief_rollout(controller, x0, U):
    z = controller.initial_state(x0)
    Y = []
    for k in range(U.shape[1]):
        Y.append(controller.output_of(z))
        z = controller.predict_state(z, U[:, k])
    return np.array(Y).reshape(len(Y[0]), -1)
''',
        "the first output only (right for a single output)": '''
def belief_rollout(controller, x0, U):
    z = controller.initial_state(x0)
    Y = []
    for k in range(U.shape[1]):
        Y.append(controller.output_of(z)[0])
        z = controller.predict_state(z, U[:, k])
    return np.array(Y)[None, :]
''',
        "the input clipped in place to +-1 (the caller's U overwritten)": '''
def belief_rollout(controller, x0, U):
    np.clip(U, -1.0, 1.0, out=U)
    z = controller.initial_state(x0)
    Y = []
    for k in range(U.shape[1]):
        Y.append(controller.output_of(z))
        z = controller.predict_state(z, U[:, k])
    return np.array(Y).T
''',
        "wrapper of the library's reference": '''
def belief_rollout(controller, x0, U):
    return ke.belief.belief(controller, x0, U)
''',
    },
}

RIGHT = {
    "unit05.preview_window": {
        "a loop over the columns": '''
def preview_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    cols = [y_ref[:, min(j, T - 1)] for j in range(k, k + horizon + 1)]
    return np.stack(cols, axis=1)
''',
        "slicing, then np.pad in edge mode": '''
def preview_window(y_ref, k, horizon):
    T = y_ref.shape[1]
    w = y_ref[:, min(k, T - 1):k + horizon + 1]
    return np.pad(w, ((0, 0), (0, horizon + 1 - w.shape[1])), mode="edge")
''',
        "np.take with mode='clip'": '''
def preview_window(y_ref, k, horizon):
    return np.take(y_ref, np.arange(k, k + horizon + 1), axis=1, mode="clip")
''',
    },
    "unit05.open_loop_run": {
        "preallocated arrays and a window of its own": '''
def open_loop_run(system, controller, x0, y_ref, n_steps, dt):
    x = np.array(x0, dtype=float)
    T, Np = y_ref.shape[1], controller.horizon
    X = np.empty((x.size, n_steps + 1))
    U = np.empty((controller.n_inputs, n_steps))
    X[:, 0] = x
    z = controller.initial_state(x)
    for k in range(n_steps):
        r = y_ref[:, np.minimum(np.arange(k, k + Np + 1), T - 1)]
        U[:, k] = controller.control_from(z, r)
        X[:, k + 1] = system.step(X[:, k], U[:, k], dt)
        z = controller.predict_state(z, U[:, k])
    return X, U
''',
    },
    "unit05.belief_rollout": {
        "preallocated Y and np.column_stack": '''
def belief_rollout(controller, x0, U):
    z = controller.initial_state(np.array(x0, dtype=float))
    cols = []
    for u in U.T:
        cols.append(controller.output_of(z))
        z = controller.predict_state(z, u)
    return np.column_stack(cols)
''',
    },
}
