"""The paper's figures, panel by panel (Snoeijer et al., PRE 70, 011301 (2004)).

Each ``figNN`` function takes already-loaded inputs (aggregated
measurements, packings, q-model results) and returns a matplotlib Figure;
:func:`save` writes it atomically in every requested format.  Conventions as
in the paper: open circles for bulk data, dots for bottom / layer-to-layer
data, log axes where the paper uses them, error bars from
realization-to-realization scatter.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Circle, FancyArrowPatch  # noqa: E402

from . import summary, units  # noqa: E402
from .analysis import ContactNetwork  # noqa: E402
from .measurement import EnsembleMeasurement  # noqa: E402
from .packing import Packing  # noqa: E402
from .io import atomic_output  # noqa: E402
from .qmodel_result import QModelResult  # noqa: E402
from .theory import q_model_pw  # noqa: E402

BULK = dict(marker="o", mfc="none", mec="k", color="k", ls="none", ms=4, label="bulk")
BOTTOM = dict(marker="o", mfc="k", mec="k", color="k", ls="none", ms=2.5, label="bottom")


def save(fig: plt.Figure, paths: Sequence[str | os.PathLike]) -> None:
    """Write ``fig`` to each path (format from the suffix), atomically."""
    for p in paths:
        with atomic_output(p) as tmp:
            fmt = Path(p).suffix[1:]
            # no creation dates: the same data give the same bytes
            meta = {"pdf": {"CreationDate": None, "ModDate": None}, "svg": {"Date": None}}.get(fmt, {})
            fig.savefig(tmp, format=fmt, dpi=150, bbox_inches="tight", metadata=meta)
    plt.close(fig)


def _errplot(ax, x, y, e, style, **kw):
    ok = np.isfinite(y) & (y > 0) if ax.get_yscale() == "log" else np.isfinite(y)
    st = dict(style)
    st.update(kw)
    ax.errorbar(x[ok], y[ok], yerr=np.nan_to_num(e[ok]), capsize=0, elinewidth=0.6, **st)


def _draw_packing(ax, pk: Packing, net: ContactNetwork, z_range=(0, 12), x_range=None, line_scale=None,
                  color_intralayer: bool = False, label_nc: bool = False, rule: str = "angle"):
    width = pk.width
    x_range = x_range or (0, width)
    z = pk.position[:, 1]
    x = pk.position[:, 0]
    for i in np.flatnonzero((z > z_range[0] - 1) & (z < z_range[1] + 1)):
        ax.add_patch(Circle((x[i], z[i]), pk.radius[i], fc="0.85", ec="0.5", lw=0.3))
    dx = x[net.upper] - x[net.lower]
    dx = units.minimum_image(dx, width)
    segs = np.stack([np.column_stack([x[net.lower], z[net.lower]]),
                     np.column_stack([x[net.lower] + dx, z[net.upper]])], axis=1)
    inside = (z[net.lower] < z_range[1]) & (z[net.upper] > z_range[0])
    f = net.force
    scale = line_scale or 1.5 / np.mean(f[inside])
    intra = net.intralayer(rule) & net.is_bottom[net.lower]
    if color_intralayer:
        ax.add_collection(LineCollection(segs[inside & intra], linewidths=f[inside & intra] * scale, colors="w"))
        ax.add_collection(LineCollection(segs[inside & ~intra], linewidths=f[inside & ~intra] * scale, colors="k"))
    else:
        ax.add_collection(LineCollection(segs[inside], linewidths=f[inside] * scale, colors="k"))
    if label_nc:
        nc = net.n_above(rule)
        for i in np.flatnonzero(net.is_bottom & (x >= x_range[0]) & (x <= x_range[1])):
            ax.text(x[i], z[i] - 0.05, str(nc[i]), ha="center", va="center", fontsize=7, color="tab:red")
    ax.set_xlim(*x_range)
    ax.set_ylim(*z_range)
    ax.set_aspect("equal")
    ax.set_xlabel("x")
    ax.set_ylabel("h")


def fig01(pk: Packing, intralayer_angle: float = 20.0) -> plt.Figure:
    """(a) detail of a packing, force network line width ~ |F|; (b) definition of F and W."""
    net = ContactNetwork(intralayer_angle).compute(pk)
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 4.5), gridspec_kw={"width_ratios": [2.2, 1]})
    width = pk.width
    _draw_packing(a, pk, net, z_range=(0, min(18, 0.75 * width)), x_range=(0, width))
    a.set_title("(a) packing detail, line width $\\propto F$")
    # (b): a particle with n_c = 2, two forces from above and its weight W
    b.set_xlim(-1.6, 1.6)
    b.set_ylim(-1.7, 1.9)
    b.set_aspect("equal")
    b.axis("off")
    b.add_patch(Circle((0, 0), 0.5, fc="0.85", ec="k"))
    for sx in (-1, 1):
        c = np.array([sx * 0.5, 0.87])
        b.add_patch(Circle(tuple(c), 0.5, fc="none", ec="0.6", ls="--"))
        b.add_patch(FancyArrowPatch(tuple(c * 1.05), tuple(c * 0.45), arrowstyle="-|>", mutation_scale=12))
        b.text(*(c * 0.75 + np.array([sx * 0.25, 0])), "$F$", ha="center")
    b.add_patch(FancyArrowPatch((0, -0.5), (0, -1.5), arrowstyle="-|>", mutation_scale=12, color="tab:red"))
    b.text(0.12, -1.2, "$W = mg + \\sum (F)_z$", color="tab:red", fontsize=9)
    b.set_title("(b) $n_c = 2$")
    return fig


def fig02(m: EnsembleMeasurement, pk: Packing) -> plt.Figure:
    """(a) P(f) bulk vs layer-to-layer, log-lin inset; (b) bottom detail with n_c labels."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    x, d, e = summary.pdf(m.forces.f_bulk)
    _errplot(a, x, d, e, BULK)
    x2, d2, e2 = summary.pdf(m.forces.f_l2l)
    _errplot(a, x2, d2, e2, BOTTOM, label="layer-to-layer")
    x3, d3, _ = summary.pdf(m.force_readings.f_l2l_topological)
    a.plot(x3, d3, "--", color="0.4", lw=1, label="layer-to-layer,\ntopological rule")
    plateau = summary.plateau_ratio(m.forces.f_l2l)
    reading = (f"{plateau.value:.2f} $\\pm$ {plateau.err:.2f}" if np.isfinite(plateau.value)
               else "not determined (no forces there)")
    a.text(0.97, 0.97, f"layer-to-layer peak / level at f = 0.15:\n{reading}",
           transform=a.transAxes, ha="right", va="top", fontsize=7)  # above the inset, clear of the data
    a.set_xlim(0, 4)
    a.set_xlabel("$f$")
    a.set_ylabel("$P(f)$")
    a.legend(frameon=False, loc="lower left", fontsize=8)
    a.set_title("(a)")
    ins = a.inset_axes([0.55, 0.42, 0.42, 0.4])
    ins.set_yscale("log")
    _errplot(ins, x, d, e, BULK)
    ins.set_xlim(0, 6)
    ins.set_ylim(1e-5, 2)
    ins.tick_params(labelsize=7)
    net = ContactNetwork(m.config.intralayer_angle).compute(pk)
    _draw_packing(b, pk, net, z_range=(0, 3.2), x_range=(0, min(10.0, pk.width)),
                  color_intralayer=True, label_nc=True, rule=m.config.nc_rule_bottom)
    b.set_facecolor("0.6")
    b.set_title("(b) layer-to-layer (black) and intralayer (white); $n_c$ in red")
    return fig


def fig03(m: EnsembleMeasurement, size: int) -> plt.Figure:
    """Scatter of (f, phi): (a) bulk, (b) layer-to-layer."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8), sharey=True)
    for ax, samples, title in zip(axes, (m.scatter.scatter_bulk, m.scatter.scatter_l2l),
                                  ("(a) bulk", "(b) layer-to-layer")):
        s = samples.rows[:size]
        ax.plot(s[:, 0], s[:, 1], ",k" if len(s) > 2000 else ".k", ms=1.5)
        ax.set_xlim(0, 4)
        ax.set_ylim(0, np.pi)
        ax.set_xlabel("$f$")
        ax.set_title(title)
    axes[0].set_ylabel("$\\varphi$")
    axes[0].set_yticks([0, np.pi / 3, np.pi / 2, 2 * np.pi / 3, np.pi], ["0", "$\\pi/3$", "$\\pi/2$", "$2\\pi/3$", "$\\pi$"])
    return fig


def fig04(m: EnsembleMeasurement) -> plt.Figure:
    """P'(f_z) bulk and layer-to-layer, Eq. (pfzdiv) from the bulk P(f), log inset (Eq. pfzlog)."""
    fig, a = plt.subplots(figsize=(5.5, 4))
    x, d, e = summary.pdf(m.forces.fz_bulk)
    _errplot(a, x, d, e, BULK)
    x2, d2, e2 = summary.pdf(m.forces.fz_l2l)
    _errplot(a, x2, d2, e2, BOTTOM, label="layer-to-layer")
    fz = np.linspace(0.01, 4, 300)
    a.plot(fz, summary.pfz_prediction(m, fz), "k-", lw=1, label="Eq. (pfzdiv)")
    a.set_xlim(0, 3)
    a.set_xlabel("$f_z$")
    a.set_ylabel("$P'(f_z)$")
    a.legend(frameon=False)
    ins = a.inset_axes([0.52, 0.42, 0.45, 0.35])
    h = m.forces.fz_bulk_log
    dl, el = h.density()
    ins.set_xscale("log")
    _errplot(ins, h.centers, dl, el, BULK)
    fzl = np.logspace(-3, 0.5, 100)
    ins.plot(fzl, summary.pfz_prediction(m, fzl), "k-", lw=0.8)
    ins.set_xlabel("$f_z$", fontsize=7)
    ins.tick_params(labelsize=7)
    return fig


def _decomp(ax, h, style, title):
    x, d, e = summary.decomposition(h)
    tot = d.sum(axis=0)
    ax.plot(x, tot, **{**style, "label": "total"})
    for k, ls in zip(range(4), (":", "-.", "--", "-")):
        if d[k].sum() > 0:
            ax.plot(x, d[k], "k", ls=ls, lw=1, label=f"$n_c={k}$")
    ax.set_xlim(0, 4)
    ax.set_xlabel("$w$")
    ax.set_title(title)
    ax.legend(frameon=False, fontsize=7)


def fig05(m: EnsembleMeasurement) -> plt.Figure:
    """(a) P(w) bulk, bottom and 2 < h < 3; (b, c) decompositions Eq. (pwdecomp)."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    a = axes[0]
    x, d, e = summary.pdf(m.weights.w_bulk)
    _errplot(a, x, d, e, BULK)
    x, d, e = summary.pdf(m.weights.w_bottom)
    _errplot(a, x, d, e, BOTTOM)
    for lo, hi in m.config.extra_weight_slices:
        x, d, e = summary.pdf(m.weights.slice(lo, hi))
        a.plot(x, d, "k-", lw=1, label=f"${lo:g} < h < {hi:g}$")
    a.set_xlim(0, 4)
    a.set_xlabel("$w$")
    a.set_ylabel("${\\cal P}(w)$")
    a.legend(frameon=False)
    a.set_title("(a)")
    _decomp(axes[1], m.weights.w_bulk, BULK, "(b) bulk")
    _decomp(axes[2], m.weights.w_bottom, BOTTOM, "(c) bottom")
    return fig


def fig06(m: EnsembleMeasurement) -> plt.Figure:
    """P_1(w), P_2(w) bulk vs bottom, each rescaled to <w> = 1."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.8))
    for ax, k, t in zip(axes, (1, 2), ("(a)", "(b)")):
        for h, st in ((m.weights.w_bulk, BULK), (m.weights.w_bottom, BOTTOM)):
            x, d, e = summary.pnc_rescaled(h, k)
            _errplot(ax, x, d, e, st)
        ax.set_xlim(0, 4)
        ax.set_xlabel("$w$")
        ax.set_ylabel(f"${{\\cal P}}_{k}(w)$")
        ax.set_title(t)
        ax.legend(frameon=False)
    return fig


def fig07(m_crys: EnsembleMeasurement, m_amor: EnsembleMeasurement, pk: Packing) -> plt.Figure:
    """Crystalline packings: (a) picture, (b) P(f) vs amorphous, (c) P(w) bulk and bottom."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    from .stats import histogram_chi2

    net = ContactNetwork(m_crys.config.intralayer_angle).compute(pk)
    width = pk.width
    # a detail, with thin force lines, so that the grains stay visible
    _draw_packing(axes[0], pk, net, z_range=(0, 8), x_range=(0, min(12.0, width)),
                  line_scale=0.8 / np.mean(net.force))
    axes[0].set_title("(a) detail, line width $\\propto F$")
    b = axes[1]
    x, d, e = summary.pdf(m_crys.forces.f_bulk)
    _errplot(b, x, d, e, BULK, label="crystalline")
    x, d, e = summary.pdf(m_amor.forces.f_bulk)
    b.plot(x, d, "k-", lw=1, label="amorphous")
    x, d, _ = summary.pdf(m_crys.force_readings.f_bulk_no_intralayer)
    b.plot(x, d, "--", color="tab:blue", lw=1, label="crystalline, intralayer excluded")
    chi2, dof = histogram_chi2(m_crys.forces.f_bulk, m_amor.forces.f_bulk, 4.0)
    chi2_n, dof_n = histogram_chi2(m_crys.force_readings.f_bulk_no_intralayer,
                                   m_amor.force_readings.f_bulk_no_intralayer, 4.0)
    b.text(0.97, 0.45, f"crystalline vs amorphous, $\\chi^2$/dof:\nevery contact {chi2:.0f}/{dof}\n"
           f"intralayer excluded {chi2_n:.0f}/{dof_n}", transform=b.transAxes, ha="right", fontsize=8)
    b.set_xlim(0, 4)
    b.set_xlabel("$f$")
    b.set_ylabel("$P(f)$")
    b.legend(frameon=False)
    b.set_title("(b)")
    c = axes[2]
    x, d, e = summary.pdf(m_crys.weights.w_bulk)
    _errplot(c, x, d, e, BULK, label="crystalline bulk")
    x, d, e = summary.pdf(m_crys.weights.w_bottom)
    _errplot(c, x, d, e, BOTTOM, label="crystalline bottom")
    # "compare with Fig. 6b": the amorphous bulk P_2(w), normalised on its own
    x, d, _ = summary.pdf_nc(m_amor.weights.w_bulk, 2)
    c.plot(x, d, "k-", lw=1, label="amorphous bulk ${\\cal P}_2(w)$")
    w = np.linspace(0, 4, 200)
    c.plot(w, q_model_pw(w, 2), "k:", lw=1, label="q-model, Eq. (qpw), $n_c=2$")
    c.set_xlim(0, 4)
    c.set_xlabel("$w$")
    c.set_ylabel("${\\cal P}(w)$")
    c.legend(frameon=False)
    c.set_title("(c)")
    return fig


def fig08(m: EnsembleMeasurement) -> plt.Figure:
    """Sorted angle distributions Phi_{n_c}(phi_1 < ... < phi_{n_c}), n_c = 3, 2, 1."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
    for ax, k, t in zip(axes, (3, 2, 1), ("(a)", "(b)", "(c)")):
        h = m.sorted_angles.by_nc(k)
        dens, err = h.density()
        for r, ls in zip(range(k), ("-", "--", ":")):
            ax.plot(h.centers, dens[r], "k", ls=ls, label=f"$\\Phi_{k}(\\varphi_{r + 1})$")
        ax.set_xlim(0, np.pi)
        ax.set_xticks([0, np.pi / 2, np.pi], ["0", "$\\pi/2$", "$\\pi$"])
        ax.set_xlabel("$\\varphi$")
        ax.set_title(f"{t} $n_c={k}$")
        ax.legend(frameon=False, fontsize=8)
    return fig


FIG09_PANELS = (((1, 2), (2, 1)), ((1, 3), (2, 2), (3, 1)), ((2, 3), (3, 2)), ((3, 3),))


def fig09(m: EnsembleMeasurement) -> plt.Figure:
    """P_{n_c n_b}(w) in the bulk."""
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.5))
    h = m.weights.w_bulk_ncnb
    dens, err = h.density()
    styles = ("-", ":", "--")
    for ax, panel, t in zip(axes, FIG09_PANELS, "abcd"):
        for (nc, nb), ls in zip(panel, styles):
            ax.plot(h.centers, dens[nc, nb], "k", ls=ls, label=f"${{\\cal P}}_{{{nc}{nb}}}$")
        ax.set_xlim(0, 4)
        ax.set_xlabel("$w$")
        ax.set_title(f"({t})")
        ax.legend(frameon=False)
    return fig


def fig10(q: QModelResult) -> plt.Figure:
    """q-model with random connectivity: (a) bonds, (b) P(w) bulk (p=0.3) and bottom (p=0.9)."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.8), gridspec_kw={"width_ratios": [1, 1.6]})
    a.set_aspect("equal")
    a.axis("off")
    for row in range(3):
        for col in range(4):
            a.plot(col, -row, "ko", ms=8, mfc="w")
            if row < 2:
                for dc in (-1, 0, 1):
                    if 0 <= col + dc < 4:
                        cut = (row, col) == (0, 1) and dc == 1
                        a.plot([col, col + dc], [-row, -row - 1], "k" + (":" if cut else "-"), lw=1)
    a.set_title("(a) one of three bonds cut with prob. $p$")
    layers = q.w2.shape[1]
    bulk = layers - 2
    bottom = layers - 1
    c = 0.5 * (q.w_edges[1:] + q.w_edges[:-1])
    b.plot(c, q.p_w(bulk), **{**BULK, "label": f"bulk, $p={q.p:g}$"})
    b.plot(c, q.p_w(bottom), **{**BOTTOM, "label": f"bottom, $p={q.p_bottom:g}$"})
    b.set_xlim(0, 4)
    b.set_xlabel("$w$")
    b.set_ylabel("${\\cal P}(w)$")
    b.legend(frameon=False)
    rb, rt = q.rho(bottom), q.rho(bulk)
    fmt = lambda r: ", ".join(f"{v:.2f}" for v in r)  # noqa: E731
    b.set_title(f"(b) $\\rho_{{0..3}}$: bulk {fmt(rt)}; bottom {fmt(rb)}", fontsize=8)
    return fig


def fig11(m: EnsembleMeasurement) -> plt.Figure:
    """<w^2>(h) and <f^2>(h), the top surface marked."""
    prof = summary.slice_profile(m)
    top = summary.top_surface(m)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    for ax, key, lab, t in zip(axes, ("w2", "f2"), ("$\\langle w^2\\rangle$", "$\\langle f^2\\rangle$"), "ab"):
        ok = np.isfinite(prof[key]) & (prof["count"] > 1)
        ax.errorbar(prof["h"][ok], prof[key][ok], yerr=np.nan_to_num(prof[key + "_err"][ok]), fmt="o", mfc="none",
                    color="k", ms=3, elinewidth=0.6)
        ax.annotate(f"top, h = {top.value:.1f}", xy=(top.value, 0.02), xycoords=("data", "axes fraction"),
                    xytext=(top.value - 8, 0.25), textcoords=("data", "axes fraction"), ha="center",
                    arrowprops=dict(arrowstyle="->"))
        ax.set_xlabel("$h$")
        ax.set_ylabel(lab)
        ax.set_title(f"({t})")
    return fig


def fig12(q3_inj: QModelResult, q3_noinj: QModelResult, q2_inj: QModelResult, q2_noinj: QModelResult) -> plt.Figure:
    """t |<w^2>^(t) - <w^2>^(inf)| against t (lin-log), with and without injection; 3D and the 2D analogue."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, (qi, qn), limit, title in ((axes[0], (q3_inj, q3_noinj), 4 / 3, "(a) 3D (fcc)"),
                                       (axes[1], (q2_inj, q2_noinj), 3 / 2, "(b) 2D, $N=2$")):
        styles = ((qi, dict(marker="o", mfc="k", mec="k", color="k", ls="-", lw=0.8, ms=3.5), "with injection"),
                  (qn, dict(marker="s", mfc="none", mec="k", color="k", ls="--", lw=0.8, ms=3.5), "without injection"))
        for q, st, lab in styles:
            w2, err = q.w2_mean()
            t = np.arange(w2.size)
            sel = t >= 1
            # averaged in logarithmic bins of t: the per-layer noise beyond t ~ 300 hides the trend
            tb, yb, eb = summary.log_binned(t[sel], t[sel] * np.abs(w2[sel] - limit), t[sel] * np.nan_to_num(err[sel]))
            ax.errorbar(tb, yb, yerr=eb, capsize=0, elinewidth=0.6, label=lab, **st)
        ax.set_xscale("log")
        ax.set_xlabel("$t$ (log bins, 10 per decade)")
        ax.set_ylabel(f"$t\\,|\\langle w^2\\rangle^{{(t)}} - {limit:.4g}|$")
        ax.set_title(title)
        ax.legend(frameon=False)
    return fig


def depth_profiles(measurements: dict[str, EnsembleMeasurement]) -> plt.Figure:
    """rho_{n_c}(h) (bulk n_c rule, bottom layer excluded) and <n_c + n_b>(h) of each ensemble:
    the crystal's order depends on the height (Sec. IV-A states rho_2 = 0.9, rho_1 = 0.1 without
    a region)."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    markers = ("o", "s", "^", "D", "v")
    for (ens, m), mk in zip(measurements.items(), markers):
        p = summary.depth_profile(m)
        h = 0.5 * (p["h_lo"] + p["h_hi"])
        for k, ls, fill in ((1, ":", "none"), (2, "-", "k"), (3, "--", "0.6")):
            ok = np.isfinite(p["rho"][:, k])
            a.errorbar(h[ok], p["rho"][ok, k], yerr=p["rho_err"][ok, k], marker=mk, mfc=fill, mec="k", color="k",
                       ls=ls, lw=0.8, ms=4, capsize=0, elinewidth=0.6, label=f"{ens}, $\\rho_{k}$")
        ok = np.isfinite(p["coordination"])
        b.errorbar(h[ok], p["coordination"][ok], yerr=p["coordination_err"][ok], marker=mk, mfc="none", mec="k",
                   color="k", ls="-", lw=0.8, ms=4, capsize=0, elinewidth=0.6, label=ens)
    a.set_xlabel(f"$h$ (bins of {next(iter(measurements.values())).config.depth_bin:g} d)")
    a.set_ylabel("$\\rho_{n_c}(h)$")
    a.set_ylim(0, 1)
    a.legend(frameon=False, fontsize=7, ncol=2)
    a.set_title("(a) fraction of particles with $n_c$ contacts from above")
    b.set_xlabel("$h$")
    b.set_ylabel("$\\langle n_c + n_b\\rangle(h)$")
    b.legend(frameon=False, fontsize=8)
    b.set_title("(b) contacts per particle")
    return fig


def hard_particles(ms: dict[str, EnsembleMeasurement]) -> plt.Figure:
    """The paper's softness (deformation 1e-3, lines) against harder particles (1e-4, symbols):
    bulk P(f), bulk and bottom P(w), and the bulk and bottom rho_{n_c}, for both ensembles."""
    fig, axes = plt.subplots(1, 4, figsize=(17, 3.8))
    for ens, color in (("amorphous", "k"), ("crystalline", "tab:blue")):
        soft, hard = ms[ens], ms[f"{ens}_hard"]
        for ax, pick, xl in ((axes[0], lambda m: m.forces.f_bulk, "$f$ (bulk)"),
                             (axes[1], lambda m: m.weights.w_bulk, "$w$ (bulk)"),
                             (axes[2], lambda m: m.weights.w_bottom, "$w$ (bottom)")):
            x, d, _ = summary.pdf(pick(soft))
            ax.plot(x, d, "-", color=color, lw=1, label=f"{ens}, soft")
            x, d, e = summary.pdf(pick(hard))
            _errplot(ax, x, d, e, dict(marker="o", mfc="none", mec=color, color=color, ls="none", ms=3.5),
                     label=f"{ens}, hard")
            ax.set_xlim(0, 4)
            ax.set_xlabel(xl)
        for region, offset, mk in (("bulk", -0.2, "o"), ("bottom", 0.2, "s")):
            for m, fill, dx in ((soft, color, -0.05), (hard, "none", 0.05)):
                rho, err = summary.rho_nc(m, region)
                k = np.arange(5)
                axes[3].errorbar(k + offset + dx + (0.02 if color != "k" else 0), rho[:5], yerr=err[:5], marker=mk,
                                 mfc=fill, mec=color, color=color, ls="none", ms=4, capsize=0)
    axes[0].set_ylabel("$P(f)$")
    axes[1].set_ylabel("${\\cal P}(w)$")
    axes[2].set_ylabel("${\\cal P}(w)$")
    axes[0].legend(frameon=False, fontsize=7)
    axes[3].set_xlabel("$n_c$ (circles bulk, squares bottom; filled soft, open hard)")
    axes[3].set_ylabel("$\\rho_{n_c}$")
    for ax, t in zip(axes, "abcd"):
        ax.set_title(f"({t})")
    return fig


def sensitivity(amor: EnsembleMeasurement, crys: EnsembleMeasurement) -> plt.Figure:
    """The open definitions: (a) bottom rho_{n_c} (amorphous) and the crystal's bulk rho_2 under
    every intralayer rule; (b) <w^2>(h) with per-realization and per-ensemble slice rescaling;
    (c) the relaxation depths under each rescaling and top-surface definition."""
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(16, 3.8))
    fig.subplots_adjust(wspace=0.75)
    rules = amor.config.rule_variants
    x = np.arange(len(rules))
    for k, mk in zip(range(4), ("v", "o", "s", "^")):
        vals = [summary.rho_nc(amor, "bottom", r) for r in rules]
        a.errorbar(x, [v[0][k] for v in vals], yerr=[v[1][k] for v in vals], marker=mk, mfc="none", mec="k",
                   color="k", ls="-", lw=0.6, ms=4, capsize=0, label=f"amorphous bottom $\\rho_{k}$")
    vals = [summary.rho_nc(crys, "bulk", r) for r in crys.config.rule_variants]
    a.errorbar(np.arange(len(vals)), [v[0][2] for v in vals], yerr=[v[1][2] for v in vals], marker="D", mfc="tab:blue",
               mec="tab:blue", color="tab:blue", ls="--", lw=0.6, ms=4, capsize=0, label="crystal bulk $\\rho_2$")
    a.set_xticks(x, rules, rotation=30, fontsize=7)
    a.set_ylabel("$\\rho_{n_c}$")
    a.legend(frameon=False, fontsize=7)
    a.set_title("(a) intralayer rule")
    for rescaling, st in (("realization", dict(marker="o", mfc="none", ls="none")),
                          ("ensemble", dict(marker="x", ls="none"))):
        prof = summary.slice_profile(amor, rescaling)
        ok = np.isfinite(prof["w2"]) & (prof["count"] > 1)
        b.errorbar(prof["h"][ok], prof["w2"][ok], yerr=np.nan_to_num(prof["w2_err"][ok]), color="k", ms=3.5,
                   capsize=0, elinewidth=0.6, label=f"rescaled per slice and {rescaling}", **st)
    b.set_xlabel("$h$")
    b.set_ylabel("$\\langle w^2\\rangle$")
    b.legend(frameon=False, fontsize=7)
    b.set_title("(b) slice rescaling")
    labels, values, errors = [], [], []
    for key in ("w2", "f2"):
        for rescaling in summary.RESCALINGS:
            for top in summary.TOP_SURFACES:
                v = summary.relaxation_depth(amor, key, 0.9, rescaling, top)
                labels.append(f"<{key[0]}^2>, {rescaling}, {top}")
                values.append(v.value)
                errors.append(v.err)
    c.errorbar(values, np.arange(len(values)), xerr=errors, fmt="o", color="k", mfc="none", capsize=0)
    c.axvspan(8, 12, color="0.9", zorder=0, label="paper: ~10")
    c.set_yticks(np.arange(len(values)), labels, fontsize=7)
    c.set_xlabel("relaxation depth below the top surface (90 % of the bulk excess)")
    c.legend(frameon=False, fontsize=7)
    c.set_title("(c) rescaling and top surface")
    return fig
