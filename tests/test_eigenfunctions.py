"""ke.koopman_eigenfunctions: phi_i = w_i^T psi with left eigenvectors w_i of A."""

import re

import numpy as np
import pytest

import koopedu as ke


def _psi(X):
    return np.vstack([X[0], X[1], X[0] ** 2])


def test_slow_manifold_eigenfunctions_are_exact_and_analytic():
    sm = ke.SlowManifold(0.9, 0.5)
    X = np.random.default_rng(0).uniform(-1.5, 1.5, size=(2, 40))
    ev, Phi = ke.koopman_eigenfunctions(sm.koopman_matrix(), _psi, X)
    np.testing.assert_allclose(ev.real, [0.9, 0.81, 0.5], atol=1e-14)
    _, Phi_next = ke.koopman_eigenfunctions(sm.koopman_matrix(), _psi, sm.step(X, None))
    np.testing.assert_allclose(Phi_next, ev[:, None] * Phi, atol=1e-13)
    for phi, exact in zip(Phi, [X[0], X[0] ** 2, X[1] - X[0] ** 2], strict=True):
        scale = (phi.real @ exact) / (exact @ exact)      # any nonzero multiple
        np.testing.assert_allclose(phi.real, scale * exact, atol=1e-12)


def test_complex_eigenvalues_keep_the_eigenfunction_property():
    rng = np.random.default_rng(1)
    Q = rng.normal(size=(3, 3))
    D = np.array([[0.0, -0.8, 0.0], [0.8, 0.0, 0.0], [0.0, 0.0, 0.5]])
    A = Q @ D @ np.linalg.inv(Q)
    X = rng.normal(size=(3, 10))
    ev, Phi = ke.koopman_eigenfunctions(A, lambda Z: Z, X)
    _, Phi_next = ke.koopman_eigenfunctions(A, lambda Z: Z, A @ X)
    assert np.all(np.diff(np.abs(ev)) <= 1e-12)                 # sorted by decreasing modulus
    np.testing.assert_allclose(Phi_next, ev[:, None] * Phi, atol=1e-12)
    # each w_i is scaled so that its largest entry is 1
    _, W = ke.koopman_eigenfunctions(A, lambda Z: Z, np.eye(3))
    np.testing.assert_allclose(np.max(np.abs(W), axis=1), 1.0, atol=1e-14)


@pytest.mark.parametrize("A, psi, X, word", [
    (np.ones((2, 3)), lambda Z: Z, np.ones((2, 1)), "`A`"),
    (np.eye(2), "not a function", np.ones((2, 1)), "`psi`"),
    (np.eye(3), lambda Z: Z, np.ones((2, 4)), "psi(X)"),
])
def test_bad_inputs_raise(A, psi, X, word):
    with pytest.raises(ValueError, match=re.escape(word)):
        ke.koopman_eigenfunctions(A, psi, X)
