#!/usr/bin/env python3
"""Speed against error: wall time per run against the error relative to the converged
reference, from `icedem study accuracy --csv accuracy.csv` (matplotlib only).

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
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for scene, marker in (("compression", "o"), ("bending", "s")):
        pts = [r for r in rows if r["scene"] == scene]
        for r in pts:
            err = abs(float(r["relative_to_reference"])) * 100
            wall = float(r["wall_s"])
            ax.scatter(wall, max(err, 0.01), marker=marker, s=40,
                       c="tab:red" if r["case"] == "defaults" else "tab:blue")
            ax.annotate(r["case"], (wall, max(err, 0.01)), fontsize=7, xytext=(4, 2), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per forward run (s)")
    ax.set_ylabel("|error of the mean| vs converged reference (%)")
    ax.set_title("Speed against error (o compression, s bending; red: defaults)")
    ax.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(a.out)


if __name__ == "__main__":
    main()
