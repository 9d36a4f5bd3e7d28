"""Figures of Koopman prediction (units 01-03): eigenvalues and spectra against the unit
circle, free-run predictions against the truth, the radial basis functions of thesis
Table 2.1, the training data's angle range, and the error against the lift dimension
(Korda and Mezic 2018, Table 2).

Each function returns a matplotlib ``Figure``; states are rows and time is columns.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from ._args import labelled, vector

__all__ = ["plot_eigenvalues", "plot_spectra", "plot_free_run", "plot_rbf_kernels", "plot_error_vs_n", "plot_angle_range"]


def plot_eigenvalues(eigs, *, title="eigenvalues and the unit circle", zoom=None):
    """Eigenvalues in the complex plane with the unit circle (|lambda| = 1: no decay).

    Parameters
    ----------
    eigs : dict of str to array
        Sets of eigenvalues by label, e.g. ``{"exact": ev1, "EDMD": ev2}``.
    zoom : (re_min, re_max, im_min, im_max), optional
        Axis limits; default shows the whole unit circle.
    """
    eigs = labelled(eigs, "eigs", "array of eigenvalues")
    markers = ["o", "x", "+", "s", "^", "d"]
    fig, ax = plt.subplots(figsize=(4.8, 4.6))
    th = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(th), np.sin(th), "-", color="0.6", lw=1, label="unit circle")
    for i, (key, ev) in enumerate(eigs.items()):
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
    eigs = labelled(eigs, "eigs", "array of eigenvalues")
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
    predictions = labelled(predictions, "predictions", "predicted trajectory (n, T+1)",
                           allow_empty=True)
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
    from ..lifting import RBF_TABLE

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
    n_values = vector(n_values, "n_values")
    ours = vector(ours, "ours", n_values.size)
    theirs = None if theirs is None else vector(theirs, "theirs", n_values.size)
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
