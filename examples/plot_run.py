#!/usr/bin/env python3
"""Plots one `icedem run --out RESULT.h5` file (matplotlib + h5py only).

  python3 examples/plot_run.py RESULT.h5 [--prefix OUT]

writes OUT_curve.png (stress-strain for compression, the paper's Fig. 7; maximum normal stress
against deflection for bending, Fig. 8) and OUT_breaks.png (the sample at the last snapshot
coloured by damage, or the break positions coloured by mode: the paper's Figs. 5-6).
"""
import argparse
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("result")
    ap.add_argument("--prefix", default=None, help="output prefix (default: the result's stem)")
    a = ap.parse_args()
    prefix = a.prefix or os.path.splitext(a.result)[0]
    with h5py.File(a.result, "r") as f:
        summary = f["summary"].attrs
        scene = summary["scene"]
        scene = scene.decode() if isinstance(scene, bytes) else str(scene)
        stress = f["curve/stress_Pa"][:] / 1e6
        strain = f["curve/strain"][:]
        disp = f["curve/displacement_m"][:] * 1e3
        mode = f["breaks/mode"][:]
        pos = f["breaks/position_m"][:]
        snaps = sorted(f["snapshots"].keys()) if "snapshots" in f else []
        last = None
        if snaps:
            g = f["snapshots"][snaps[-1]]
            last = (g["position_m"][:], g["damage"][:])

    fig, ax = plt.subplots(figsize=(5, 3.6))
    if scene == "compression":
        ax.plot(strain * 100, stress, lw=1.2)
        ax.set_xlabel("axial strain (%)")
        ax.set_ylabel("axial stress (MPa)")
        ax.set_title("Uniaxial compression (cf. Fig. 7)")
    else:
        ax.plot(disp, stress, lw=1.2)
        ax.set_xlabel("vertical displacement of the loading cylinder (mm)")
        ax.set_ylabel("maximum normal stress, Eq. 11 (MPa)")
        ax.set_title("Three-point bending (cf. Fig. 8)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(prefix + "_curve.png", dpi=120)

    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    if last is not None:
        p, d = last
        sc = ax.scatter(p[:, 0] * 1e3, p[:, 1] * 1e3, p[:, 2] * 1e3, c=d, cmap="inferno_r", vmin=0, vmax=1, s=12)
        fig.colorbar(sc, ax=ax, shrink=0.6, label="mean bond damage")
        ax.set_title(f"{scene}: last snapshot coloured by damage")
    else:
        for m, colour, label in ((0, "tab:blue", "tension"), (1, "tab:red", "shear")):
            sel = mode == m
            ax.scatter(pos[sel, 0] * 1e3, pos[sel, 1] * 1e3, pos[sel, 2] * 1e3, s=8, c=colour,
                       label=f"{label} ({sel.sum()})")
        ax.legend()
        ax.set_title(f"{scene}: broken bonds by mode (cf. Figs. 5-6)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    fig.tight_layout()
    fig.savefig(prefix + "_breaks.png", dpi=120)
    print(prefix + "_curve.png", prefix + "_breaks.png")


if __name__ == "__main__":
    main()
