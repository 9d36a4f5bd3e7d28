"""Typical wrong answers to unit 01b's exercises (Koopman from data)."""

WRONG = {
    "unit01b.dmd": {
        "projected modes U W instead of the exact modes Y V S^-1 W": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].conj().T
    A_tilde = Ur.conj().T @ Y @ Vr / sr
    eigvals, W = np.linalg.eig(A_tilde)
    return eigvals, Ur @ W
''',
        "rank ignored (no truncation)": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    YVS = Y @ Vh.conj().T / s
    eigvals, W = np.linalg.eig(U.conj().T @ YVS)
    return eigvals, YVS @ W
''',
        "S^-1 forgotten (A_tilde = U^H Y V)": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, Vr = U[:, :rank], Vh[:rank].conj().T
    YV = Y @ Vr
    eigvals, W = np.linalg.eig(Ur.conj().T @ YV)
    return eigvals, YV @ W
''',
        "plain transposes U^T, Vh^T (conjugation dropped: wrong on complex data)": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].T
    YVS = Y @ Vr / sr
    eigvals, W = np.linalg.eig(Ur.T @ YVS)
    return eigvals, YVS @ W
''',
        "eigenvalues sorted by modulus, modes left in eig's order": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].conj().T
    YVS = Y @ Vr / sr
    eigvals, W = np.linalg.eig(Ur.conj().T @ YVS)
    return eigvals[np.argsort(-np.abs(eigvals))], YVS @ W
''',
        "eigenvalues conjugated (eig of A_tilde^H)": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].conj().T
    YVS = Y @ Vr / sr
    eigvals, W = np.linalg.eig((Ur.conj().T @ YVS).conj().T)
    return eigvals, YVS @ W
''',
        "S^-1 on the left (A_tilde = S^-1 U^H Y V: same eigenvalues, wrong modes)": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].conj().T
    A_tilde = (Ur.conj().T @ Y @ Vr) / sr[:, None]
    eigvals, W = np.linalg.eig(A_tilde)
    return eigvals, Y @ Vr / sr @ W
''',
        "modes as rows (r, n)": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].conj().T
    YVS = Y @ Vr / sr
    eigvals, W = np.linalg.eig(Ur.conj().T @ YVS)
    return eigvals, (YVS @ W).T
''',
        "scales X and Y in place for conditioning (the caller's data change)": '''
def exact_dmd(X, Y, rank):
    c = np.max(np.abs(X))
    X /= c                             # DMD is unchanged by a common scale
    Y /= c
    U, s, Vh = np.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].conj().T
    YVS = Y @ Vr / sr
    eigvals, W = np.linalg.eig(Ur.conj().T @ YVS)
    return eigvals, YVS @ W
''',
        "wrapper of the library's reference": '''
def exact_dmd(X, Y, rank):
    result = ke.dmd(X, Y, rank=rank)
    return result.eigvals, result.modes
''',
    },
    "unit01b.hankel": {
        "off by one: T - d columns": '''
def hankel_matrix(Y, n_delays):
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    n_cols = Y.shape[1] - n_delays
    return np.vstack([Y[:, i:i + n_cols] for i in range(n_delays)])
''',
        "rows grouped by output instead of by delay": '''
def hankel_matrix(Y, n_delays):
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    n_cols = Y.shape[1] - n_delays + 1
    rows = []
    for y in Y:
        for i in range(n_delays):
            rows.append(y[i:i + n_cols])
    return np.array(rows)
''',
        "delays newest first (y_{j+d-1} on top)": '''
def hankel_matrix(Y, n_delays):
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    n_cols = Y.shape[1] - n_delays + 1
    return np.vstack([Y[:, i:i + n_cols] for i in reversed(range(n_delays))])
''',
        "a 1-d y taken as a column (p = T)": '''
def hankel_matrix(Y, n_delays):
    Y = np.asarray(Y, dtype=float)
    if Y.ndim == 1:
        Y = Y[:, None]
    n_cols = Y.shape[1] - n_delays + 1
    return np.vstack([Y[:, i:i + n_cols] for i in range(n_delays)])
''',
        "centers each output in place first (the caller's Y changes)": '''
def hankel_matrix(Y, n_delays):
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    Y -= Y.mean(axis=1, keepdims=True)
    n_cols = Y.shape[1] - n_delays + 1
    return np.vstack([Y[:, i:i + n_cols] for i in range(n_delays)])
''',
        "wrapper of the library's reference": '''
def hankel_matrix(Y, n_delays):
    return ke.hankel(Y, n_delays)
''',
    },
    "unit01b.cv_error": {
        "split by snapshot instead of by trajectory": '''
def cv_error_by_trajectory(S, fit, n_folds):
    data = ke.crossval.snapshots_of(S)
    order = np.random.default_rng(0).permutation(data.n_samples)
    errors = []
    for test in np.array_split(order, n_folds):
        train = np.setdiff1d(order, test)
        model = fit(ke.Snapshots(data.X[:, train], data.Y[:, train], data.U[:, train]))
        errors.append(ke.free_run_errors(model, S).relative_error)
    return float(np.mean(errors))
''',
        "scored on the training trajectories": '''
def cv_error_by_trajectory(S, fit, n_folds):
    n_traj = S.shape[1]
    errors = []
    for test in np.array_split(np.arange(n_traj), n_folds):
        train = np.setdiff1d(np.arange(n_traj), test)
        model = fit(ke.crossval.snapshots_of(S[:, train]))
        errors.append(ke.free_run_errors(model, S[:, train]).relative_error)
    return float(np.mean(errors))
''',
        "one-step error instead of the free run": '''
def cv_error_by_trajectory(S, fit, n_folds):
    n_traj = S.shape[1]
    errors = []
    for test in np.array_split(np.arange(n_traj), n_folds):
        train = np.setdiff1d(np.arange(n_traj), test)
        model = fit(ke.crossval.snapshots_of(S[:, train]))
        held = ke.crossval.snapshots_of(S[:, test])
        pred = model.C @ model.A @ model.lift(held.X)
        errors.append(np.linalg.norm(pred - held.Y) / np.linalg.norm(held.Y))
    return float(np.mean(errors))
''',
        "folds interleaved (trajectory i in fold i % n_folds)": '''
def cv_error_by_trajectory(S, fit, n_folds):
    n_traj = S.shape[1]
    errors = []
    for k in range(n_folds):
        test = np.arange(k, n_traj, n_folds)
        train = np.setdiff1d(np.arange(n_traj), test)
        model = fit(ke.crossval.snapshots_of(S[:, train]))
        errors.append(ke.free_run_errors(model, S[:, test]).relative_error)
    return float(np.mean(errors))
''',
        "folds weighted by their size (a mean over trajectories)": '''
def cv_error_by_trajectory(S, fit, n_folds):
    n_traj = S.shape[1]
    errors = []
    for test in np.array_split(np.arange(n_traj), n_folds):
        train = np.setdiff1d(np.arange(n_traj), test)
        model = fit(ke.crossval.snapshots_of(S[:, train]))
        errors += [ke.free_run_errors(model, S[:, test]).relative_error] * len(test)
    return float(np.mean(errors))
''',
        "the fold errors, not their mean": '''
def cv_error_by_trajectory(S, fit, n_folds):
    n_traj = S.shape[1]
    errors = []
    for test in np.array_split(np.arange(n_traj), n_folds):
        train = np.setdiff1d(np.arange(n_traj), test)
        model = fit(ke.crossval.snapshots_of(S[:, train]))
        errors.append(ke.free_run_errors(model, S[:, test]).relative_error)
    return np.array(errors)
''',
        "a 1-element array, not a float": '''
def cv_error_by_trajectory(S, fit, n_folds):
    n_traj = S.shape[1]
    errors = []
    for test in np.array_split(np.arange(n_traj), n_folds):
        train = np.setdiff1d(np.arange(n_traj), test)
        model = fit(ke.crossval.snapshots_of(S[:, train]))
        errors.append(ke.free_run_errors(model, S[:, test]).relative_error)
    return np.mean(errors, keepdims=True)
''',
        "normalizes S in place (the caller's S changes)": '''
def cv_error_by_trajectory(S, fit, n_folds):
    S /= np.max(np.abs(S))              # the error is relative anyway
    n_traj = S.shape[1]
    errors = []
    for test in np.array_split(np.arange(n_traj), n_folds):
        train = np.setdiff1d(np.arange(n_traj), test)
        model = fit(ke.crossval.snapshots_of(S[:, train]))
        errors.append(ke.free_run_errors(model, S[:, test]).relative_error)
    return float(np.mean(errors))
''',
        "wrapper of the library's reference": '''
def cv_error_by_trajectory(S, fit, n_folds):
    return ke.crossval.cv_error(S, fit, n_folds)
''',
    },
}


RIGHT = {
    "unit01b.dmd": {
        "full SVD, then truncated": '''
def exact_dmd(X, Y, rank):
    U, s, Vh = np.linalg.svd(X, full_matrices=True)
    Ur, Vr = U[:, :rank], Vh[:rank].conj().T
    S_inv = np.diag(1.0 / s[:rank])
    A_tilde = Ur.conj().T @ Y @ Vr @ S_inv
    eigvals, W = np.linalg.eig(A_tilde)
    return eigvals, Y @ Vr @ S_inv @ W
''',
        "scipy's SVD and eig, modes sorted with their eigenvalues": '''
def exact_dmd(X, Y, rank):
    import scipy.linalg
    U, s, Vh = scipy.linalg.svd(X, full_matrices=False)
    Ur, sr, Vr = U[:, :rank], s[:rank], Vh[:rank].conj().T
    YVS = Y @ Vr / sr
    eigvals, W = scipy.linalg.eig(Ur.conj().T @ YVS)
    order = np.argsort(-np.abs(eigvals))
    return eigvals[order], (YVS @ W)[:, order]
''',
    },
    "unit01b.hankel": {
        "sliding_window_view": '''
def hankel_matrix(Y, n_delays):
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    W = np.lib.stride_tricks.sliding_window_view(Y, n_delays, axis=1)   # (p, cols, d)
    return W.transpose(2, 0, 1).reshape(-1, W.shape[1])
''',
        "column by column": '''
def hankel_matrix(Y, n_delays):
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    cols = [Y[:, j:j + n_delays].ravel(order="F") for j in range(Y.shape[1] - n_delays + 1)]
    return np.column_stack(cols)
''',
    },
    "unit01b.cv_error": {
        "trajectory_folds and Snapshots built by hand": '''
def cv_error_by_trajectory(S, fit, n_folds):
    n, n_traj, T1 = S.shape
    errors = []
    for test in ke.crossval.trajectory_folds(n_traj, n_folds):
        keep = np.ones(n_traj, bool)
        keep[test] = False
        St = S[:, keep]
        X = St[:, :, :-1].reshape(n, -1)
        Y = St[:, :, 1:].reshape(n, -1)
        data = ke.Snapshots(X, Y, np.zeros((0, X.shape[1])), n_traj=int(keep.sum()),
                            n_steps=T1 - 1)
        errors.append(ke.free_run_errors(fit(data), S[:, test]).relative_error)
    return float(sum(errors) / len(errors))
''',
    },
}
