#!/usr/bin/env python3
"""Speed against error: time per run against the error relative to the converged reference,
from `icedem study accuracy --csv accuracy.csv` (matplotlib only). Uses the per-run thread CPU
time (column cpu_s) when present, as it is robust on a shared machine, else the wall time. The
Pareto frontier of each scene is drawn as a step line; the default settings are red.

  python3 examples/plot_accuracy.py accuracy.csv [--out accuracy.png]
"""
import argparse
import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("--out", default="accuracy.png")
    a = ap.parse_args()
    rows = list(csv.DictReader(open(a.csv)))
    tcol = "cpu_s" if rows and "cpu_s" in rows[0] else "wall_s"
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, (scene, marker) in zip(axes, (("compression", "o"), ("bending", "s"))):
        pts = []
        for r in rows:
            if r["scene"] != scene or r["mean_MPa"] in ("", "nan"):
                continue
            err = abs(float(r["relative_to_reference"])) * 100
            t = float(r[tcol])
            ref = r["case"].startswith("reference")
            pts.append((t, max(err, 0.01), r["case"], ref))
            col = "tab:red" if r["case"] == "defaults" else ("tab:green" if ref else "tab:blue")
            ax.scatter(t, max(err, 0.01), marker=marker, s=36 if r["case"] != "defaults" else 70, c=col, zorder=3)
            ax.annotate(r["case"], (t, max(err, 0.01)), fontsize=6, xytext=(3, 2), textcoords="offset points")
        # Pareto frontier: cheapest point at each error level (the reference itself excluded).
        front, best = [], float("inf")
        for t, e, _, ref in sorted(p for p in pts if not p[3]):
            if e < best:
                front.append((t, e))
                best = e
        if front:
            ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="grey", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"{'CPU' if tcol == 'cpu_s' else 'wall'} time per forward run (s)")
        ax.set_ylabel("|error of the mean| vs converged reference (%)")
        ax.set_title(f"{scene} (red: defaults; grey: Pareto frontier)", fontsize=9)
        ax.axhline(1.0, color="grey", lw=0.8, ls="--")
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(a.out, dpi=90)
    print(a.out)


if __name__ == "__main__":
    main()
