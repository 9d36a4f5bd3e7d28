"""Koopman MPC landing benchmark (unit 07, issue 5): a dispersion campaign and the
failure modes of a naive design.

Run from the repository root::

    MPLBACKEND=Agg /tmp/venv/bin/python benchmarks/landing.py            # 20 starts
    MPLBACKEND=Agg /tmp/venv/bin/python benchmarks/landing.py --n 5      # quicker

It fits the Koopman model (koopedu.landing.koopman.fit_landing_model), lands the planar
vehicle (REFERENCES.md s.4) from N dispersed initial conditions (altitude +-5 %, speed
+-10 m/s, flight-path angle +-2 deg, downrange +-100 m), scores every landing against the
fuel-optimal plan from the same start (koopedu.landing.fuel_optimal), and prints and writes
``benchmarks/results/landing.md``: the campaign table (success, touchdown speeds, fuel
gaps), the per-step controller time, the three failure modes on the nominal start
(no thrust reserve, a horizon that does not shrink, no bias correction under a model
bias), and the time of the dense (condensed, 2.44) form relative to the sparse one,
measured in the same process (machine load makes absolute times noisy).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import koopedu as ke
from koopedu.landing import koopman as lk


def campaign(n: int, seed: int):
    lander = ke.PlanarLander()
    t0 = time.perf_counter()
    model = lk.fit_landing_model(lander, dt=0.5, seed=0)
    t_fit = time.perf_counter() - t0
    ctrl = lk.KoopmanLandingMPC(model, lander)
    X0 = ke.landing.dispersed_initial_states(n, seed=seed, lander=lander)
    t0 = time.perf_counter()
    result = lk.run_campaign(ctrl, X0)
    t_total = time.perf_counter() - t0
    return lander, model, ctrl, result, t_fit, t_total


def failure_modes(lander, model):
    """The nominal start flown with each design rule switched off in turn (planar), and
    the bias case in 1-D, where the model is fitted with 3 % too much gravity."""
    x0 = lander.reference_initial_state()
    plan = ke.landing.fuel_optimal(lander, x0)
    rows = []
    cases = [("full design", {}),
             ("no thrust reserve (reserve=0)", {"reserve": 0.0}),
             ("fixed horizon (shrink_horizon=False)", {"shrink_horizon": False}),
             ("no bias correction (exact model)", {"bias_correction": False})]
    for label, kw in cases:
        run = lk.land(lk.KoopmanLandingMPC(model, lander, **kw), x0)
        rows.append((f"planar: {label}", ke.landing.score(run, optimum=plan)))
    one = ke.VerticalLander()
    biased = lk.fit_landing_model(ke.VerticalLander(one.params.replace(g=1.03 * one.params.g)),
                                  dt=0.5, seed=0)
    plan1 = ke.landing.bang_bang(one)
    for label, kw in [("model with g +3 %, bias correction on", {}),
                      ("model with g +3 %, bias_correction=False", {"bias_correction": False}),
                      ("exact model, reserve=0", {"reserve": 0.0})]:
        mdl = biased if "g +3" in label else lk.fit_landing_model(one, dt=0.5, seed=0)
        run = lk.land(lk.KoopmanLandingMPC(mdl, one, **kw), one.reference_initial_state())
        rows.append((f"vertical: {label}", ke.landing.score(run, optimum=plan1)))
    return rows


def dense_vs_sparse(lander, model, horizons=(20, 40, 80), repeats: int = 5):
    """Median time of one SOCP solve from the nominal start, both forms, interleaved so
    that both see the same machine load. Returns {Np: (t_sparse, t_dense, J_sparse, J_dense)}."""
    xi = lk.log_mass_state(lander.reference_initial_state())
    ctrls = {form: lk.KoopmanLandingMPC(model, lander, form=form, horizon_range=(4.0, 60.0))
             for form in ("sparse", "dense")}
    out = {}
    for Np in horizons:
        times = {form: [] for form in ctrls}
        cost = {}
        for _ in range(repeats):
            for form, ctrl in ctrls.items():
                t0 = time.perf_counter()
                cost[form] = ctrl.solve(xi, Np).cost
                times[form].append(time.perf_counter() - t0)
        out[Np] = (float(np.median(times["sparse"])), float(np.median(times["dense"])),
                   cost["sparse"], cost["dense"])
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20, help="number of dispersed starts (20)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the dispersion (0)")
    ap.add_argument("--no-failure-modes", action="store_true")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "landing.md"))
    args = ap.parse_args()

    lander, model, ctrl, result, t_fit, t_total = campaign(args.n, args.seed)
    summ = result.summary
    steps = result.step_times
    gaps = np.array([r.fuel_gap_pct for r in result.reports])
    lines = ["# Koopman MPC landing benchmark", "",
             f"`MPLBACKEND=Agg python benchmarks/landing.py --n {args.n} --seed {args.seed}`", "",
             f"Controller: `{ctrl!r}`; model `{model!r}`, fitted in {t_fit:.2f} s.", "",
             f"## Dispersion campaign: {args.n} starts (altitude +-5 %, speed +-10 m/s, "
             "flight-path angle +-2 deg, downrange +-100 m)", "",
             summ.table(), "",
             f"Mean fuel gap {np.mean(gaps):+.2f} % (max {np.max(gaps):+.2f} %); "
             f"{int(np.sum(gaps <= 5.0))} of {args.n} within 5 %, "
             f"{int(np.sum(gaps <= 10.0))} within 10 %.", "",
             f"Controller time per control step (dt = {ctrl.dt} s): median "
             f"{1e3 * np.median(steps):.1f} ms, 95th percentile {1e3 * np.percentile(steps, 95):.1f} ms, "
             f"max {1e3 * np.max(steps):.1f} ms over {steps.size} steps; t_go search at the "
             f"start: median {np.median([r.info['search_time'] for r in result.runs]):.2f} s; "
             f"campaign wall time {t_total:.1f} s (including the optimum of each start).", ""]
    ds = dense_vs_sparse(lander, model)
    lines += ["## Dense (condensed, 2.44) vs sparse (2.39) form", "",
              "One SOCP from the nominal start (median of 5, interleaved):", "",
              "| Np | sparse [ms] | dense [ms] | dense / sparse | J sparse | J dense |",
              "|---:|---:|---:|---:|---:|---:|"]
    for Np, (ts, td, js, jd) in ds.items():
        lines.append(f"| {Np} | {1e3 * ts:.1f} | {1e3 * td:.1f} | {td / ts:.2f} | {js:.4f} | "
                     f"{jd:.4f} |")
    lines.append("")
    if not args.no_failure_modes:
        lines += ["## Failure modes (nominal start)", "",
                  "| case | event | success | speed [m/s] | miss [m] | fuel [kg] | gap [%] |",
                  "|---|---|:---:|---:|---:|---:|---:|"]
        for label, rep in failure_modes(lander, model):
            lines.append(f"| {label} | {rep.event} | {'yes' if rep.success else 'no'} | "
                         f"{rep.touchdown_speed:.2f} | {rep.miss:.2f} | {rep.fuel:.1f} | "
                         f"{rep.fuel_gap_pct:+.2f} |")
        lines.append("")
    text = "\n".join(lines)
    print(text)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
