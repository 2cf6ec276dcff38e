"""Bearing figures: the film pressure field, the design chart over eccentricity and the
flow factors of a texture. Plain arrays in, figures out: nothing here solves a film."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.transforms import blended_transform_factory
from numpy.typing import ArrayLike

COEFFICIENT_NAMES = ("xx", "xy", "yx", "yy")


def _periodic(theta_deg: np.ndarray, field: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Close the periodic theta direction (append theta = 360 deg)."""
    return np.append(theta_deg, 360.0), np.concatenate([field, field[:, :1]], axis=1)


def pressure_figure(
    theta: ArrayLike,
    z: ArrayLike,
    pressure: ArrayLike,
    cavitated: ArrayLike,
    title: str = "",
    pressure_label: str = "pressure [bar]",
    z_label: str = "z [mm]",
) -> plt.Figure:
    """Film pressure over the unwrapped bearing surface (paper Fig. 1 style).

    ``theta`` (N,) rad, ``z`` (M+1,) axial positions (already in the unit of
    ``z_label``), ``pressure`` (M+1, N) in the unit of ``pressure_label``, ``cavitated``
    (M+1, N) bool (true where the film is ruptured). Left: surface; right: filled
    contour with the cavitated region hatched and outlined.
    """
    th = np.degrees(np.asarray(theta, dtype=float))
    zz = np.asarray(z, dtype=float)
    p = np.asarray(pressure, dtype=float)
    cav = np.asarray(cavitated, dtype=bool)
    thc, pc = _periodic(th, p)
    _, cc = _periodic(th, cav.astype(float))
    T, Z = np.meshgrid(thc, zz)
    fig = plt.figure(figsize=(12, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot_surface(T, Z, pc, cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel("theta [deg]")
    ax.set_ylabel(z_label)
    ax.set_zlabel(pressure_label)
    ax.set_title("pressure field")
    bx = fig.add_subplot(1, 2, 2)
    cs = bx.contourf(T, Z, pc, levels=30, cmap="viridis")
    fig.colorbar(cs, ax=bx, label=pressure_label)
    if cav.any():
        bx.contourf(T, Z, cc, levels=[0.5, 1.5], colors="none", hatches=["//"])
        bx.contour(T, Z, cc, levels=[0.5], colors="white", linewidths=1.0)
        bx.plot([], [], color="white", lw=1.0, label="cavitation boundary (hatched: ruptured)")
        bx.legend(loc="upper right", fontsize=8, facecolor="0.8")
    bx.set_xlabel("theta [deg] (from x towards y)")
    bx.set_ylabel(z_label)
    bx.set_xlim(0.0, 360.0)
    bx.set_title("pressure map")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def design_chart_figure(
    eccentricity: ArrayLike,
    sommerfeld: ArrayLike,
    attitude_deg: ArrayLike,
    stiffness: ArrayLike,
    damping: ArrayLike | None,
    title: str = "",
) -> plt.Figure:
    """Classic design chart over the eccentricity ratio.

    ``sommerfeld``, ``attitude_deg`` (n,); ``stiffness`` (n, 2, 2) dimensionless
    ``K C / W``; ``damping`` (n, 2, 2) dimensionless ``D C Omega / W`` or ``None`` when
    not available (drawn as a note). Four panels: S (log), attitude, K, D.
    """
    e = np.asarray(eccentricity, dtype=float)
    k = np.asarray(stiffness, dtype=float).reshape(-1, 4)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
    (ax, bx), (cx, dx) = axes
    ax.semilogy(e, np.asarray(sommerfeld, dtype=float), "o-")
    ax.set_ylabel("Sommerfeld number S [-]")
    ax.set_title("load capacity")
    bx.plot(e, np.asarray(attitude_deg, dtype=float), "o-")
    bx.set_ylabel("attitude angle [deg]")
    bx.set_title("attitude")
    for j, name in enumerate(COEFFICIENT_NAMES):
        cx.plot(e, k[:, j], "o-", ms=3, label=f"K{name}")
    cx.set_ylabel("stiffness K C / W [-]")
    cx.set_title("stiffness coefficients")
    if damping is not None:
        d = np.asarray(damping, dtype=float).reshape(-1, 4)
        for j, name in enumerate(COEFFICIENT_NAMES):
            dx.plot(e, d[:, j], "o-", ms=3, label=f"C{name}")
        dx.legend(fontsize=8)
    else:
        dx.text(
            0.5,
            0.5,
            "damping not available\nfor this model",
            ha="center",
            va="center",
            transform=dx.transAxes,
        )
    dx.set_ylabel("damping D C Omega / W [-]")
    dx.set_title("damping coefficients")
    cx.legend(fontsize=8)
    for a in axes.ravel():
        a.grid(alpha=0.3)
        a.set_xlabel("eccentricity ratio e/C [-]")
    for a in (cx, dx):
        a.axhline(0.0, color="k", lw=0.6)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def flow_factor_figure(
    h0: ArrayLike,
    cell: Mapping[str, ArrayLike],
    table: Mapping[str, ArrayLike],
    closed_form: Mapping[str, ArrayLike] | None,
    table_nodes: ArrayLike,
    contact_gap: float,
    title: str = "",
    names: Sequence[str] = ("a11", "a22", "b1"),
) -> plt.Figure:
    """Flow factors over the plain film (paper Fig. 2 style) and the interpolation error.

    ``cell``, ``table``, ``closed_form`` map ``'a11'``, ``'a22'``, ``'b1'`` to arrays of
    the shape of ``h0``: the numerical cell solution, the spline table, the closed form
    (or ``None``). Top row: the factors; bottom: the relative error of the table against
    the cell solution (and of the cell solution against the closed form).
    """
    h = np.asarray(h0, dtype=float)
    fig, axes = plt.subplots(
        2, 3, figsize=(12, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]}
    )
    labels = {"a11": "A11", "a22": "A22", "b1": "B1"}
    tiny = np.finfo(float).tiny
    for j, name in enumerate(names):
        ax, ex = axes[0, j], axes[1, j]
        c = np.asarray(cell[name], dtype=float)
        t = np.asarray(table[name], dtype=float)
        if closed_form is not None:
            ax.plot(
                h, np.asarray(closed_form[name], dtype=float), "k-", lw=1.2, label="closed form"
            )
        ax.plot(h, c, "o", ms=4, mfc="none", label="cell problem")
        ax.plot(h, t, "--", lw=1.0, label="table (cubic spline)")
        ax.axvline(contact_gap, color="tab:red", lw=0.8, ls=":", label="contact")
        ax.set_ylabel(f"{labels[name]} [-]")
        ax.set_xlabel("plain film h0 / C [-]")
        ax.set_title(labels[name])
        ax.grid(alpha=0.3)
        err = np.abs(t - c) / np.maximum(np.abs(c), tiny)
        ex.semilogy(h, np.maximum(err, 1e-16), "-", label="table vs cell")
        if closed_form is not None:
            ref = np.asarray(closed_form[name], dtype=float)
            ecf = np.abs(c - ref) / np.maximum(np.abs(ref), tiny)
            ex.semilogy(h, np.maximum(ecf, 1e-16), ":", label="cell vs closed form")
        nodes = np.asarray(table_nodes, dtype=float)
        nodes = nodes[(nodes >= h.min()) & (nodes <= h.max())]
        rug = blended_transform_factory(ex.transData, ex.transAxes)
        ex.plot(
            nodes, np.full(nodes.shape, 0.04), "|", color="0.4", transform=rug, label="table nodes"
        )
        ex.set_xlabel("plain film h0 / C [-]")
        ex.set_ylabel("relative error [-] (floor 1e-16)")
        ex.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[1, 0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
