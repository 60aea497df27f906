#!/usr/bin/env python3
"""Strength against particle size under each section rule, from
`icedem study particle-size --sections-csv sizes.csv` (matplotlib and numpy). One panel per
test; each rule's mean strength per D with its fitted size law sigma(D) = sigma_inf (1 + c D)
(least squares, as the study's table), and r^2 in the legend. A rule whose line is flat is the
one whose strength does not depend on the discretisation.

  python3 examples/plot_particle_size.py sizes.csv [--out particle_size.png]
"""
import argparse
import csv
from collections import defaultdict

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

RULES = (("nominal", "o"), ("envelope", "^"), ("tributary", "s"))


def size_law(d, s):
    """sigma = a + b D by least squares: (sigma_inf, c, r2); None with fewer than 2 sizes."""
    if len(d) < 2:
        return None
    b, a = np.polyfit(d, s, 1)
    res = s - (a + b * d)
    tot = np.sum((s - s.mean()) ** 2)
    return a, b / a, 1 - np.sum(res**2) / tot if tot > 0 else 1.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("--out", default="particle_size.png")
    a = ap.parse_args()
    # (scene, rule) -> D -> strengths of the replicates
    data = defaultdict(lambda: defaultdict(list))
    for r in csv.DictReader(open(a.csv)):
        data[(r["scene"], r["section"])][float(r["diameter_mm"])].append(float(r["sigma_MPa"]))
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, scene, name in zip(axes, ("compression", "bending"), ("sigma_c", "sigma_f")):
        for rule, marker in RULES:
            by_d = data.get((scene, rule))
            if not by_d:
                continue
            d = np.array(sorted(by_d))
            s = np.array([np.mean(by_d[x]) for x in d])
            fit = size_law(d, s)
            label = rule
            if fit:
                sigma_inf, c, r2 = fit
                label += f": {sigma_inf:.3g} (1 {c:+.3g} D), r2 {r2:.3f}"
                xs = np.linspace(0, d.max(), 50)
                ax.plot(xs, sigma_inf * (1 + c * xs), "--", lw=0.8)
            ax.plot(d, s, marker, label=label, color=ax.lines[-1].get_color() if fit else None)
        ax.set_xlabel("particle diameter D (mm)")
        ax.set_ylabel(f"{name} (MPa)")
        ax.set_title(scene)
        ax.set_xlim(left=0)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(a.out)


if __name__ == "__main__":
    main()
