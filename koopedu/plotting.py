"""The figures the notebooks show. Each function returns a matplotlib ``Figure``.

States are rows and time is columns, as everywhere in koopedu.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

# --- units 00-02: the operator, linear predictors ---


def cart_pendulum_animation(X, dt: float, *, length: float = 0.365, n_frames: int = 30,
                            html: bool = True, title: str = "cart-pendulum"):
    """Animate a cart-pendulum trajectory (thesis 2.8), a few frames, for a notebook.

    Parameters
    ----------
    X : array, shape (4, T+1)
        States [x (m), x_dot (m/s), theta (rad, 0 upright), theta_dot (rad/s)] over time.
    dt : float
        Sampling time of the columns of X, s.
    length : float
        Pendulum length l, m (drawn to scale).
    n_frames : int
        Number of frames (evenly spaced over the trajectory); keep it small.
    html : bool
        True (default): return ``IPython.display.HTML`` with the JavaScript player
        (``FuncAnimation.to_jshtml()``), and close the figure so no static copy is shown.
        False: return the ``FuncAnimation`` itself.
    """
    from matplotlib.animation import FuncAnimation

    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[0] != 4:
        raise ValueError(f"`X` must have shape (4, T+1), found {X.shape}")
    if not (isinstance(n_frames, (int, np.integer)) and n_frames >= 2):
        raise ValueError(f"`n_frames` must be an integer >= 2, got {n_frames!r}")
    idx = np.unique(np.linspace(0, X.shape[1] - 1, n_frames).round().astype(int))
    cart, theta = X[0], X[2]
    bob_x, bob_y = cart + length * np.sin(theta), length * np.cos(theta)
    pad = 1.3 * length
    fig, ax = plt.subplots(figsize=(6.0, 2.8))
    ax.set_xlim(min(cart.min(), bob_x.min()) - pad, max(cart.max(), bob_x.max()) + pad)
    ax.set_ylim(-1.4 * length, 1.4 * length)
    ax.set_aspect("equal")
    ax.axhline(0.0, color="0.6", lw=1)
    ax.set_xlabel("horizontal position [m]")
    ax.set_ylabel("height [m]")
    body = ax.add_patch(plt.Rectangle((0, 0), 0.16, 0.08, color="tab:blue"))
    (rod,) = ax.plot([], [], "-", color="0.2", lw=2)
    (bob,) = ax.plot([], [], "o", color="tab:red", ms=10)
    (trace,) = ax.plot([], [], "-", color="tab:red", lw=0.8, alpha=0.4)
    label = ax.set_title(title)
    fig.tight_layout()

    def draw(i):
        k = idx[i]
        body.set_xy((cart[k] - 0.08, -0.04))
        rod.set_data([cart[k], bob_x[k]], [0.0, bob_y[k]])
        bob.set_data([bob_x[k]], [bob_y[k]])
        trace.set_data(bob_x[: k + 1], bob_y[: k + 1])
        label.set_text(f"{title}, t = {k * dt:.2f} s")
        return body, rod, bob, trace, label

    anim = FuncAnimation(fig, draw, frames=len(idx), interval=100, blit=False)
    if not html:
        return anim
    from IPython.display import HTML

    out = HTML(anim.to_jshtml(default_mode="once"))
    plt.close(fig)
    return out


def plot_states(X, dt: float, *, names=None, preds=None, title=None, t_label="time [s]"):
    """States against time, one panel per state; optional predictions drawn on top.

    Parameters
    ----------
    X : array, shape (n, T+1)
        True states (solid black).
    dt : float
        Sampling time, s.
    names : sequence of str, optional
        One label per state (with units).
    preds : dict of str to array (n, T+1), optional
        Predicted trajectories by label (dashed), e.g. ``{"Koopman": Xk}``.
    """
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise ValueError(f"`X` must have shape (n, T+1), found {X.shape}")
    n = X.shape[0]
    names = list(names) if names is not None else [f"x{i + 1}" for i in range(n)]
    if len(names) != n:
        raise ValueError(f"`names` must have {n} entries, found {len(names)}")
    preds = dict(preds or {})
    for key, P in preds.items():
        if np.shape(P) != X.shape:
            raise ValueError(f"`preds[{key!r}]` must have shape {X.shape}, found {np.shape(P)}")
    t = np.arange(X.shape[1]) * dt
    fig, axes = plt.subplots(n, 1, figsize=(7.0, 1.9 * n + 0.4), sharex=True, squeeze=False)
    for i, ax in enumerate(axes[:, 0]):
        ax.plot(t, X[i], "k-", lw=1.6, label="true")
        lo, hi = X[i].min(), X[i].max()
        span = max(hi - lo, 1e-9)
        for (key, P), ls in zip(preds.items(), ["--", "-.", ":", (0, (5, 1))], strict=False):
            ax.plot(t, np.clip(P[i], lo - 2 * span, hi + 2 * span), ls=ls, lw=1.4, label=key)
        if preds:
            ax.set_ylim(lo - 0.6 * span, hi + 0.6 * span)
        ax.set_ylabel(names[i])
        ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper right", fontsize=8, ncol=1 + len(preds))
    axes[-1, 0].set_xlabel(t_label)
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig


def phase_portrait(step, trajectories=None, *, bounds=((-1.0, 1.0), (-1.0, 1.0)), grid: int = 21,
                   names=("x1", "x2"), curves=None, title=None):
    """Phase portrait of a planar system: arrows of the one-step displacement, trajectories.

    Parameters
    ----------
    step : callable
        ``step(X) -> X+`` on a (2, K) array: the discrete map x+ = f(x) (2.3), or any
        vector field evaluated columnwise (the arrows show ``step(X) - X``).
    trajectories : array, shape (2, K, T+1), optional
        Trajectories to draw, with their start marked.
    bounds : ((x1_min, x1_max), (x2_min, x2_max))
    grid : int
        Arrows per axis.
    curves : dict of str to (x1, x2) arrays, optional
        Extra labelled curves, e.g. an invariant manifold.
    """
    (a, b), (c, d) = bounds
    g1, g2 = np.meshgrid(np.linspace(a, b, grid), np.linspace(c, d, grid))
    P = np.vstack([g1.ravel(), g2.ravel()])
    D = np.asarray(step(P), dtype=float) - P
    fig, ax = plt.subplots(figsize=(5.2, 4.6))
    ax.quiver(P[0], P[1], D[0], D[1], color="0.6", angles="xy", width=0.003)
    if trajectories is not None:
        Tr = np.asarray(trajectories, dtype=float)
        if Tr.ndim != 3 or Tr.shape[0] != 2:
            raise ValueError(f"`trajectories` must have shape (2, K, T+1), found {Tr.shape}")
        for j in range(Tr.shape[1]):
            ax.plot(Tr[0, j], Tr[1, j], "-", color="tab:blue", lw=1, alpha=0.8)
        ax.plot(Tr[0, :, 0], Tr[1, :, 0], "o", color="tab:blue", ms=3, label="start")
    for key, (cx, cy) in (curves or {}).items():
        ax.plot(cx, cy, "-", color="tab:red", lw=2, label=key)
    ax.set_xlim(a, b)
    ax.set_ylim(c, d)
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    if trajectories is not None or curves:
        ax.legend(loc="upper right", fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_eigenvalues(eigs, *, title="eigenvalues and the unit circle", zoom=None):
    """Eigenvalues in the complex plane with the unit circle (|lambda| = 1: no decay).

    Parameters
    ----------
    eigs : dict of str to array
        Sets of eigenvalues by label, e.g. ``{"exact": ev1, "EDMD": ev2}``.
    zoom : (re_min, re_max, im_min, im_max), optional
        Axis limits; default shows the whole unit circle.
    """
    markers = ["o", "x", "+", "s", "^", "d"]
    fig, ax = plt.subplots(figsize=(4.8, 4.6))
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), "-", color="0.6", lw=1, label="unit circle")
    for i, (key, ev) in enumerate(dict(eigs).items()):
        ev = np.asarray(ev, dtype=complex).ravel()
        mk, col = markers[i % len(markers)], f"C{i}"
        if mk in ("x", "+"):
            ax.scatter(ev.real, ev.imag, marker=mk, s=45, color=col, label=f"{key} ({ev.size})")
        else:
            ax.scatter(ev.real, ev.imag, marker=mk, s=45, facecolors="none", edgecolors=col,
                       label=f"{key} ({ev.size})")
    ax.axhline(0, color="0.85", lw=0.8, zorder=0)
    ax.axvline(0, color="0.85", lw=0.8, zorder=0)
    ax.set_aspect("equal")
    if zoom is not None:
        ax.set_xlim(zoom[0], zoom[1])
        ax.set_ylim(zoom[2], zoom[3])
    else:
        ax.set_xlim(-1.15, 1.15)
        ax.set_ylim(-1.15, 1.15)
    ax.set_xlabel(r"Re $\lambda$")
    ax.set_ylabel(r"Im $\lambda$")
    ax.set_title(title)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    return fig


def plot_convergence(dts, errors, *, orders=(4,), title="convergence of the integrator",
                     label="error"):
    """Log-log error against step size, with reference slopes ``dt^p``.

    Parameters
    ----------
    dts, errors : array, shape (k,)
        Step sizes (s) and the errors measured with them.
    orders : sequence of int
        Reference slopes to draw through the last point.
    """
    dts = np.asarray(dts, dtype=float)
    errors = np.asarray(errors, dtype=float)
    if dts.shape != errors.shape or dts.ndim != 1:
        raise ValueError(f"`dts` and `errors` must be 1-D of equal length, found {dts.shape}, "
                         f"{errors.shape}")
    fig, ax = plt.subplots(figsize=(5.0, 3.6))
    ax.loglog(dts, errors, "o-", label=label)
    for p in orders:
        ax.loglog(dts, errors[-1] * (dts / dts[-1]) ** p, "--", color="0.5", lw=1,
                  label=rf"slope {p}: error $\propto \Delta t^{p}$")
    ax.set_xticks(dts)
    ax.set_xticklabels([f"{h:g}" for h in dts])
    ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.set_xlabel(r"step $\Delta t$ [s]")
    ax.set_ylabel("error at the final time")
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_error_vs_n(n_values, ours, theirs=None, *, ylabel="average error [%]",
                    title="prediction error against the lift dimension", ours_label="koopedu",
                    theirs_label="published"):
    """Average prediction error against the number of lifting functions (Table 2 style).

    Parameters
    ----------
    n_values : array, shape (k,)
    ours : array, shape (k,)
    theirs : array, shape (k,), optional
        Published values at the same ``n_values``.
    """
    fig, ax = plt.subplots(figsize=(5.2, 3.6))
    ax.plot(n_values, ours, "o-", label=ours_label)
    if theirs is not None:
        ax.plot(n_values, theirs, "s--", label=theirs_label)
    ax.set_xlabel("number of RBFs")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    return fig


# --- unit 03: pendulum prediction ---

def plot_rbf_kernels(*, eps: float = 1.0, k: float = 3.0, extent: float = 2.5, n_grid: int = 121):
    """Each radial basis function of Table 2.1 around a centre c = 0 (thesis 2.6.3).

    Top row: phi(||x - c||^2) on a 2-D grid (x in [-extent, extent]^2); bottom row: the
    radial profile phi against r = ||x - c||. The thin-plate and polyharmonic kernels grow
    without bound away from the centre and vanish at it (their r = 0 limit); the Gauss
    and inverse (multi)quadric kernels are 1 at the centre and decay with width 1/eps.

    Parameters
    ----------
    eps : float
        Kernel width of the Gauss and inverse (multi)quadric kernels.
    k : float
        Polyharmonic order p_k.
    extent : float
        Half-width of the plotted square and largest plotted r.
    n_grid : int
        Grid points per axis.
    """
    from .lifting import RBF_TABLE

    g = np.linspace(-extent, extent, n_grid)
    X1, X2 = np.meshgrid(g, g)
    r2 = X1**2 + X2**2
    r = np.linspace(0.0, extent, 200)
    kinds = list(RBF_TABLE.values())
    fig, axes = plt.subplots(2, len(kinds), figsize=(3.0 * len(kinds), 5.6),
                             gridspec_kw={"height_ratios": [1.15, 1]})
    for j, kind in enumerate(kinds):
        im = axes[0, j].pcolormesh(X1, X2, kind(r2, eps, k), shading="auto", cmap="viridis")
        fig.colorbar(im, ax=axes[0, j], shrink=0.8)
        axes[0, j].plot(0, 0, "w+", ms=8)
        axes[0, j].set_aspect("equal")
        param = {"eps": f"eps = {eps:g}", "k": f"p_k = {k:g}"}.get(kind.parameter, "no parameter")
        axes[0, j].set_title(f"{kind.label}\n${kind.formula}$\n{param}", fontsize=9)
        axes[0, j].set_xlabel("$x_1$")
        axes[1, j].plot(r, kind(r**2, eps, k))
        axes[1, j].axhline(0.0, color="0.7", lw=0.8)
        axes[1, j].set_xlabel("$r = \\|x - c\\|$")
    axes[0, 0].set_ylabel("$x_2$")
    axes[1, 0].set_ylabel(r"$\phi(r^2)$")
    fig.tight_layout()
    return fig


def plot_free_run(t, X_true, predictions: dict, *, states=(0, 2), labels=None, title=None):
    """Prediction against truth for selected states of a free run (Figures 3.4-3.8).

    Parameters
    ----------
    t : array, shape (T+1,)
        Times, s.
    X_true : array, shape (n, T+1)
        True trajectory.
    predictions : dict of str -> array, shape (n, T+1)
        Predicted trajectories, by label (e.g. the RBF kind).
    states : sequence of int
        Rows to plot (default x and theta, the outputs (2.59)).
    labels : sequence of str, optional
        Axis labels of the plotted states.
    title : str, optional
    """
    t = np.asarray(t, dtype=float)
    X_true = np.asarray(X_true, dtype=float)
    if X_true.ndim != 2 or X_true.shape[1] != t.shape[0]:
        raise ValueError(f"`X_true` must have shape (n, {t.shape[0]}), found {X_true.shape}")
    names = ["x [m]", "x_dot [m/s]", "theta [rad]", "theta_dot [rad/s]"]
    labels = list(labels) if labels is not None else [
        names[i] if X_true.shape[0] == 4 else f"x{i + 1}" for i in states]
    fig, axes = plt.subplots(len(states), 1, figsize=(7.5, 2.3 * len(states)), sharex=True,
                             squeeze=False)
    for ax, i, lab in zip(axes[:, 0], states, labels, strict=True):
        ax.plot(t, X_true[i], color="k", lw=2.2, label="true")
        lo, hi = X_true[i].min(), X_true[i].max()
        pad = 0.5 * (hi - lo) + 1e-9
        for name, Xp in predictions.items():
            Xp = np.asarray(Xp, dtype=float)
            if Xp.shape != X_true.shape:
                raise ValueError(f"prediction {name!r} must have shape {X_true.shape}, found {Xp.shape}")
            ax.plot(t, Xp[i], lw=1.2, ls="--", label=name)
        ax.set_ylim(lo - pad, hi + pad)   # a diverging prediction leaves the plot, not the scale
        ax.set_ylabel(lab)
    axes[0, 0].legend(fontsize=8, ncol=3, loc="upper left")
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        axes[0, 0].set_title(title)
    fig.tight_layout()
    return fig


def plot_spectra(eigs: dict, *, max_radius: float | None = None):
    """Eigenvalues of several fitted A matrices, one panel each, against the unit circle,
    with those outside it marked and the spectral radius in the title.

    Eigenvalues outside the circle grow in a free run: with |lambda| = 1.1 a mode is
    multiplied by 1.1^600 ~ 1e25 over 6 s at dt = 0.01 s.

    Parameters
    ----------
    eigs : dict of str -> array of complex
        Eigenvalues per panel (e.g. ``{"ridge 0": model.eigvals, ...}``).
    max_radius : float, optional
        Axis half-width; defaults to the largest modulus shown (at least 1.1).
    """
    if not eigs:
        raise ValueError("`eigs` must hold at least one set of eigenvalues")
    fig, axes = plt.subplots(1, len(eigs), figsize=(3.6 * len(eigs), 3.6), squeeze=False)
    phi = np.linspace(0.0, 2 * np.pi, 400)
    for ax, (name, ev) in zip(axes[0], eigs.items(), strict=True):
        ev = np.asarray(ev, dtype=complex).ravel()
        rho = float(np.max(np.abs(ev)))
        outside = np.abs(ev) > 1.0 + 1e-3
        ax.plot(np.cos(phi), np.sin(phi), color="0.5", lw=1)
        ax.plot(ev.real[~outside], ev.imag[~outside], ".", color="C0", label="|lambda| <= 1.001")
        ax.plot(ev.real[outside], ev.imag[outside], "x", color="C3", label="|lambda| > 1.001")
        R = max_radius if max_radius is not None else max(1.1, 1.05 * rho)
        ax.set_xlim(-R, R)
        ax.set_ylim(-R, R)
        ax.set_aspect("equal")
        ax.set_title(f"{name}\nspectral radius {rho:.4g}", fontsize=9)
        ax.set_xlabel("Re")
    axes[0, 0].set_ylabel("Im")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    return fig


def plot_angle_range(t, theta, *, title: str = "training data: pendulum angle"):
    """The pendulum angle of every training trajectory, with the hanging (pi) and upright
    (0, 2 pi) angles marked: a curve leaving (0, 2 pi) has swung over the top.

    Parameters
    ----------
    t : array, shape (T+1,)
        Times, s.
    theta : array, shape (K, T+1)
        Angle per trajectory, rad.
    """
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    t = np.asarray(t, dtype=float)
    if theta.shape[1] != t.shape[0]:
        raise ValueError(f"`theta` must have shape (K, {t.shape[0]}), found {theta.shape}")
    fig, ax = plt.subplots(figsize=(7.5, 2.8))
    ax.plot(t, theta.T, lw=0.8)
    for level, style in ((np.pi, "-"), (0.0, ":"), (2 * np.pi, ":")):
        ax.axhline(level, color="k", ls=style, lw=0.8)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("theta [rad]")
    ax.set_title(f"{title} (range {theta.min():.2f} to {theta.max():.2f} rad)")
    fig.tight_layout()
    return fig


# --- units 04-06: MPC ---


def _xu(run):
    """(x (n, T+1), u (m, T)) of a Run-like object or an (x, u) pair."""
    if hasattr(run, "x") and hasattr(run, "u"):
        x, u = run.x, run.u
    else:
        x, u = run
    x = np.atleast_2d(np.asarray(x, dtype=float))
    u = np.atleast_2d(np.asarray(u, dtype=float))
    return x, u


def plot_tracking(runs, y_ref, dt: float, *, output: int = 0, y_bounds=None, u_bounds=None,
                  ylabel="cart position x [m]", ulabel="input u [V]", title=None):
    """Closed-loop tracking: the reference and each controller's output, the inputs below.

    Parameters
    ----------
    runs : dict of str to Run or (x, u)
        Runs by label, e.g. ``{"Koopman MPC": run_k, "nonlinear MPC": run_n}``; ``x`` is
        (n, T+1) and ``u`` is (m, T) (the :class:`koopedu.loop.Run` layout).
    y_ref : array, shape (1, T) or (T,)
        The reference of the tracked state (drawn in red, as in the thesis's figures).
    dt : float
        Sampling time, s.
    output : int
        Row of x that tracks ``y_ref`` (0: cart position).
    y_bounds, u_bounds : (lo, hi), optional
        Bounds drawn as grey dotted lines (e.g. the +-0.8 output bound, |u| <= 1).
    """
    y_ref = np.asarray(y_ref, dtype=float).reshape(-1)
    fig, (ax, axu) = plt.subplots(2, 1, figsize=(7.2, 4.8), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    ax.plot(np.arange(y_ref.size) * dt, y_ref, color="tab:red", lw=1.6, label="reference")
    colors = ["tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
    styles = ["-", "--", "-.", ":", (0, (5, 1))]
    for i, (label, run) in enumerate(dict(runs).items()):
        x, u = _xu(run)
        c, ls = colors[i % len(colors)], styles[i % len(styles)]
        ax.plot(np.arange(x.shape[1]) * dt, x[output], color=c, ls=ls, lw=1.4, label=label)
        axu.step(np.arange(u.shape[1]) * dt, u[0], where="post", color=c, ls=ls, lw=1.1,
                 label=label)
    for a, b in ((ax, y_bounds), (axu, u_bounds)):
        if b is not None:
            for v in b:
                a.axhline(v, color="0.5", ls=":", lw=1)
    ax.set_ylabel(ylabel)
    axu.set_ylabel(ulabel)
    axu.set_xlabel("time [s]")
    ax.legend(loc="lower right", fontsize=8)
    for a in (ax, axu):
        a.grid(alpha=0.3)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_receding_horizon(y, plans, y_ref, dt: float, *, ylabel="cart position x [m]",
                          title="receding horizon: a new plan every step, only u_0 applied"):
    """The receding horizon (thesis Figure 2.7): the realized output and a few of the plans
    the controller made on the way (each plan starts where the output was when it was made).

    Parameters
    ----------
    y : array, shape (T+1,)
        Realized output.
    plans : dict of int to array (Np+1,)
        Step k at which a plan was made, and its predicted outputs y_0 ... y_Np.
    y_ref : array, shape (T,) or (1, T)
    dt : float
    """
    y = np.asarray(y, dtype=float).reshape(-1)
    y_ref = np.asarray(y_ref, dtype=float).reshape(-1)
    fig, ax = plt.subplots(figsize=(7.2, 3.6))
    ax.plot(np.arange(y_ref.size) * dt, y_ref, color="tab:red", lw=1.4, label="reference")
    ax.plot(np.arange(y.size) * dt, y, "k-", lw=2.0, label="realized (u_0 of each plan)")
    for i, (k, yp) in enumerate(sorted(dict(plans).items())):
        yp = np.asarray(yp, dtype=float).reshape(-1)
        ax.plot((k + np.arange(yp.size)) * dt, yp, "--", color=f"C{i % 10}", lw=1.2,
                label="plan made at t = %.2f s" % (k * dt) if i < 6 else None)
        ax.plot([k * dt], [yp[0]], "o", color=f"C{i % 10}", ms=4)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def plot_solve_times(n_values, times, *, xlabel="lift dimension N", ylabel="time per solve [ms]",
                     title="cost of one MPC solve"):
    """Median solve time against a problem size, one line per formulation (log-log).

    Parameters
    ----------
    n_values : array, shape (k,)
    times : dict of str to array (k,)
        Seconds per solve by label, e.g. ``{"dense (2.42)": t_dense, "sparse (2.39)": t_sp}``;
        NaN entries (not measured) are skipped.
    """
    n_values = np.asarray(n_values, dtype=float)
    fig, ax = plt.subplots(figsize=(5.6, 3.8))
    for i, (label, t) in enumerate(dict(times).items()):
        t = np.asarray(t, dtype=float)
        if t.shape != n_values.shape:
            raise ValueError(f"`times[{label!r}]` must have shape {n_values.shape}, found {t.shape}")
        ok = np.isfinite(t)
        ax.loglog(n_values[ok], 1e3 * t[ok], "os^d"[i % 4] + "-", label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def plot_belief(t, y_true, y_believed, y_ref=None, *, ylabel="cart position x [m]",
                title="what the controller believes vs what the plant does"):
    """The controller's internal prediction of the output against the true output (the
    drift of an open-loop Koopman MPC, thesis 3.5, or of a periodically re-initialized one).

    Parameters
    ----------
    t : array, shape (T,)
        Times, s.
    y_true, y_believed : array, shape (T,)
        The plant's output and the controller's own estimate C z of it.
    y_ref : array, shape (T,), optional
    """
    t = np.asarray(t, dtype=float)
    fig, (ax, axe) = plt.subplots(2, 1, figsize=(7.2, 4.4), sharex=True,
                                  gridspec_kw={"height_ratios": [2, 1]})
    if y_ref is not None:
        yr = np.asarray(y_ref, float).reshape(-1)[: t.size]
        ax.plot(t[: yr.size], yr, color="tab:red", lw=1.2, label="reference")
    yt = np.asarray(y_true, float).reshape(-1)[: t.size]
    yb = np.asarray(y_believed, float).reshape(-1)[: t.size]
    ax.plot(t, yt, "k-", lw=1.6, label="plant")
    ax.plot(t, yb, "--", color="tab:blue", lw=1.4, label="controller's belief C z")
    axe.plot(t, yb - yt, color="tab:blue", lw=1.2)
    axe.axhline(0, color="0.5", lw=0.8)
    ax.set_ylabel(ylabel)
    axe.set_ylabel("belief - plant")
    axe.set_xlabel("time [s]")
    ax.set_title(title)
    ax.legend(fontsize=8, loc="lower right")
    for a in (ax, axe):
        a.grid(alpha=0.3)
    fig.tight_layout()
    return fig


# --- unit 07: lander ---


def _landing_items(runs):
    """[(label, run-or-plan)] from one object, a list, or a dict label -> object."""
    if isinstance(runs, dict):
        return list(runs.items())
    if hasattr(runs, "t") and hasattr(runs, "x"):
        return [(None, runs)]
    return [(None, r) for r in runs]


def _landing_series(obj):
    """Times, states and thrust of a LandingRun (thrust per interval) or a LandingPlan
    (thrust at the nodes)."""
    t, x = np.asarray(obj.t, float), np.asarray(obj.x, float)
    if hasattr(obj, "thrust"):  # LandingPlan: (m, K+1) at the nodes, linear in between
        T, step = np.asarray(obj.thrust, float), False
    else:  # LandingRun: (m, T) per interval, zero-order hold
        T, step = np.asarray(obj.u, float), True
    planar = x.shape[0] == 5
    return dict(t=t, x=x, T=T, step=step, planar=planar,
                target=float(getattr(obj, "target", 0.0)),
                h=x[1] if planar else x[0], downrange=x[0] if planar else None)


def _thrust_lines(ax, t, T, step, scale, **kw):
    if step:
        tt = np.append(t[:T.size], t[-1])
        ax.step(tt, np.append(T, T[-1]) * scale, where="post", **kw)
    else:
        ax.plot(t, T * scale, **kw)


def plot_landing_trajectories(runs, optimum=None, *, title=None, max_legend: int = 8):
    """Landing trajectories (unit 07): altitude over downrange (planar) or over time
    (vertical), with the fuel-optimal plan(s) dashed in black and the pad marked.

    Parameters
    ----------
    runs : LandingRun or LandingPlan, a list of them, or a dict label -> run
        Runs from :meth:`Lander.simulate_until_touchdown` (or plans).
    optimum : LandingPlan or list of LandingPlan, optional
        Fuel-optimal reference(s) (:func:`koopedu.landing.fuel_optimal`), drawn dashed.
    max_legend : int
        Label at most this many runs (a campaign has many).
    """
    items = _landing_items(runs)
    opts = [] if optimum is None else [o for _, o in _landing_items(optimum)]
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    planar = None
    for i, (label, obj) in enumerate(items):
        s = _landing_series(obj)
        planar = s["planar"]
        xs = s["downrange"] if planar else s["t"]
        lab = label if label is not None else (f"run {i}" if i < max_legend else None)
        ax.plot(xs, s["h"], lw=1.2, alpha=0.85 if len(items) < 10 else 0.5,
                label=lab if i < max_legend else None)
    for j, o in enumerate(opts):
        s = _landing_series(o)
        planar = s["planar"] if planar is None else planar
        xs = s["downrange"] if planar else s["t"]
        ax.plot(xs, s["h"], "k--", lw=1.3, label="fuel optimum" if j == 0 else None)
    if planar:
        targets = {round(_landing_series(o)["target"], 6) for _, o in items} | {
            round(_landing_series(o)["target"], 6) for o in opts}
        for k, tg in enumerate(sorted(targets)):
            ax.plot([tg], [0.0], marker="v", color="tab:red", ms=9, ls="none",
                    label="pad" if k == 0 else None)
        ax.set_xlabel("downrange x [m]")
    else:
        ax.set_xlabel("time [s]")
    ax.set_ylabel("altitude h [m]")
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(title or ("landing trajectories" if planar else "vertical landing"))
    fig.tight_layout()
    return fig


def plot_landing_thrust(runs, optimum=None, *, params=None, title=None, max_legend: int = 8):
    """Thrust profiles (unit 07): |T| over time beside the optimum, with the engine's
    bounds dotted; for the planar lander also the thrust's tilt from the vertical.

    Parameters
    ----------
    runs : LandingRun or LandingPlan, a list of them, or a dict label -> run
    optimum : LandingPlan or list of LandingPlan, optional
        Drawn dashed in black.
    params : LanderParams, optional
        For the thrust bounds (default: the REFERENCES.md vehicle).
    """
    from .systems.lander import LanderParams

    params = LanderParams() if params is None else params
    items = _landing_items(runs)
    opts = [] if optimum is None else [o for _, o in _landing_items(optimum)]
    planar = _landing_series((items or [(None, opts[0])])[0][1])["planar"]
    nrows = 2 if planar else 1
    fig, axes = plt.subplots(nrows, 1, figsize=(6.8, 2.6 + 2.0 * nrows), sharex=True,
                             squeeze=False)
    ax = axes[0, 0]
    entries = [(label if label is not None else f"run {i}", obj, dict(lw=1.1, alpha=0.85))
               for i, (label, obj) in enumerate(items)]
    entries += [("fuel optimum" if j == 0 else None, o, dict(color="k", ls="--", lw=1.3))
                for j, o in enumerate(opts)]
    for i, (label, obj, kw) in enumerate(entries):
        s = _landing_series(obj)
        lab = label if (i < max_legend or kw.get("color") == "k") else None
        mag = np.sqrt(np.sum(s["T"] ** 2, axis=0))
        _thrust_lines(ax, s["t"], mag, s["step"], 1e-3, label=lab, **kw)
        if planar:
            tilt = np.rad2deg(np.arctan2(s["T"][0], s["T"][1]))
            _thrust_lines(axes[1, 0], s["t"], tilt, s["step"], 1.0, **kw)
    for v in (params.thrust_min, params.thrust_max):
        ax.axhline(v * 1e-3, color="0.5", ls=":", lw=1)
    ax.set_ylabel("thrust |T| [kN]")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(title or "thrust profiles")
    if planar:
        axes[1, 0].set_ylabel("tilt from vertical [deg]")
        axes[1, 0].axhline(0.0, color="0.5", lw=0.8)
    axes[-1, 0].set_xlabel("time [s]")
    for a in axes[:, 0]:
        a.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_landing(run, optimum=None, *, params=None, title=None):
    """One landing at a glance (unit 07): trajectory, speed, thrust and mass, each beside
    the optimum (dashed) when one is given.

    Parameters
    ----------
    run : LandingRun or LandingPlan
    optimum : LandingPlan, optional
    params : LanderParams, optional
        For the thrust bounds and the dry mass (default: the REFERENCES.md vehicle).
    """
    from .systems.lander import LanderParams

    params = LanderParams() if params is None else params
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 6.0))
    series = [("run", _landing_series(run), dict(color="tab:blue", lw=1.4))]
    if optimum is not None:
        series.append(("fuel optimum", _landing_series(optimum),
                       dict(color="k", ls="--", lw=1.2)))
    for label, s, kw in series:
        planar = s["planar"]
        vel = s["x"][2:4] if planar else s["x"][1:2]
        if planar:
            axes[0, 0].plot(s["downrange"], s["h"], label=label, **kw)
        else:
            axes[0, 0].plot(s["t"], s["h"], label=label, **kw)
        axes[0, 1].plot(s["t"], np.sqrt(np.sum(vel**2, axis=0)), label=label, **kw)
        _thrust_lines(axes[1, 0], s["t"], np.sqrt(np.sum(s["T"] ** 2, axis=0)), s["step"],
                      1e-3, label=label, **kw)
        axes[1, 1].plot(s["t"], s["x"][-1], label=label, **kw)
    planar = series[0][1]["planar"]
    if planar:
        axes[0, 0].plot([series[0][1]["target"]], [0.0], "v", color="tab:red", ms=9,
                        label="pad")
    axes[0, 0].set_xlabel("downrange x [m]" if planar else "time [s]")
    axes[0, 0].set_ylabel("altitude h [m]")
    axes[0, 1].set_ylabel("speed |v| [m/s]")
    axes[0, 1].set_yscale("symlog", linthresh=1.0)
    axes[1, 0].set_ylabel("thrust |T| [kN]")
    for v in (params.thrust_min, params.thrust_max):
        axes[1, 0].axhline(v * 1e-3, color="0.5", ls=":", lw=1)
    axes[1, 1].set_ylabel("mass m [kg]")
    axes[1, 1].axhline(params.m_dry, color="tab:red", ls=":", lw=1, label="dry mass")
    for a in axes.ravel():
        a.grid(alpha=0.3)
    for a in (axes[0, 1], axes[1, 0], axes[1, 1]):
        a.set_xlabel("time [s]")
    axes[0, 0].legend(fontsize=8)
    axes[1, 1].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_t_go_search(runs, *, dt: float | None = None, title=None):
    """The Koopman landing controller's 1-D search for the time to go (unit 07): the cost
    J(Np) = fuel + soft terminal penalty of each horizon the search evaluated, against
    t_go = Np dt, with the chosen t_go marked.

    Parameters
    ----------
    runs : LandingRun, a list of them, or a dict label -> run
        From :func:`koopedu.landing.land` (``run.info["t_go_search"]`` holds the costs).
    dt : float, optional
        Control period, s (default: from ``run.info``: t_go_initial / np_initial).
    """
    items = _landing_items(runs)
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for i, (label, run) in enumerate(items):
        info = run.info
        if "t_go_search" not in info:
            raise ValueError("`runs` must come from koopedu.landing.land (no t_go search in "
                             "run.info)")
        step = dt if dt is not None else info["t_go_initial"] / info["np_initial"]
        n = np.array(sorted(info["t_go_search"]), float)
        J = np.array([info["t_go_search"][k] for k in sorted(info["t_go_search"])], float)
        ok = np.isfinite(J)                      # inf: the SOCP was infeasible at that Np
        line, = ax.semilogy(n[ok] * step, J[ok], "o-", ms=4, label=label or f"run {i}")
        ax.axvline(info["t_go_initial"], color=line.get_color(), ls=":", lw=1)
    ax.set_xlabel("time to go t_go = Np dt [s]")
    ax.set_ylabel("cost J (fuel + terminal penalty) [m/s]")
    ax.set_title(title or "Search for the time to go (dotted: chosen)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
