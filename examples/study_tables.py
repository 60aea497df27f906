#!/usr/bin/env python3
# Tables of docs/parametric_study.md from a sweep table: cost by scene, the mu_b = 0 ratio grid,
# the diagonal, and Eqs. 12 / 14 without the runs that lost tool contact (sigma_n^b = 2 MPa,
# sigma_s^b >= 1 MPa in bending). Usage: python3 examples/study_tables.py study.h5
import sys
import h5py
import numpy as np

g = h5py.File(sys.argv[1], "r")["table"]
d = {k: g[k][:] for k in g.keys()}
scene = np.array([s.decode() if isinstance(s, bytes) else s for s in d["scene"]])
sn, ss, mu, sig = (d[k] for k in ("material.sigma_n_MPa", "material.sigma_s_MPa", "material.mu_b", "sigma_MPa"))
C, F = {}, {}
for i, s in enumerate(scene):
    (C if s == "compression" else F)[(sn[i], ss[i], mu[i])] = sig[i]
for s in ("compression", "bending"):
    m = scene == s
    print(f"{s}: {m.sum()} runs, {d['steps'][m].sum()} steps (mean {d['steps'][m].mean():.0f}, max {d['steps'][m].max()})")
flagged = lambda k: k[0] == 2.0 and k[1] >= 1.0
vals = sorted(set(sn))
print("ratio at mu_b = 0 (rows sigma_s^b, columns sigma_n^b):")
for s in vals[::-1]:
    print(f"{s:5.2f} " + " ".join(f"{C[(n, s, 0.0)] / F[(n, s, 0.0)]:5.2f}" for n in vals))
print("diagonal: sigma_b, sigma_c/sigma_b at mu_b 0..0.3, sigma_f/sigma_b, ratio at mu_b 0..0.3")
for b in vals:
    print(b, [round(C[(b, b, m)] / b, 2) for m in (0, 0.1, 0.2, 0.3)], round(F[(b, b, 0.0)] / b, 2),
          [round(C[(b, b, m)] / F[(b, b, m)], 2) for m in (0, 0.1, 0.2, 0.3)])
for leave_out in (False, True):
    keys = [k for k in C if k[0] == k[1] and not (leave_out and flagged(k))]
    x = np.array([k[2] for k in keys]); y = np.array([C[k] / F[k] for k in keys])
    a, b = np.polyfit(x, y, 1)
    r2 = 1 - ((y - a * x - b) ** 2).sum() / ((y - y.mean()) ** 2).sum()
    xb = np.array([k[0] for k in keys]); yf = np.array([F[k] for k in keys])
    e = (xb * yf).sum() / (xb * xb).sum()
    r2e = 1 - ((yf - e * xb) ** 2).sum() / ((yf - yf.mean()) ** 2).sum()
    means = [np.mean([C[k] / F[k] for k in keys if k[2] == m]) for m in (0.2, 0.3)]
    print(("without flagged" if leave_out else "all rows") +
          f": Eq. 12 a {a:.2f} b {b:.2f} r2 {r2:.3f} n {len(x)}; Eq. 14 e {e:.2f} r2 {r2e:.3f};"
          f" diagonal mean ratio {means[0]:.2f} (mu_b 0.2), {means[1]:.2f} (0.3)")
