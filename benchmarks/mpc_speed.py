"""Speed of Koopman MPC against nonlinear MPC on the cart-pendulum (thesis 3.4-3.6, Table 3.5).

Run:  python benchmarks/mpc_speed.py            (about 1-3 minutes on 2 cores)
      python benchmarks/mpc_speed.py --quick    (fewer steps, for a smoke test)
      python benchmarks/mpc_speed.py --dense-only   (only the dense DAQP rows, with and
                                                 without the soft output bound; no file)
      python benchmarks/mpc_speed.py --step-and-build   (only the per-step breakdown and the
                                                 construction table; no file)

Measures, in one process on one machine, the median time per closed-loop step of

* KoopmanMPC, direct path (the precomputed dense QP (2.42) handed to DAQP, and to OSQP),
  including the lift z0 = psi(x_k), without output bounds and with the thesis's soft
  bound |y| <= 0.8 m (one slack per step: 100 more QP variables);
* KoopmanMPC through the compiled CVXPY problem (DPP parameters, OSQP);
* NonlinearMPC with CasADi + IPOPT (multiple shooting, RK4, SX, warm-started);
* NonlinearMPC with SLSQP single shooting and finite differences (a few steps only: the
  analogue of the thesis's fmincon);

and the ratios to the direct path, the tracking RMSE of the full 10 s step reference
(-0.3 m to +0.3 m at 2.5 s) for Koopman MPC and IPOPT, and the time per step of the dense
QP for lift sizes N = 25 ... 400 at Np = 100 (flat in N: the QP has m Np = 100 variables
whatever N is, thesis 2.7.3).

Also, for the dense DAQP step (Np = 100, N = 104, lift included), the median time per step
of each part (the lift, the QP data q = G^T z_0 + D r, the DAQP solve, the rest: the
record, its predicted outputs and cost), against the controller's common path
(``LinearMPC.control_from``: ``settle`` and ``tracking_cost``) in the same run; and the
construction time and tracemalloc peak of the dense controller for N = 300, Np = 200 and
N = 1000, Np = 100, built from the products C A^i against the same
controller built from Abar and Bbar (:func:`koopedu.mpc.condense.prediction_matrices`,
the construction before the recursion and unit 04's teaching path), with the ratio.
Writes benchmarks/results/mpc_speed.md.

Setup (thesis 3.3-3.4 and Table 3.4): dt = 0.01 s, 20 x 1000 steps of the sinusoids
(3.3) from [0, 0, pi, 0], inverse-quadratic RBFs (eps = 1) centred on random data points
plus the state, ridge 1e-8; Np = 100, Q = 120, R = 0.01, |u| <= 1 (and |y| <= 0.8 m for
the bounded rows). The cart-pendulum has the physical parameters of
:class:`koopedu.CartPendulum`, not the thesis's Table 3.1 (see that class).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

import koopedu as ke

DT = 0.01
X0 = np.array([0.0, 0.0, np.pi, 0.0])
KW = dict(Q=120.0, R=0.01, u_min=-1.0, u_max=1.0, output=[0])
BOUNDED = dict(KW, y_min=-0.8, y_max=0.8)            # soft, one slack per step
HORIZON = 100
RESULTS = Path(__file__).resolve().parent / "results" / "mpc_speed.md"


def pendulum_model(data, n_lift: int, seed: int = 0):
    """The state plus n_lift - 4 inverse-quadratic RBFs: a lift of dimension n_lift."""
    lift = ke.RBFLift.from_data(data.X, n_lift - 4, "inverse_quadratic", eps=1.0, seed=seed)
    return ke.edmd(data, lift, ridge=1e-8)


def run(controller, ref, n_steps, label):
    t0 = time.perf_counter()
    r = ke.closed_loop(ke.CartPendulum(), controller, X0, ref, n_steps, DT, progress=False,
                       label=label)
    r.info["wall"] = time.perf_counter() - t0
    return r


def output_bound_table(model, n_steps):
    """Markdown rows: the dense DAQP step without and with the soft bound |y| <= 0.8 m
    (one slack per step), on the step reference (bound never binds) and on the sine of
    amplitude 1 m (it binds near the peaks)."""
    refs = {"step": ke.signals.step_reference(1000, DT),
            "sine": ke.signals.sine_reference(1000, DT, amplitude=1.0, period=5.0)}
    lines = ["| reference | output bound | QP variables | median ms/step | steps where the "
             "bound binds | RMSE [m] |", "|---|---|---|---|---|---|"]
    for name, ref in refs.items():
        base = None
        for label, kw in [("none", KW), ("soft, |y| <= 0.8", BOUNDED)]:
            ctrl = ke.KoopmanMPC(model, HORIZON, **kw)
            r = run(ctrl, ref, n_steps, f"{name}, {label}")
            med = r.median_solve_time()
            base = med if base is None else base
            binds = int(np.sum(np.any(np.abs(r.y_pred[0, :, 1:]) >= 0.8 - 1e-6, axis=1)))
            lines.append(f"| {name} | {label} | {ctrl.n_var} | {1e3 * med:.3f} "
                         f"({med / base:.2f}x) | {binds} of {r.n_steps} | {r.rmse():.4f} |")
    return lines


class AbarBbarMPC(ke.KoopmanMPC):
    """The dense controller built as before the recursion (the baseline): the
    powers A^i, Abar and Bbar of (2.44) by the teaching path
    (:func:`koopedu.mpc.condense.prediction_matrices`), then H, G, D by
    :func:`koopedu.mpc.condense.condensed_cost` and the output maps (I (x) C) Abar,
    (I (x) C) Bbar. O(Np N^2) memory; the same QP up to rounding."""

    def _condense(self):
        from koopedu.mpc import condense

        Np, q = self.horizon, self.n_con
        Abar, Bbar = condense.prediction_matrices(self.A, self.B, Np)
        H, G, D = condense.condensed_cost(Abar, Bbar, self.Cy, self.Q, self.R, self.QN, Np)
        Ly, My = condense.output_prediction_matrices(Abar, Bbar, self.Cy, Np)
        Ayc, Byc = condense.output_prediction_matrices(Abar, Bbar, self.Cc, Np)
        return H, G, D, Ly, My, Ayc[q:], Byc[q:]


def construction_table(sizes=((300, 200), (1000, 100))):
    """Markdown rows: build time and tracemalloc peak of the dense controller (m = 1,
    |u| <= 1, one tracked output) from the products C A^i against Abar/Bbar."""
    import tracemalloc

    lines = ["| N | Np | construction | build time [s] | tracemalloc peak [MB] | "
             "H: max difference |", "|---|---|---|---|---|---|"]
    for N, Np in sizes:
        rng = np.random.default_rng(1)
        A = 0.9 * np.linalg.qr(rng.normal(size=(N, N)))[0]       # stable, |eig| = 0.9
        model = ke.KoopmanPredictor(A, rng.normal(size=(N, 1)) / np.sqrt(N), np.eye(2, N),
                                    ke.IdentityLift(N), dt=0.1)
        kw = dict(Q=1.0, R=0.1, u_min=-1.0, u_max=1.0, output=[0])
        res, H = {}, {}
        for label, cls in [("Abar, Bbar (before)", AbarBbarMPC),
                           ("C A^i recursion (now)", ke.KoopmanMPC)]:
            cls(model, 3, **kw)                                     # imports, solver set-up
            t0 = time.perf_counter()
            H[label] = cls(model, Np, **kw).H
            elapsed = time.perf_counter() - t0
            tracemalloc.start()
            cls(model, Np, **kw)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            res[label] = (elapsed, peak)
        (t_old, m_old), (t_new, m_new) = res.values()
        err = np.max(np.abs(H["Abar, Bbar (before)"] - H["C A^i recursion (now)"]))
        for label, (elapsed, peak) in res.items():
            lines.append(f"| {N} | {Np} | {label} | {elapsed:.3f} | {peak / 1e6:.1f} | "
                         f"{err:.1e} |")
        lines.append(f"| {N} | {Np} | ratio before / now | {t_old / t_new:.1f}x | "
                     f"{m_old / m_new:.0f}x | |")
    return lines


def step_breakdown(model, ref, n_steps, repeats=5):
    """Markdown rows: median microseconds per step of each part of the dense DAQP step
    (lift, QP data, solve, the rest), replayed on the states of a closed-loop run, and the
    whole step by the common path (settle) in the same run."""
    from koopedu.loop import preview_window
    from koopedu.mpc._linear import LinearMPC

    mpc = ke.KoopmanMPC(model, HORIZON, **KW)
    r = run(mpc, ref, n_steps, "breakdown")
    xs = [np.array(r.x[:, k]) for k in range(r.n_steps)]
    wins = [preview_window(ref, k, HORIZON) for k in range(r.n_steps)]
    clock = time.perf_counter
    parts = np.empty((repeats, len(xs), 4))
    common = np.empty((repeats, len(xs)))
    for rep in range(repeats):
        mpc.reset()
        for k, (x, w) in enumerate(zip(xs, wins, strict=True)):
            t0 = clock()
            z = mpc.initial_state(x)                                 # lift
            t1 = clock()
            z0, _, q = mpc._linear_term(z, w)                        # QP data
            t2 = clock()
            res = mpc._solve_direct(z0, q)                           # DAQP update + solve
            t3 = clock()
            sol = mpc._record(res, t1)                               # the rest of control_from
            mpc.last, mpc._previous_u = sol, sol.u
            sol.u[:, 0].copy()
            t4 = clock()
            parts[rep, k] = (t1 - t0, t2 - t1, t3 - t2, t4 - t3)
        mpc.reset()
        for k, (x, w) in enumerate(zip(xs, wins, strict=True)):
            t0 = clock()
            LinearMPC.control_from(mpc, mpc.initial_state(x), w)      # settle, tracking_cost
            common[rep, k] = clock() - t0
    med = np.median(parts, axis=1).min(axis=0)            # best of the repeats' medians
    total = np.median(parts.sum(axis=2), axis=1).min()
    base = np.median(common, axis=1).min()
    lines = ["| part of the step | median us/step |", "|---|---|"]
    for name, v in zip(["lift z_0 = psi(x)", "QP data q = G^T z_0 + D r",
                        "solve (DAQP update + solve)",
                        "the rest (clip, y_pred, cost, record)"], med, strict=True):
        lines.append(f"| {name} | {1e6 * v:.1f} |")
    lines.append(f"| **total (median of the per-step sums)** | **{1e6 * total:.1f}** |")
    lines.append(f"| closed_loop's own median of control() | {1e6 * r.median_solve_time():.1f} |")
    lines.append(f"| common path (LinearMPC.control_from: settle), lift included | "
                 f"{1e6 * base:.1f} (ratio common / direct {base / total:.2f}) |")
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer steps (smoke test)")
    ap.add_argument("--slsqp-steps", type=int, default=3)
    ap.add_argument("--dense-only", action="store_true",
                    help="only the dense DAQP rows, with and without output bounds")
    ap.add_argument("--step-and-build", action="store_true",
                    help="only the per-step breakdown and the construction table")
    args = ap.parse_args(argv)
    n_steps = 200 if args.quick else 1000
    n_size_steps = 100 if args.quick else 300

    pend = ke.CartPendulum()
    data = ke.collect(pend, X0, ke.signals.sinusoids(20, 1000, DT, seed=0), DT)
    model = pendulum_model(data, 104)
    ref = ke.signals.step_reference(1000, DT)           # -0.3 -> +0.3 m at 2.5 s, 10 s

    step_lines = step_breakdown(model, ref, n_steps)
    build_lines = construction_table()
    if args.step_and_build:
        print("\n".join(step_lines + [""] + build_lines))
        return
    bound_lines = output_bound_table(model, n_steps)
    if args.dense_only:
        print("\n".join(bound_lines))
        return
    runs = {}
    runs["KoopmanMPC direct (DAQP)"] = run(ke.KoopmanMPC(model, HORIZON, **KW), ref, n_steps,
                                           "KoopmanMPC direct (DAQP)")
    runs["KoopmanMPC direct (OSQP)"] = run(ke.KoopmanMPC(model, HORIZON, solver="osqp", **KW),
                                           ref, n_steps, "KoopmanMPC direct (OSQP)")
    runs["KoopmanMPC CVXPY (OSQP)"] = run(ke.KoopmanMPC(model, HORIZON, path="cvxpy", **KW),
                                          ref, n_steps, "KoopmanMPC CVXPY (OSQP)")
    runs["NonlinearMPC ipopt"] = run(ke.NonlinearMPC(pend, DT, HORIZON, **KW), ref, n_steps,
                                     "NonlinearMPC ipopt")
    runs["NonlinearMPC slsqp"] = run(ke.NonlinearMPC(pend, DT, HORIZON, method="slsqp", **KW),
                                     ref, args.slsqp_steps, "NonlinearMPC slsqp")

    base = runs["KoopmanMPC direct (DAQP)"].median_solve_time()
    lines = []
    lines.append("# Koopman MPC vs nonlinear MPC: time per step (cart-pendulum, Np = 100)\n")
    lines.append(f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} "
                 f"cores, Python {platform.python_version()}; load average at start "
                 f"{os.getloadavg()[0]:.1f}. Command: `python benchmarks/mpc_speed.py"
                 f"{' --quick' if args.quick else ''}`.\n")
    lines.append("| controller | steps | median ms/step | ratio to direct (DAQP) | "
                 "tracking RMSE [m] | failed |")
    lines.append("|---|---|---|---|---|---|")
    for name, r in runs.items():
        med = r.median_solve_time()
        rm = f"{r.rmse():.4f}" if r.n_steps == n_steps else "(few steps)"
        lines.append(f"| {name} | {r.n_steps} | {1e3 * med:.3f} | {med / base:.1f} | {rm} | "
                     f"{r.n_failed} |")
    rk, rn = runs["KoopmanMPC direct (DAQP)"], runs["NonlinearMPC ipopt"]
    lines.append("")
    lines.append(f"RMSE ratio Koopman / IPOPT on the {n_steps * DT:g} s step: "
                 f"{rk.rmse() / rn.rmse():.3f} (target <= 1.2). max |u| Koopman: "
                 f"{np.max(np.abs(rk.u)):.6f} (bound 1).")
    lines.append(f"Whole {n_steps * DT:g} s simulation: Koopman direct "
                 f"{rk.info['wall']:.2f} s, IPOPT {rn.info['wall']:.2f} s (thesis Table 3.5: "
                 "KMPC 0.69 s, fmincon NMPC 560.2 s). SLSQP extrapolated to 1000 steps: "
                 f"{1000 * runs['NonlinearMPC slsqp'].median_solve_time():.0f} s.\n")

    lines.append("## The dense DAQP step, part by part (Np = 100, N = 104, lift included)\n")
    lines.extend(step_lines)
    lines.append("")
    lines.append("Replayed on the states of a closed-loop run of the step reference, best of 5 "
                 "medians per part. Target: total <= 60 us.\n")
    lines.append("## Construction: the products C A^i against Abar and Bbar\n")
    lines.extend(build_lines)
    lines.append("")
    lines.append("Same controller (m = 1, |u| <= 1, 200 or 100 QP variables), built twice in "
                 "one process: from Abar and Bbar of (2.44) (the powers A^i, Abar, Bbar: "
                 "O(Np N^2) memory, as before) and from the recursion C A^i = (C A^(i-1)) A "
                 "(O(Np p N)). Targets for N = 300, Np = 200: under 60 MB and 0.5 s.\n")
    lines.append("## The soft output bound (dense DAQP, Np = 100)\n")
    lines.extend(bound_lines)
    lines.append("")
    lines.append("One slack per step doubles the QP. A step first solves the box-only QP and "
                 "keeps its plan when it meets the bound (then exactly optimal), then the "
                 "hard-bounded QP, kept when its multipliers are below the l1 weight (the "
                 "exact-penalty certificate); only a step whose bound must be violated "
                 "solves the QP with the slacks.\n")

    # Lift size: the dense QP does not grow with N.
    lines.append("## Time per step against the lift dimension N (Np = 100, DAQP direct)\n")
    lines.append("| N | median ms/step (lift + QP) | ratio to N = 25 |")
    lines.append("|---|---|---|")
    t25 = None
    for N in (25, 50, 100, 200, 400):
        r = run(ke.KoopmanMPC(pendulum_model(data, N), HORIZON, **KW), ref, n_size_steps,
                f"N={N}")
        med = r.median_solve_time()
        t25 = med if t25 is None else t25
        lines.append(f"| {N} | {1e3 * med:.3f} | {med / t25:.2f} |")
    lines.append("")
    lines.append("Targets: direct median <= 0.5 ms/step including the lift; IPOPT / direct "
                 ">= 10; the N = 400 time within 1.5x of the N = 25 time. Timings on a shared "
                 "machine are noisy: compare ratios measured in the same run.")
    text = "\n".join(lines) + "\n"
    print(text)
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(text)
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
