"""Checks for unit 07 (landing a rocket): the fuel of a thrust-acceleration profile, the
lift's drag observables and the shrinking-horizon rule.

Each check compares the learner's function with koopedu's reference
(:mod:`koopedu.landing.lift`, :mod:`koopedu.landing.horizon`) on seeded random inputs and says which tolerance it used.
See :mod:`koopedu.checks._core`.
"""

from __future__ import annotations

import numpy as np

from ..landing.horizon import horizon_schedule
from ..landing.lift import LanderLift
from ..landing.lift import fuel_from_slack as _fuel_reference
from ..systems.lander import LanderParams, PlanarLander, VerticalLander
from ._core import CheckReport, run_check

__all__ = ["fuel_from_slack", "drag_features", "horizon_rule"]


def fuel_from_slack(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(sigma, dt, m0, isp, g0) -> fuel`` (kg).

    With zeta = ln m and zeta' = -|a| / (Isp g0), the fuel of slacks sigma_k = |a_k| held
    for dt each is m0 (1 - exp(-dt sum(sigma) / (Isp g0))). Properties: a float; equal to
    the reference on random profiles, dt, m0, isp and g0 (relative 1e-10); zero for zero
    thrust; not the linearized m0 dt sum(sigma) / (Isp g0) (a few % too high here).
    """
    rng = np.random.default_rng(seed)
    p = LanderParams()

    def body(case):
        sigma = rng.uniform(7.5, 28.0, 40)
        out = fn(sigma, 0.5, p.m0, p.isp, p.g0)
        ok = np.ndim(out) == 0 and np.isfinite(float(out))
        case("returns a number", ok, f"returned {out!r}",
             "return a single float (kg), e.g. float(m0 * (1 - np.exp(...)))", stop=True)
        worst = 0.0
        for _ in range(5):
            s = rng.uniform(0.0, 30.0, rng.integers(5, 60))
            dt = float(rng.uniform(0.1, 1.0))
            m0 = float(rng.uniform(2e4, 6e4))
            isp = float(rng.uniform(250.0, 450.0))
            g0 = float(rng.uniform(9.0, 10.0))  # so that a hard-coded 9.81 is caught
            ref = _fuel_reference(s, dt, m0, isp, g0)
            got = float(fn(s, dt, m0, isp, g0))
            err = abs(got - ref) / max(ref, 1e-12)
            worst = max(worst, err if np.isfinite(err) else np.inf)  # nan must not pass
        case("matches the reference", worst <= 1e-10,
             f"max relative error {worst:.1e} <= 1e-10 on 5 random profiles (random dt, m0, "
             "isp and g0)",
             "zeta_f = zeta_0 - dt sum(sigma) / (isp g0); the fuel is m0 - exp(zeta_f)")
        zero = float(fn(np.zeros(10), 0.5, p.m0, p.isp, p.g0))
        case("no thrust, no fuel", abs(zero) <= 1e-9, f"fuel {zero:.3g} kg for sigma = 0",
             "the fuel must vanish when every sigma_k is 0")
        lin = p.m0 * 0.5 * np.sum(sigma) / (p.isp * p.g0)
        case("exact, not linearized", abs(float(out) - lin) > 1e-3 * lin,
             f"yours {float(out):.1f} kg, the linearization m0 dt sum(sigma)/(Isp g0) "
             f"{lin:.1f} kg",
             "the mass decays exponentially: m_f = m0 exp(-dt sum(sigma) / (Isp g0))")

    return run_check("fuel_from_slack", body, verbose=verbose)


def _random_states(rng, d, K):
    h = rng.uniform(0.0, 3500.0, K)
    v = rng.uniform(-300.0, 150.0, (d, K))
    zeta = np.log(rng.uniform(49e3, 55e3, K))
    if d == 2:
        return np.vstack([rng.uniform(-200, 1200, K), h, v, zeta])
    return np.vstack([h, v, zeta])


def drag_features(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(X, k_drag, beta) -> F``, the lift's features for landing.

    X has shape (2d+1, K) with rows [r (d), v (d), zeta = ln m] (altitude is row d-1);
    F has shape (d+3, K): [1; q v (d rows); q |v|^2; exp(-beta h)] with
    q = k_drag exp(-beta h - zeta) |v|. Compared with :class:`LanderLift` for d = 2 and
    d = 1 (relative 1e-10).
    """
    rng = np.random.default_rng(seed)

    def body(case):
        for lander in (PlanarLander(), VerticalLander()):
            lift = LanderLift(lander)
            d = lift.d
            X = _random_states(rng, d, 25)
            ref = lift.features(X)
            out = np.asarray(fn(X, lift.k_drag, lift.beta), dtype=float)
            case(f"shape (d = {d})", out.shape == ref.shape,
                 f"returned {out.shape}, expected {ref.shape}",
                 "stack 1, the d components of q v, q |v|^2 and exp(-beta h) as rows",
                 stop=True)
            err = np.max(np.abs(out - ref) / np.maximum(np.abs(ref), 1e-12), axis=1)
            err = np.where(np.isfinite(err), err, np.inf)  # nan or inf must not pass
            names = ["1"] + [f"q v[{i}]" for i in range(d)] + ["q |v|^2", "exp(-beta h)"]
            bad = [n for n, e in zip(names, err, strict=True) if not e <= 1e-10]
            case(f"values (d = {d})", not bad,
                 f"max relative error {np.max(err):.1e} <= 1e-10"
                 + (f"; wrong rows: {', '.join(bad)}" if bad else ""),
                 "h is row d-1, v rows d..2d-1, zeta row 2d; q = k_drag exp(-beta h - zeta) |v|"
                 " with |v| the norm over the d velocity rows")

    return run_check("drag_features", body, verbose=verbose)


def horizon_rule(fn, *, verbose: bool = True, seed: int = 0) -> CheckReport:
    """Check ``fn(n_start, n_steps) -> Np`` (int array of shape (n_steps,)), the
    shrinking horizon: Np_k = max(n_start - k, 1). Compared with
    :func:`koopedu.landing.horizon.horizon_schedule` (exact)."""
    rng = np.random.default_rng(seed)

    def body(case):
        out = np.asarray(fn(40, 45))
        ref = horizon_schedule(40, 45)
        case("shape", out.shape == ref.shape, f"returned {out.shape}, expected {ref.shape}",
             "one horizon per control step k = 0 .. n_steps-1", stop=True)
        whole = bool(np.all(out == np.round(out)))
        case("integer horizons", whole,
             "every entry is a whole number of periods" if whole
             else f"non-integer entries, e.g. {out[out != np.round(out)][:3].tolist()}",
             "use integer arithmetic")
        case("shrinks by one period per step", np.array_equal(out[:40], ref[:40]),
             f"first steps {out[:5].tolist()} (expected {ref[:5].tolist()})",
             "the terminal time stays fixed, so the time to go falls by dt each step")
        case("never below one period", np.array_equal(out, ref),
             f"last steps {out[-6:].tolist()} (expected {ref[-6:].tolist()})",
             "after the planned touchdown time keep a horizon of 1 (np.maximum)")
        worst = 0.0
        for _ in range(5):
            n0, n = int(rng.integers(1, 80)), int(rng.integers(1, 100))
            got = np.asarray(fn(n0, n), dtype=float)
            ref = horizon_schedule(n0, n)
            worst = max(worst, float(np.max(np.abs(got - ref))) if got.shape == ref.shape
                        else np.inf)
        case("random cases", worst == 0.0, f"max difference {worst:g} periods on 5 random cases",
             "Np_k = max(n_start - k, 1)")

    return run_check("horizon_rule", body, verbose=verbose)
