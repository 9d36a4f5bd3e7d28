"""Typical wrong answers to unit 06's exercises (see ``tests/wrong_answers/__init__.py``)."""

_LOOP = '''
def receding_horizon_loop(system, controller, x0, y_ref, n_steps, dt, reinit_every):
    x = np.asarray(x0, dtype=float)
    X, U, s = [x], [], None
    for k in range(n_steps):
        if {condition}:
            s = controller.initial_state(x)
        u = controller.control_from(s, ke.loop.preview_window(y_ref, k, controller.horizon))
        x = system.step(x, u, dt)
        s = controller.predict_state(s, u)
        X.append(x)
        U.append(u)
    return np.array(X).T, np.array(U).T
'''

_BELIEF = '''
def reinit_belief(controller, X, U, reinit_every):
    Y, s = [], None
    for k in range(U.shape[1]):
        if {condition}:
            s = controller.initial_state(X[:, {column}])
        else:
            s = controller.predict_state(s, U[:, k - 1])
        Y.append(controller.output_of(s))
    return np.array(Y).T
'''

WRONG = {
    "unit06.receding_horizon_loop": {
        "never re-initialized after k = 0 (the period ignored)": _LOOP.format(
            condition="s is None"),
        "re-initialized one step late (k % reinit_every == 1)": _LOOP.format(
            condition="s is None or (reinit_every and k % reinit_every == 1 % reinit_every)"),
        "re-lifted at every step whatever the rule": _LOOP.format(condition="True"),
        "reinit_every=0 not handled (k % 0: ZeroDivisionError)": _LOOP.format(
            condition="s is None or (reinit_every is not None and k % reinit_every == 0)"),
        "reinit_every=0 read as every step": _LOOP.format(
            condition="s is None or reinit_every == 0 or (reinit_every and k % reinit_every == 0)"),
        "the state updated in place (x[:] = ...), overwriting the caller's x0": '''
def receding_horizon_loop(system, controller, x0, y_ref, n_steps, dt, reinit_every):
    x = np.asarray(x0, dtype=float)
    X, U, s = [x.copy()], [], None
    for k in range(n_steps):
        if s is None or (reinit_every and k % reinit_every == 0):
            s = controller.initial_state(x)
        u = controller.control_from(s, ke.loop.preview_window(y_ref, k, controller.horizon))
        x[:] = system.step(x, u, dt)
        s = controller.predict_state(s, u)
        X.append(x.copy())
        U.append(u)
    return np.array(X).T, np.array(U).T
''',
        "a period longer than the run read as every step": _LOOP.format(
            condition="s is None or (reinit_every and (k % reinit_every == 0 "
                      "or reinit_every >= n_steps))"),
        "wrapper of the library's reference": '''
def receding_horizon_loop(system, controller, x0, y_ref, n_steps, dt, reinit_every):
    run = ke.closed_loop(system, controller, x0, y_ref, n_steps, dt, reinit_every=reinit_every,
                         progress=False)
    return run.x, run.u
''',
    },
    "unit06.reinit_belief": {
        "re-initialized from the next state x_{k+1}": _BELIEF.format(
            condition="k == 0 or (reinit_every and k % reinit_every == 0)", column="k + 1"),
        "the period ignored (never re-initialized after k = 0)": _BELIEF.format(
            condition="k == 0", column="k"),
        "re-initialized one step late (k % reinit_every == 1)": _BELIEF.format(
            condition="k == 0 or (reinit_every and k % reinit_every == 1 % reinit_every)",
            column="k"),
        "reinit_every=0 not handled (k % 0: ZeroDivisionError)": _BELIEF.format(
            condition="k == 0 or (reinit_every is not None and k % reinit_every == 0)",
            column="k"),
        "a reshape instead of a transpose (rows mixed when p > 1)": '''
def reinit_belief(controller, X, U, reinit_every):
    Y, s = [], None
    for k in range(U.shape[1]):
        if k == 0 or (reinit_every and k % reinit_every == 0):
            s = controller.initial_state(X[:, k])
        else:
            s = controller.predict_state(s, U[:, k - 1])
        Y.append(controller.output_of(s))
    return np.array(Y).reshape(len(Y[0]), -1)
''',
        "wrapper of the library's reference": '''
def reinit_belief(controller, X, U, reinit_every):
    return ke.belief.belief(controller, X, U, reinit_every)
''',
    },
}

RIGHT = {
    "unit06.receding_horizon_loop": {
        "the re-initialization steps as a set, preallocated arrays": '''
def receding_horizon_loop(system, controller, x0, y_ref, n_steps, dt, reinit_every):
    again = {0} if not reinit_every else set(range(0, n_steps, reinit_every))
    X = np.empty((len(x0), n_steps + 1))
    U = np.empty((controller.n_inputs, n_steps))
    X[:, 0] = x0
    for k in range(n_steps):
        if k in again:
            s = controller.initial_state(X[:, k].copy())
        U[:, k] = controller.control_from(s, ke.loop.preview_window(y_ref, k,
                                                                     controller.horizon))
        X[:, k + 1] = system.step(X[:, k], U[:, k], dt)
        s = controller.predict_state(s, U[:, k])
    return X, U
''',
    },
    "unit06.reinit_belief": {
        "the re-initialization steps as a set, np.column_stack": '''
def reinit_belief(controller, X, U, reinit_every):
    T = U.shape[1]
    again = {0} if not reinit_every else set(range(0, T, reinit_every))
    cols, s = [], None
    for k in range(T):
        s = controller.initial_state(X[:, k]) if k in again else controller.predict_state(
            s, U[:, k - 1])
        cols.append(controller.output_of(s))
    return np.column_stack(cols)
''',
    },
}
