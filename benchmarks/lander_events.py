"""Events inside a control period: accuracy and cost of ways to fly one lander period.

Run from the repository root::

    python benchmarks/lander_events.py            # 300 random periods
    python benchmarks/lander_events.py --n 100    # quicker

Random periods near the ground are flown, both landers, tilt +-0.5 rad, dt 0.05-1 s:
half anywhere near it (altitude 0.01-30 m, vertical speed +-15 m/s, throttle 0-100 %),
half just above it and braking (altitude 0.01-1 m, -4 to 0 m/s, throttle 60-100 %), where
the altitude dips below 0 and comes back inside a period. Methods:

- ``one RK4 step``: one RK4 step over the period and a sign test of the altitude at its
  ends (koopedu before events were searched inside the period);
- ``Lander.advance`` with RK4 sub-steps of at most 0.2, 0.1 (the default) and 0.05 s;
- ``solve_ivp`` (RK45, rtol 1e-8, atol 1e-8) with a terminal touchdown event, free or
  with steps of at most 0.1 s,

and compared with a reference, DOP853 at rtol 1e-12 with steps of at most 2 ms and the
same event (solve_ivp tests an event's sign at the ends of its steps, so without the step
limit it misses the dips too). It reports the
missed and the spurious touchdowns, the largest touchdown-time error, the largest state
error at the end of a period without touchdown, and the time per period relative to
``Lander.advance`` at its default, measured in the same process. It writes
``benchmarks/results/lander_events.md``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import koopedu as ke
from koopedu.systems.base import rk4_step


def cases(n: int, seed: int):
    rng = np.random.default_rng(seed)
    p = ke.LanderParams()
    out = []
    for k in range(n):
        planar = k % 2 == 1
        if k % 4 < 2:      # anywhere near the ground
            h, v = rng.uniform(0.01, 30.0), rng.uniform(-15.0, 15.0)
            T = rng.uniform(0.0, 1.0) * p.thrust_max
        else:              # just above it, descending slowly, braking hard: dips and bounces
            h, v = rng.uniform(0.01, 1.0), rng.uniform(-4.0, 0.0)
            T = rng.uniform(0.6, 1.0) * p.thrust_max
        m = rng.uniform(50_000.0, 55_000.0)
        dt = rng.uniform(0.05, 1.0)
        if planar:
            tilt = rng.uniform(-0.5, 0.5)
            lander = ke.PlanarLander()
            x0 = np.array([0.0, h, rng.uniform(-30.0, 30.0), v, m])
            u = T * np.array([np.sin(tilt), np.cos(tilt)])
        else:
            lander, x0, u = ke.VerticalLander(), np.array([h, v, m]), np.array([T])
        out.append((lander, x0, u, dt))
    return out


def _ivp(lander, x0, u, dt, method, rtol, atol, max_step=np.inf):
    ih = lander._h

    def ground(t, x):
        return x[ih]

    ground.terminal, ground.direction = True, -1
    sol = solve_ivp(lambda t, x: lander.f(x, u), (0.0, dt), x0, method=method, rtol=rtol,
                    atol=atol, events=ground, max_step=max_step)
    if sol.t_events[0].size:
        return sol.t_events[0][0], sol.y_events[0][0], "touchdown"
    return dt, sol.y[:, -1], None


def one_rk4_step(lander, x0, u, dt):
    x1 = np.asarray(rk4_step(lander._rhs, x0, u, dt), float).reshape(x0.shape)
    if lander.touchdown(x0, x1):
        return np.nan, x1, "touchdown"          # found, instant by a root find (not timed)
    return dt, x1, None


def substeps(h_max):
    def fly(lander, x0, u, dt):
        old = lander.max_substep
        lander.max_substep = h_max
        try:
            x1, tau, _, ev = lander.advance(x0, u, dt, saturate=False)
        finally:
            lander.max_substep = old
        return tau, x1, ev
    return fly


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    data = cases(args.n, args.seed)
    ref = [_ivp(lan, x0, u, dt, "DOP853", 1e-12, 1e-10, 2e-3) for lan, x0, u, dt in data]
    methods = {
        "one RK4 step (before)": one_rk4_step,
        "advance, sub-steps <= 0.2 s": substeps(0.2),
        "advance, sub-steps <= 0.1 s (default)": substeps(0.1),
        "advance, sub-steps <= 0.05 s": substeps(0.05),
        "solve_ivp RK45 + event (rtol 1e-8)":
            lambda lan, x0, u, dt: _ivp(lan, x0, u, dt, "RK45", 1e-8, 1e-8),
        "solve_ivp RK45 + event (rtol 1e-8, max step 0.1 s)":
            lambda lan, x0, u, dt: _ivp(lan, x0, u, dt, "RK45", 1e-8, 1e-8, 0.1),
    }
    rows = {}
    for name, fly in methods.items():
        missed = spurious = 0
        t_err, x_err = 0.0, 0.0
        t0 = time.perf_counter()
        results = [fly(lan, x0, u, dt) for lan, x0, u, dt in data]
        elapsed = (time.perf_counter() - t0) / len(data)
        for (t_ref, x_ref, ev_ref), (tau, x1, ev) in zip(ref, results, strict=True):
            if ev_ref == "touchdown" and ev != "touchdown":
                missed += 1
            elif ev_ref != "touchdown" and ev == "touchdown":
                spurious += 1
            elif ev_ref == "touchdown":
                if np.isfinite(tau):
                    t_err = max(t_err, abs(tau - t_ref))
            else:
                x_err = max(x_err, float(np.max(np.abs(x1 - x_ref) / (1.0 + np.abs(x_ref)))))
        rows[name] = (missed, spurious, t_err, x_err, elapsed)
    n_td = sum(r[2] == "touchdown" for r in ref)
    base = rows["advance, sub-steps <= 0.1 s (default)"][4]
    lines = [f"# Events inside a control period ({args.n} random periods, {n_td} with a "
             f"touchdown in the reference)", "",
             "Reference: DOP853, rtol 1e-12, max step 2 ms, terminal touchdown event. "
             "State error: "
             "max |x - x_ref| / (1 + |x_ref|) at the end of the periods without touchdown.",
             "Time per period relative to `Lander.advance` (default), same process.", "",
             "| method | missed | spurious | max touchdown-time error [s] | "
             "max state error | time per period [ms] | time ratio |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for name, (missed, spurious, t_err, x_err, el) in rows.items():
        t_txt = "n/a" if name.startswith("one RK4") else f"{t_err:.1e}"
        lines.append(f"| {name} | {missed} | {spurious} | {t_txt} | {x_err:.1e} | "
                     f"{1e3 * el:.3f} | {el / base:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    out = Path(__file__).parent / "results" / "lander_events.md"
    out.write_text(text)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
