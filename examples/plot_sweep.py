#!/usr/bin/python3
"""Plots of a sweep table (icedem sweep), as the paper's Figs. 10-16 (Ji et al. 2016).

    /usr/bin/python3 examples/plot_sweep.py study.h5 [more.h5 ...] --out docs/img

Several tables (e.g. the full grid and extra diagonal sweeps) are read as one: a run that
appears in more than one table (same scene and parameters) is drawn once, and the script says
whether the copies agree. It writes, for each mu_b in the table, contour maps of sigma_c, sigma_f and sigma_c / sigma_f over
(sigma_n^b, sigma_s^b) (Figs. 10-13: sweep_contours_mu<mu_b>.png), and the relations at
sigma_n^b = sigma_s^b = sigma_b: sigma_c / sigma_f against mu_b (Fig. 14, Eq. 12), sigma_c
against sigma_b and its slope against mu_b (Fig. 15, Eq. 13), sigma_f against mu_b and against
sigma_b (Fig. 16, Eq. 14), each with the fitted line and the paper's. Only runs with status
"ok" are drawn; a table that is still filling is fine (missing points are blank).
Needs h5py, numpy and matplotlib (Debian: python3-h5py python3-matplotlib).
"""
import argparse
import os
import sys

import h5py
import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

PAPER_FIG = {0.0: 10, 0.1: 11, 0.2: 12, 0.3: 13}
EQ12 = (6.59, 1.57)
EQ13 = (13.27, 3.19)
EQ14 = 2.03
DPI = 80


def text(values):
    return np.array([v.decode() if isinstance(v, bytes) else str(v) for v in values])


AXES = ("material.mu_b", "material.sigma_n_MPa", "material.sigma_s_MPa")


def attr_text(f, key):
    v = f.attrs.get(key, b"")
    return v.decode() if isinstance(v, bytes) else str(v)


def read_table(path):
    with h5py.File(path, "r") as f:
        if attr_text(f, "kind") != "sweep":
            sys.exit(f"{path}: not a sweep table (kind {f.attrs.get('kind')!r})")
        g = f["table"]
        name = attr_text(f, "name")
        n = len(g["point"])
        # Values of axes other than the three strengths: part of a run's identity.
        others = [k for k in attr_text(f, "axes").split("\n") if k and k not in AXES]
        other = np.array([", ".join(f"{k} = {text(g[k][i:i + 1])[0]}" for k in others)
                          for i in range(n)], dtype=object)
        t = {
            "scene": text(g["scene"][:]),
            "sn": g["sigma_n_b_MPa"][:],
            "ss": g["sigma_s_b_MPa"][:],
            "mu": g["mu_b"][:],
            "sigma": g["sigma_MPa"][:],
            "status": text(g["status"][:]),
            "other": other,
        }
    return name, t


def run_key(t, i, with_scene=True):
    k = (round(float(t["sn"][i]), 9), round(float(t["ss"][i]), 9), round(float(t["mu"][i]), 9),
         t["other"][i])
    return (t["scene"][i],) + k if with_scene else k


def merge(tables):
    """Rows of several tables as one; a run present twice is kept once (the first copy)."""
    t = {k: np.concatenate([x[k] for x in tables]) for k in tables[0]}
    seen, keep, differ, same = {}, [], 0, 0
    for i in range(len(t["sn"])):
        k = run_key(t, i)
        if k in seen:
            j = seen[k]
            if t["status"][i] == t["status"][j] and t["sigma"][i] == t["sigma"][j]:
                same += 1
            else:
                differ += 1
            continue
        seen[k] = i
        keep.append(i)
    if same or differ:
        print(f"{same + differ} runs appear in more than one table: {same} identical, "
              f"{differ} different (the first copy is drawn)")
    return {k: v[keep] for k, v in t.items()}


def pairs(t):
    """Per parameter point with both tests ok: (sn, ss, mu, sigma_c, sigma_f)."""
    ok = t["status"] == "ok"
    comp, bend = {}, {}
    for i in range(len(t["sn"])):
        if ok[i] and t["scene"][i] in ("compression", "bending"):
            (comp if t["scene"][i] == "compression" else bend)[run_key(t, i, False)] = i
    rows = []
    for p, i in comp.items():
        j = bend.get(p)
        if j is not None:
            rows.append((t["sn"][i], t["ss"][i], t["mu"][i], t["sigma"][i], t["sigma"][j]))
    return np.array(rows).reshape(-1, 5)


def grid(x, y, z, xs, ys):
    out = np.full((len(ys), len(xs)), np.nan)
    for a, b, c in zip(x, y, z):
        out[np.searchsorted(ys, b), np.searchsorted(xs, a)] = c
    return out


def contours(t, mu, outdir, prefix, label):
    ok = (t["status"] == "ok") & np.isclose(t["mu"], mu)
    xs, ys = np.unique(t["sn"]), np.unique(t["ss"])
    if len(xs) < 2 or len(ys) < 2:
        return None
    X, Y = np.meshgrid(xs, ys)
    fields = []
    for scene in ("compression", "bending"):
        m = ok & (t["scene"] == scene)
        fields.append(grid(t["sn"][m], t["ss"][m], t["sigma"][m], xs, ys))
    fields.append(fields[0] / fields[1])
    # A contour map needs at least one filled 2 x 2 cell (diagonal-only data has none).
    f = np.isfinite(fields[2])
    if not (f[:-1, :-1] & f[1:, :-1] & f[:-1, 1:] & f[1:, 1:]).any():
        return None
    titles = [r"(a) $\sigma_c$ (MPa)", r"(b) $\sigma_f$ (MPa)", r"(c) $\sigma_c / \sigma_f$"]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.9), constrained_layout=True)
    for k, (ax, z, title) in enumerate(zip(axes, fields, titles)):
        zm = np.ma.masked_invalid(z)
        if zm.count() >= 4:
            if k == 2:
                # The ratio spans an order of magnitude: levels that resolve the paper's
                # range (1.2 to 2.1 at mu_b = 0, 2.6 and 3.5 on the diagonal) and the rest.
                lv = [1.0, 1.2, 1.4, 1.6, 1.8, 2.1, 2.6, 3.0, 3.5, 4.0, 5.0, 6.0, 8.0, 10.0,
                      13.0, 16.0, 20.0, 30.0]
                lo, hi = float(zm.min()), float(zm.max())
                lv = [lo * 0.999] + [v for v in lv if lo * 0.999 < v < hi * 1.001] + [hi * 1.001]
                norm = matplotlib.colors.BoundaryNorm(lv, 256)
                cf = ax.contourf(X, Y, zm, levels=lv, cmap="viridis", norm=norm)
                cs = ax.contour(X, Y, zm, levels=[v for v in (1.2, 2.1, 2.6, 3.5) if v in lv],
                                colors="w", linewidths=0.9)
                ax.clabel(cs, fmt="%.2g", fontsize=8)
                cb = fig.colorbar(cf, ax=ax, ticks=lv[1:-1])
                cb.ax.tick_params(labelsize=7)
            else:
                cf = ax.contourf(X, Y, zm, levels=12, cmap="viridis")
                cs = ax.contour(X, Y, zm, levels=cf.levels[::2], colors="k", linewidths=0.5)
                ax.clabel(cs, fmt="%.2g", fontsize=7)
                fig.colorbar(cf, ax=ax)
        ax.plot(X, Y, "k.", ms=2)
        lim = [max(xs[0], ys[0]), min(xs[-1], ys[-1])]
        ax.plot(lim, lim, "r--", lw=0.8)
        ax.set_xlabel(r"$\sigma_n^b$ (MPa)")
        ax.set_ylabel(r"$\sigma_s^b$ (MPa)")
        ax.set_title(title)
    fig_no = next((n for m, n in PAPER_FIG.items() if abs(m - mu) < 1e-9), None)
    ref = f" (paper Fig. {fig_no})" if fig_no else ""
    fig.suptitle(f"{label}: $\\mu_b$ = {mu:g}{ref}")
    path = os.path.join(outdir, f"{prefix}contours_mu{mu:g}.png")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def line_fit(x, y):
    if len(np.unique(x)) < 2:
        return np.nan, np.nan
    a, b = np.polyfit(x, y, 1)
    return a, b


def prop_fit(x, y):
    return float(np.dot(x, y) / np.dot(x, x)) if len(x) and np.dot(x, x) > 0 else np.nan


def relations(t, outdir, prefix, label):
    paths = []
    diag = np.isclose(t["sn"], t["ss"], rtol=1e-9, atol=0)
    ok = t["status"] == "ok"
    mus = np.unique(t["mu"])
    p = pairs(t)
    pd = p[np.isclose(p[:, 0], p[:, 1], rtol=1e-9, atol=0)] if len(p) else p
    mm = np.linspace(min(mus.min(), 0.0), max(mus.max(), 0.3), 20)

    # Fig. 14: sigma_c / sigma_f against mu_b on the diagonal (Eq. 12).
    fig, ax = plt.subplots(figsize=(5.2, 4), constrained_layout=True)
    if len(pd):
        r = pd[:, 3] / pd[:, 4]
        sc = ax.scatter(pd[:, 2], r, c=pd[:, 0], cmap="viridis", s=18, label="runs")
        fig.colorbar(sc, ax=ax, label=r"$\sigma_b$ (MPa)")
        a, b = line_fit(pd[:, 2], r)
        if np.isfinite(a):
            ax.plot(mm, a * mm + b, "C0-", label=f"fit {a:.2f} $\\mu_b$ + {b:.2f}")
    ax.plot(mm, EQ12[0] * mm + EQ12[1], "k--", label="paper Eq. 12: 6.59 $\\mu_b$ + 1.57")
    ax.plot([0.2, 0.3], [2.6, 3.5], "kx", ms=8, label="paper: about 2.6 and 3.5")
    ax.set_xlabel(r"$\mu_b$")
    ax.set_ylabel(r"$\sigma_c / \sigma_f$ at $\sigma_n^b = \sigma_s^b$")
    ax.set_title(f"{label}: Fig. 14")
    ax.legend(fontsize=8)
    paths.append(os.path.join(outdir, f"{prefix}fig14_ratio_vs_mu.png"))
    fig.savefig(paths[-1], dpi=DPI)
    plt.close(fig)

    # Fig. 15: sigma_c against sigma_b per mu_b, and the slopes against mu_b (Eq. 13).
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    slopes = []
    for k, mu in enumerate(mus):
        m = ok & diag & (t["scene"] == "compression") & np.isclose(t["mu"], mu)
        if not m.any():
            continue
        x, y = t["sn"][m], t["sigma"][m]
        o = np.argsort(x)
        ax1.plot(x[o], y[o], "o", color=f"C{k}", ms=4, label=f"$\\mu_b$ = {mu:g}")
        s = prop_fit(x, y)
        slopes.append((mu, s))
        xx = np.array([0, x.max()])
        ax1.plot(xx, s * xx, "-", color=f"C{k}", lw=0.8)
    ax1.set_xlabel(r"$\sigma_b = \sigma_n^b = \sigma_s^b$ (MPa)")
    ax1.set_ylabel(r"$\sigma_c$ (MPa)")
    ax1.set_title("(a) uniaxial compressive strength")
    ax1.legend(fontsize=8)
    if slopes:
        s = np.array(slopes)
        ax2.plot(s[:, 0], s[:, 1], "o", label=r"slope of $\sigma_c$ vs $\sigma_b$")
        a, b = line_fit(s[:, 0], s[:, 1])
        if np.isfinite(a):
            ax2.plot(mm, a * mm + b, "C0-", label=f"fit {a:.2f} $\\mu_b$ + {b:.2f}")
    ax2.plot(mm, EQ13[0] * mm + EQ13[1], "k--", label="paper Eq. 13: 13.27 $\\mu_b$ + 3.19")
    ax2.set_xlabel(r"$\mu_b$")
    ax2.set_ylabel(r"$\sigma_c / \sigma_b$")
    ax2.set_title("(b) Eq. 13")
    ax2.legend(fontsize=8)
    fig.suptitle(f"{label}: Fig. 15")
    paths.append(os.path.join(outdir, f"{prefix}fig15_compression.png"))
    fig.savefig(paths[-1], dpi=DPI)
    plt.close(fig)

    # Fig. 16: sigma_f against mu_b per sigma_b, and against sigma_b (Eq. 14).
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    m = ok & diag & (t["scene"] == "bending")
    for k, sb in enumerate(np.unique(t["sn"][m])):
        n = m & np.isclose(t["sn"], sb)
        o = np.argsort(t["mu"][n])
        ax1.plot(t["mu"][n][o], t["sigma"][n][o], "o-", ms=4, label=f"$\\sigma_b$ = {sb:g} MPa")
    ax1.set_xlabel(r"$\mu_b$")
    ax1.set_ylabel(r"$\sigma_f$ (MPa)")
    ax1.set_title(r"(a) flexural strength against $\mu_b$")
    if m.any():  # headroom so that the legend does not cover the lines
        ax1.set_ylim(0, 1.5 * float(np.nanmax(t["sigma"][m])))
    ax1.legend(fontsize=7, ncol=3, loc="upper center")
    if m.any():
        x, y = t["sn"][m], t["sigma"][m]
        sc = ax2.scatter(x, y, c=t["mu"][m], cmap="viridis", s=18)
        fig.colorbar(sc, ax=ax2, label=r"$\mu_b$")
        e = prop_fit(x, y)
        xx = np.array([0, x.max()])
        ax2.plot(xx, e * xx, "C0-", label=f"fit {e:.2f} $\\sigma_b$")
        ax2.plot(xx, EQ14 * xx, "k--", label=r"paper Eq. 14: 2.03 $\sigma_b$")
    ax2.set_xlabel(r"$\sigma_b$ (MPa)")
    ax2.set_ylabel(r"$\sigma_f$ (MPa)")
    ax2.set_title("(b) Eq. 14")
    ax2.legend(fontsize=8)
    fig.suptitle(f"{label}: Fig. 16")
    paths.append(os.path.join(outdir, f"{prefix}fig16_flexural.png"))
    fig.savefig(paths[-1], dpi=DPI)
    plt.close(fig)
    return paths


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("table", nargs="+", help="sweep table(s) (HDF5) written by icedem sweep")
    ap.add_argument("--out", default=".", help="output directory (default: .)")
    ap.add_argument("--prefix", default="sweep_", help="file name prefix (default: sweep_)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    read = [read_table(p) for p in a.table]
    t = merge([x[1] for x in read])
    label = read[0][0] or os.path.basename(a.table[0])
    if len(read) > 1:
        label += f" + {len(read) - 1} table(s)"
    written = []
    for mu in np.unique(t["mu"]):
        p = contours(t, float(mu), a.out, a.prefix, label)
        if p:
            written.append(p)
    written += relations(t, a.out, a.prefix, label)
    for p in written:
        print(f"{p} ({os.path.getsize(p) // 1024} KB)")


if __name__ == "__main__":
    main()
