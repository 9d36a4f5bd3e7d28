"""Checks for unit 00 (welcome): the RK4 step and the cart-pendulum energy.

Each check compares the learner's function on seeded random inputs with the values the
master's answer gave on them (stored by ``koopedu release``, :mod:`._expected`), tests
properties that need no stored value (shapes, the convergence order, conservation), and
says which tolerance it used. See :mod:`koopedu.course.checks._core`.
"""

from __future__ import annotations

import numpy as np

from koopedu.course.guard import reference_for
from koopedu.systems import CartPendulum, PendulumParams, VanDerPol
from koopedu.systems import rk4_step as _rk4_library

from ._core import CheckReport, answers, run_check
from ._expected import Answer

_RK4 = Answer("unit00.rk4_step")
_ENERGY = Answer("unit00.pendulum_energy")

__all__ = ["rk4_step", "pendulum_energy", "reference"]


def _linear_rhs(A, B):
    return lambda x, u: A @ x + B @ u


def rk4_step(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(f, x, u, dt) -> x_next``, one classical Runge-Kutta step (zero-order hold).

    Properties: the output has the shape of ``x``; it matches the master's step on a
    random linear system and on Van der Pol with 5 states as columns (to 1e-12, relative);
    x and u are unchanged by the call; the global error on dx/dt = -x over 1 s shrinks
    like dt^4 (observed order between 3.7 and 4.3), which Euler (order 1) or a wrong last
    stage (order 2, the bug in Korda and Mezic's code) cannot reach.
    """
    rng = np.random.default_rng(seed)

    def body(case):
        n, m = 3, 1
        A = rng.normal(size=(n, n))
        B = rng.normal(size=(n, m))
        f = _linear_rhs(A, B)
        x = rng.normal(size=n)
        u = rng.normal(size=m)
        dt = 0.1
        x_before, u_before = x.copy(), u.copy()
        out = np.asarray(fn(f, x, u, dt), dtype=float).copy()
        case("shape", out.shape == x.shape, f"returned shape {out.shape}, expected {x.shape}",
             "the step returns the next state, an array shaped like x (not a slope or a "
             "list of stages)", stop=True)
        unchanged = np.array_equal(x, x_before) and np.array_equal(u, u_before)
        case("x and u unchanged", unchanged,
             "the caller's state and input are as they were" if unchanged else
             "your step changed the caller's x or u",
             "return a new array, x + dt / 6 * (...), instead of updating x in place "
             "(x += ... changes the state the caller still holds)")
        x, u = x_before, u_before
        ref = _RK4.value("linear system", lambda rk4: rk4(f, x, u, dt), A, B, x, u, dt)
        err = float(np.max(np.abs(out - ref)) / max(1.0, np.max(np.abs(ref))))
        one_ok = err <= 1e-12
        case("linear system, one step", one_ok, f"max relative error {err:.2e} <= 1e-12",
             "compare each stage with the scheme in the text: where each of k2, k3, k4 is "
             "evaluated (which earlier stage, which fraction of dt) and the weights of the "
             "final combination")
        vdp = VanDerPol()
        X = rng.uniform(-1, 1, size=(2, 5))
        U = rng.uniform(-1, 1, size=(1, 5))
        out = np.asarray(fn(vdp._rhs, X.copy(), U.copy(), 0.05), dtype=float)
        ref = _RK4.value("Van der Pol", lambda rk4: rk4(vdp._rhs, X, U, 0.05), X, U, 0.05)
        err = float(np.max(np.abs(out - ref))) if out.shape == ref.shape else np.inf
        hint = ("the single state is right but columns are not: use only f, x, u and dt "
                "with array arithmetic (no loops over rows, no fixed shapes)") if one_ok else (
                "the formula is wrong already for one state (see the case above); fix the "
                "stages first")
        case("Van der Pol, 5 states as columns", err <= 1e-12,
             f"max error {err:.2e} <= 1e-12 (x of shape (2, 5), u of shape (1, 5))", hint)
        decay = lambda x, u: -x  # noqa: E731 - exact solution exp(-t)
        dts = np.array([0.2, 0.1, 0.05])
        errors = []
        for h in dts:
            xk = np.array([1.0])
            for _ in range(int(round(1.0 / h))):
                xk = np.asarray(fn(decay, xk, np.zeros(1), h), dtype=float)
            errors.append(abs(xk[0] - np.exp(-1.0)))
        errors = np.array(errors)
        with np.errstate(divide="ignore", invalid="ignore"):
            orders = np.log2(errors[:-1] / errors[1:])
        order = float(np.mean(orders)) if np.all(np.isfinite(orders)) else float("nan")
        case("fourth-order convergence", 3.7 <= order <= 4.3,
             f"observed order {order:.2f} on dx/dt = -x over 1 s (expected 4, accepted 3.7-4.3)",
             "an order near 1 is Euler; near 2 or 3 means one stage is wrong")

    return run_check("rk4_step", body, verbose=verbose, blocks="unit00.rk4_step")


def pendulum_energy(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(x, M, m, l, g) -> E``, the cart-pendulum's mechanical energy (J).

    E = 1/2 (M+m) x_dot^2 + m l cos(theta) x_dot theta_dot + 1/2 m l^2 theta_dot^2
    + m g l cos(theta), from the bob position (2.46) of the thesis, x_G = x + l sin(theta),
    y_G = l cos(theta); for x of shape (4,) or (4, T).
    Compared with the master's energy on random states and parameters, gravity included
    (relative tolerance 1e-10); at rest the energy is the potential m g l cos(theta) alone
    (to 1e-12); x is unchanged by the call; and the energy is conserved along a
    frictionless, unforced simulation (relative drift <= 1e-4; RK4 alone gives ~1e-6).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        p = PendulumParams(M=rng.uniform(0.5, 2.0), m=rng.uniform(0.05, 0.5),
                           l=rng.uniform(0.2, 1.0), g=rng.uniform(1.5, 25.0), mu=0.0)
        pend = CartPendulum(p)
        x = np.array([0.1, 0.3, 2.5, -1.2])
        e = np.asarray(fn(x, p.M, p.m, p.l, p.g), dtype=float)
        case("one state gives a number", e.size == 1, f"returned shape {e.shape}",
             "for x of shape (4,) return a scalar", stop=True)
        X = rng.uniform([-1, -2, -2 * np.pi, -5], [1, 2, 2 * np.pi, 5], size=(6, 4)).T
        X_before = X.copy()
        E = np.asarray(fn(X, p.M, p.m, p.l, p.g), dtype=float).copy()
        unchanged = np.array_equal(X, X_before)
        case("x unchanged", unchanged,
             "the caller's states are as they were" if unchanged else
             "your function changed the caller's x",
             "read the state, do not write it: wrapping theta or scaling in place (x[2] = "
             "..., x *= ...) changes the caller's array")
        X = X_before
        ref = np.asarray(_ENERGY(X, p.M, p.m, p.l, p.g), dtype=float)
        ok_shape = E.shape == ref.shape
        case("states as columns", ok_shape, f"x of shape (4, 6) gave {E.shape}, expected (6,)",
             "index the rows: x_dot = x[1], theta = x[2], theta_dot = x[3]", stop=True)
        err = float(np.max(np.abs(E - ref)) / np.max(np.abs(ref)))
        case("matches the expected energy", err <= 1e-10,
             f"max relative error {err:.2e} <= 1e-10 on 6 random states (theta in [-2 pi, 2 pi]), "
             f"g = {p.g:.2f} m/s^2",
             "differentiate x_G and y_G with the chain rule (theta depends on time), square "
             "and add them, and check every sign and factor 1/2 of the cross term "
             "x_dot theta_dot")
        rest = np.vstack([rng.uniform(-1, 1, 5), np.zeros(5), rng.uniform(-np.pi, np.pi, 5),
                          np.zeros(5)])
        Er = np.asarray(fn(rest.copy(), p.M, p.m, p.l, p.g), dtype=float)
        potential = p.m * p.g * p.l * np.cos(rest[2])
        err = (float(np.max(np.abs(Er - potential))) / (p.m * p.g * p.l)
               if Er.shape == potential.shape else np.inf)
        case("at rest: the potential m g l cos(theta)", err <= 1e-12,
             f"5 states at rest (x_dot = theta_dot = 0): max error {err:.1e} <= 1e-12, in "
             "units of m g l",
             "with no motion only the potential is left: m g l cos(theta), the bob's height "
             "l cos(theta) above the pivot, with the g you are given")
        X = pend.simulate(np.array([0.0, 0.0, 0.5, 0.0]), np.zeros((1, 200)), 0.01)
        E = np.asarray(fn(X.copy(), p.M, p.m, p.l, p.g), dtype=float)
        drift = float(np.ptp(E) / np.max(np.abs(E)))
        case("conserved without friction and input", drift <= 1e-4,
             f"relative drift {drift:.1e} <= 1e-4 over 2 s from theta = 0.5 rad (RK4, dt = 0.01 s)",
             "an energy that changes along the motion has a wrong term")

    return run_check("pendulum_energy", body, verbose=verbose, blocks="unit00.pendulum_energy")


@reference_for("unit00.pendulum_energy")
def _energy_library(x, M, m, l, g):  # noqa: E741 - the thesis's name for the length
    """The library's :meth:`koopedu.CartPendulum.energy` with the exercise's signature."""
    return CartPendulum(PendulumParams(M=M, m=m, l=l, g=g)).energy(x)


#: What the cells after an unfinished exercise use: the library's routine, with the
#: exercise's signature (:func:`koopedu.course.checks.fallback`).
_ANSWERS = {"rk4_step": _rk4_library, "pendulum_energy": _energy_library}


reference = answers(_ANSWERS)
