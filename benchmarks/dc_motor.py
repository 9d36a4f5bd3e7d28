"""Korda and Mezic's (2018, section 8.2) DC motor: Koopman MPC from input-output data
against nonlinear MPC, the re-linearized linear MPC and a fixed linear MPC.

Run:  python benchmarks/dc_motor.py            (3 data seeds; a few minutes on 2 cores)
      python benchmarks/dc_motor.py --quick    (one seed, 100 steps, a smoke test)

Setup (the authors' published code): the motor scaled as x1 = current / 10,
x2 = speed / 100, u = input / 4 (:class:`koopedu.DCMotor`), output y = x2, Ts = 0.01 s.
Data: 200 trajectories of 1000 steps from states uniform on [-1, 1]^2, u uniform on
[-1, 1] redrawn every step. Lift: the delay state (y_k, y_{k-1}, u_{k-1}) (n_d = 1) and
100 thin-plate RBFs of it with centres uniform on [-1, 1]^3 (N = 103), fitted by
:func:`koopedu.edmd` (the seed draws the data and the centres). MPC: Np = 100, Q = QN = 1,
R = 0.01, |u| <= 1, hard output bounds (the paper's); the reference is the next sample
held over the horizon (``preview="hold"``, the authors' code). Scenario 1: a step from
-0.3 to 0.3 at 1.5 s with |y| <= 0.6, from x0 = (0, 0.6); scenario 2: 0.5 cos(2 pi t / 3)
with |y| <= 0.4, from x0 = (-0.1, 0.1); 3 s (300 steps) each. Every run starts, as the
authors', with one zero-input step (the delay state needs y_{k-1} and u_{k-1}); the first
step of the other controllers is then also u = 0, so that all start from the same state.

Controllers: Koopman MPC (``OutputFeedbackMPC`` on the measured y only, in closed loop
through ``closed_loop(..., measure=motor.output_rows)``); nonlinear MPC (CasADi + IPOPT,
full state); L-MPC, re-linearized at (x_k, u_{k-1}) every step (``RelinearizedMPC``: one
controller whose A, B and affine term are updated in place); linear MPC at the fixed
point, the equilibrium with y = 0: x = (0.486, 0), u = 0.299 (at (0, 0) the input
has no effect on the linearization: it enters through x2 u and x1 u). The three model-based ones measure
the full state, as in the paper.

Prints and writes benchmarks/results/dc_motor.md: per scenario and controller, over the
3 seeds (the seed changes only Koopman MPC): the tracking RMSE of y, the worst excess
over the bound, the failed (infeasible) solves and the first of them, and the time per
step (ms, median; the controller's own time, lift or linearization included; for
Koopman MPC also split into lift and QP). Also: the 1-s prediction error of Table 3
(Koopman against the local linearization at the start, 100 random starts with a random
past input, PRBS-like inputs), the update of the L-MPC's model against a rebuild of the
controller (ms, in this process), and the paper's values beside. BLAS runs on one thread
(see below); times are medians on whatever else the machine is running.
"""

from __future__ import annotations

import os

# One BLAS thread: the matrices here are small (100 x 100), and on a busy 2-core machine
# OpenBLAS's threads turn a 0.05 ms product into 15 ms (measured), which would time the
# scheduler instead of the controllers. Set before numpy is imported; an explicit
# setting in the environment wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import koopedu as ke  # noqa: E402

OUT = Path(__file__).resolve().parent / "results" / "dc_motor.md"
DT, NP = 0.01, 100
MPC_KW = dict(Q=1.0, R=0.01, QN=1.0, u_min=-1.0, u_max=1.0)
SCENARIOS = {
    "step": dict(x0=np.array([0.0, 0.6]), bound=0.6,
                 ref=lambda k: np.where(k > 150, 0.3, -0.3)),
    "cosine": dict(x0=np.array([-0.1, 0.1]), bound=0.4,
                   ref=lambda k: 0.5 * np.cos(2 * np.pi * k / 300)),
}
#: The fixed operating point of the linear MPC: the equilibrium with y = x2 = 0
#: (x1' = 0 gives x1 = ua / (10 Ra); x2' = 0 then gives u). At (0, 0) the model has B = 0
#: (the input enters through x2 u and x1 u), so no linear MPC can act there.
_P = ke.DCMotorParams()
X_EQ = np.array([_P.ua / (10 * _P.Ra), 0.0])
U_EQ = np.array([_P.tau_l / (40 * _P.km * X_EQ[0])])      # x2' = 0 at x2 = 0
#: The paper's values (Korda and Mezic 2018, section 8.2 and Table 3).
PAPER = {"koopman_ms": 6.86, "table3_koopman": 32.3, "table3_local": 135.5}


def fit(seed: int, n_traj: int = 200, n_steps: int = 1000):
    """The Koopman predictor on delay states of one data seed, its embedding, cond(G)."""
    motor = ke.DCMotor()
    rng = np.random.default_rng(seed)
    x0s = rng.uniform(-1, 1, (2, n_traj))
    Us = rng.uniform(-1, 1, (1, n_traj, n_steps))
    X = motor.simulate(x0s, Us, DT)                         # (2, n_traj, n_steps + 1)
    data = ke.delay_snapshots(X[motor.output_rows, :, :], Us, delays=1, dt=DT)
    centers = ke.select_centers(data.X, 100, method="uniform", seed=rng,
                                bounds=np.tile([-1.0, 1.0], (data.n_states, 1)))
    lift = ke.RBFLift(centers, kind="thin_plate")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = ke.edmd(data, lift)
    return model, data.delay, model.info["cond_G"], [str(w.message)[:60] for w in caught]


def reference(name: str, n: int) -> np.ndarray:
    """r_0 ... r_n: the authors' reference yrr(k), k = 1..Nsim, indexed so that step k of
    the loop holds r_{k+1} = yrr(k + 1) (``preview="hold"``)."""
    return SCENARIOS[name]["ref"](np.arange(n + 1) - 1)[None, :].astype(float)


class ZeroFirst:
    """A controller that applies u = 0 at step 0 and is ``inner`` afterwards, so that every
    controller starts, like the delay-state one, with the authors' zero-input step."""

    def __init__(self, inner):
        self.inner = inner
        self._k = 0
        self.last = None

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def reset(self, x0=None):
        self.inner.reset(x0)
        self._k, self.last = 0, None

    def control(self, x, y_ref):
        self._k += 1
        if self._k == 1:
            m, Np = self.inner.n_inputs, int(self.inner.horizon)
            self.last = ke.MPCSolution(np.zeros((m, Np)), np.zeros((self.inner.n_outputs, 0)),
                                       ke.mpc.output_feedback.START_UP, True, 0.0,
                                       lift_time=0.0, qp_time=0.0)
            return np.zeros(m)
        u = self.inner.control(x, y_ref)
        self.last = self.inner.last
        return u


def scores(run, bound: float, skip: int = 1) -> dict:
    y, r = run.x[1, skip:], run.y_ref[0, skip:] if run.y_ref.size else None
    if r is None:
        r = run.info["y_ref"][0, skip:]
    failed = np.flatnonzero(~run.ok)
    t = run.solve_times[skip:] * 1e3
    return dict(rmse=float(np.sqrt(np.mean((y - r) ** 2))),
                over=float(max(0.0, np.max(np.abs(y)) - bound)),
                failed=int(failed.size),
                first_fail=float(run.t[failed[0]]) if failed.size else None,
                ms=float(np.median(t)),
                lift_ms=float(np.nanmedian(run.info["lift_times"][skip:]) * 1e3),
                qp_ms=float(np.nanmedian(run.info["qp_times"][skip:]) * 1e3))


def koopman_run(model, emb, name, n):
    sc = SCENARIOS[name]
    b = sc["bound"]
    mpc = ke.KoopmanMPC(model, NP, **MPC_KW, output=[0], constrained=[0], y_min=-b, y_max=b,
                        soft=False, on_failure="fallback")
    ofb = ke.OutputFeedbackMPC(mpc, emb)
    motor = ke.DCMotor()
    return ke.closed_loop(motor, ofb, sc["x0"], reference(name, n), n, DT,
                          measure=motor.output_rows, preview="hold", progress=False,
                          label="Koopman MPC")


def baseline_runs(name, n, quick=False):
    sc = SCENARIOS[name]
    b = sc["bound"]
    motor = ke.DCMotor()
    kw = dict(MPC_KW, output=[1], constrained=[1], y_min=-b, y_max=b, soft=False,
              on_failure="fallback")
    fixed = ke.KoopmanMPC(ke.local_linearization(motor, X_EQ, U_EQ, DT), NP, **kw)
    ctrls = {
        "NMPC (IPOPT)": ke.NonlinearMPC(motor, DT, NP, **kw),
        "L-MPC, re-linearized": ke.mpc.RelinearizedMPC(motor, DT, NP, **kw),
        "linear MPC, fixed point": fixed,
    }
    out = {}
    for label, c in ctrls.items():
        out[label] = ke.closed_loop(motor, ZeroFirst(c), sc["x0"], reference(name, n), n, DT,
                                    preview="hold", progress=False, label=label)
    return out


def prediction_errors(model, emb, seed: int, n_starts: int = 100, T: int = 100):
    """Table 3: the 1-s prediction error (%), 100 sqrt(sum (y - y_hat)^2 / sum y^2), of the
    Koopman predictor and of the local linearization at the start, averaged over starts
    x0 uniform on [-0.5, 0.5]^2 with one random past input and inputs switching at random
    (probability 0.5 per step) between -1 and 1."""
    motor = ke.DCMotor()
    rng = np.random.default_rng(10_000 + seed)
    errs_k, errs_l = [], []
    for _ in range(n_starts):
        x = rng.uniform(-0.5, 0.5, 2)
        u_past = rng.uniform(-1, 1, 1)
        x1 = motor.step(x, u_past, DT)
        sw = rng.random(T) < 0.5
        u = np.where(np.cumsum(sw) % 2 == 0, 1.0, -1.0) * rng.choice([-1.0, 1.0])
        U = u[None, :]
        Xt = motor.simulate(x1, U, DT)                      # (2, T + 1)
        y = Xt[1]
        state = ke.DelayState(emb)
        state.start(x[1:2])
        state.push(u_past, x1[1:2])
        Z = model.simulate(state.state(), U)                # delay states (3, T + 1)?
        yk = np.asarray(Z)[0]
        lin = ke.local_linearization(motor, x1, u_past, DT)
        yl = np.asarray(lin.simulate(x1, U))[1]
        den = np.sum(y ** 2)
        errs_k.append(100 * np.sqrt(np.sum((yk - y) ** 2) / den))
        errs_l.append(100 * np.sqrt(np.sum((yl - y) ** 2) / den))
    return float(np.mean(errs_k)), float(np.mean(errs_l))


def update_vs_rebuild(n_states: int = 50, seed: int = 0):
    """ms per model update of the L-MPC's controller against a new KoopmanMPC, in this
    process, on linearizations at random (x, u): (update, rebuild, max |u_update - u_new|)."""
    motor = ke.DCMotor()
    rng = np.random.default_rng(seed)
    kw = dict(MPC_KW, output=[1], constrained=[1], y_min=-0.4, y_max=0.4, soft=False,
              on_failure="fallback")
    lins = [ke.local_linearization(motor, rng.uniform(-0.4, 0.4, 2), rng.uniform(-1, 1, 1), DT)
            for _ in range(n_states)]
    mpc = ke.KoopmanMPC(lins[0], NP, **kw)
    t0 = time.perf_counter()
    for lin in lins:
        mpc.update_model(lin.A, lin.B)
    t_up = (time.perf_counter() - t0) / n_states
    t0 = time.perf_counter()
    for lin in lins:
        ke.KoopmanMPC(lin, NP, **kw)
    t_new = (time.perf_counter() - t0) / n_states
    diff = 0.0
    for lin in lins[:10]:
        x = np.asarray(lin.info["x0"])
        mpc.update_model(lin.A, lin.B)
        mpc.reset()
        new = ke.KoopmanMPC(lin, NP, **kw)
        diff = max(diff, float(np.abs(mpc.control(x, [0.3]) - new.control(x, [0.3])).max()))
    return t_up * 1e3, t_new * 1e3, diff


def main(argv=None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    seeds = [0] if args.quick else [0, 1, 2]
    n = 100 if args.quick else 301
    rows, fits, pred = {}, [], []
    for seed in seeds:
        model, emb, cond, warned = fit(seed, *((50, 400) if args.quick else ()))
        fits.append((seed, cond, warned))
        pred.append(prediction_errors(model, emb, seed, n_starts=20 if args.quick else 100))
        for name in SCENARIOS:
            run = koopman_run(model, emb, name, n)
            rows.setdefault((name, "Koopman MPC"), []).append(
                scores(run, SCENARIOS[name]["bound"]))
    for name in SCENARIOS:
        for label, run in baseline_runs(name, n).items():
            rows.setdefault((name, label), []).append(scores(run, SCENARIOS[name]["bound"]))
    t_up, t_new, diff = update_vs_rebuild(10 if args.quick else 50)

    lines = ["# DC motor (Korda and Mezic 2018, section 8.2)", "",
             f"`python benchmarks/dc_motor.py{' --quick' if args.quick else ''}` on "
             f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
             f"{time.strftime('%Y-%m-%d')}; seeds {seeds}, {n} steps per run.", "",
             "| scenario | controller | RMSE of y (mean over seeds) | worst excess over the bound "
             "| failed solves (first at, s) | ms per step (median) | lift / QP ms |",
             "|---|---|---|---|---|---|---|"]
    for (name, label), rs in rows.items():
        rm = np.mean([r["rmse"] for r in rs])
        spread = (f" ({min(r['rmse'] for r in rs):.4f}-{max(r['rmse'] for r in rs):.4f})"
                  if len(rs) > 1 else "")
        over = max(r["over"] for r in rs)
        failed = sum(r["failed"] for r in rs)
        first = [r["first_fail"] for r in rs if r["first_fail"] is not None]
        fail_s = f"{failed}" + (f" ({min(first):.2f})" if first else "")
        ms = np.median([r["ms"] for r in rs])
        split = (f"{np.median([r['lift_ms'] for r in rs]):.2f} / "
                 f"{np.median([r['qp_ms'] for r in rs]):.2f}")
        lines.append(f"| {name} | {label} | {rm:.4f}{spread} | {over:.4f} | {fail_s} | "
                     f"{ms:.2f} | {split} |")
    nm = {name: np.mean([r["rmse"] for r in rows[(name, "NMPC (IPOPT)")]]) for name in SCENARIOS}
    km = {name: np.mean([r["rmse"] for r in rows[(name, "Koopman MPC")]]) for name in SCENARIOS}
    tn = {name: np.median([r["ms"] for r in rows[(name, "NMPC (IPOPT)")]]) for name in SCENARIOS}
    tk = {name: np.median([r["ms"] for r in rows[(name, "Koopman MPC")]]) for name in SCENARIOS}
    lines += ["", "Targets: Koopman / NMPC RMSE <= 1.2, excess over the bound <= 0.005, "
              "NMPC / Koopman time >= 10.", ""]
    for name in SCENARIOS:
        lines.append(f"- {name}: Koopman / NMPC RMSE = {km[name] / nm[name]:.3f}; "
                     f"NMPC / Koopman time per step = {tn[name] / tk[name]:.1f}")
    lines += ["", f"Koopman MPC time per step: {np.median(list(tk.values())):.2f} ms here "
              f"(lift + QP, median), the paper's {PAPER['koopman_ms']} ms (MATLAB, qpOASES, "
              "2017 hardware).", "",
              "Table 3, 1-s prediction error of y (%), mean over starts: "
              + "; ".join(f"seed {s}: Koopman {k:.1f}, local linearization {lo:.1f} "
                          f"(ratio {k / lo:.2f})" for (s, _, _), (k, lo) in zip(fits, pred, strict=True))
              + f"; the paper's {PAPER['table3_koopman']} and {PAPER['table3_local']} "
              f"(ratio {PAPER['table3_koopman'] / PAPER['table3_local']:.2f}).", "",
              "Conditioning of the fit (no ridge, as the authors' pinv): "
              + "; ".join(f"seed {s}: cond(G) = {c:.1e}" + (" (warned)" if w else "")
                          for s, c, w in fits) + ".", "",
              f"L-MPC model update: {t_up:.2f} ms per update_model against {t_new:.2f} ms per "
              f"new KoopmanMPC (ratio {t_new / t_up:.1f}); largest |u| difference of the "
              f"two on 10 states: {diff:.1e}."]
    text = "\n".join(lines) + "\n"
    print(text)
    if not args.quick:
        OUT.parent.mkdir(exist_ok=True)
        OUT.write_text(text, encoding="utf-8")
    return text


if __name__ == "__main__":
    main()
