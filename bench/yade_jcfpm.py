# The YADE side of the speed comparison (docs/performance.md, section 6): an icedem compression
# sample with YADE's JCFpm bonds at the Table 1 material, between two plates, one thread.
#   yade -n -j1 -x bench/yade_jcfpm.py [steps] [scale]                 the Table 1 lattice
#   yade -n -j1 -x bench/yade_jcfpm.py steps --packing run.h5         icedem's own spheres
#   yade -n -j1 -x bench/yade_jcfpm.py --to-peak [--packing run.h5]   crushed to the strength
# The lattice is icedem's Table 1 sample (HCP, D = 20 mm, 5 x 5 x 15 spheres, the layers stacked
# along the load), `scale` times as many spheres each way. `--packing` reads the spheres of an
# icedem result file instead: its /particles/radius_m and the positions of its snapshot of step 0
# (before any step), as `icedem run FILE --set run.max_steps=64 --set output.snapshot_every=64
# --out run.h5` writes them. Pairs closer than 1.01 (Ra + Rb) are bonded, the tolerance of
# icedem's random packings (docs/model.md 5.5), each bond stress-free at its initial length.
# The step is YADE's own critical step (PWaveTimeStep x 0.8).
# Timing: `steps` steps after the first (in which JCFpm makes its bonds), the top plate at
# 0.05 m/s; prints the spheres, bonds, steps, CPU seconds and particle-steps/s.
# --to-peak: the top plate at icedem's compression speeds (Table 1: 0.05 m/s until the first
# bond breaks, then 0.0125 m/s; --speeds A L for others) until the load has fallen below half
# its peak after a break (or moved 2 % of the height); prints the peak stress (force over the
# section: the lattice's n x spacing, a packing's box), its displacement, the breaks and the
# CPU seconds of the whole loading.
# JCFpm has no bending or twisting moments and no softening, so it does less per bond than
# icedem's law (Eqs. 1-8).
import argparse
import math
import sys
import time

from yade import utils

cli = argparse.ArgumentParser(prog='yade_jcfpm.py')
cli.add_argument('steps', type=int, nargs='?', default=5000)
cli.add_argument('scale', type=int, nargs='?', default=1)
cli.add_argument('--packing', help='icedem result file (HDF5) with a particle snapshot')
cli.add_argument('--to-peak', action='store_true', help='load to the strength and stop')
cli.add_argument('--speeds', type=float, nargs=2, default=(0.05, 0.0125),
                 metavar=('APPROACH', 'LOADING'), help='plate speeds of --to-peak [m/s]')
args = cli.parse_args(sys.argv[1:])
BOND_FACTOR = 1.01  # bonded below 1.01 (Ra + Rb): icedem's random packing tolerance


def lattice(scale, d=0.020):
    """icedem's Table 1 lattice: centres, radii and the tributary section (n x spacing)."""
    n0, n1, n2 = 5 * scale, 5 * scale, 15 * scale
    centres = []
    for k in range(n2):
        phase = k % 2
        for j in range(n1):
            dx = (0.5 if phase else 0.0) + (0.5 if j % 2 else 0.0)
            for i in range(n0):
                centres.append((d * (i + dx), d * (j * math.sqrt(3) / 2 + phase / (2 * math.sqrt(3))),
                                d * k * math.sqrt(2.0 / 3)))
    return centres, [d / 2] * len(centres), n0 * d * n1 * d * math.sqrt(3) / 2


def packing(path):
    """The spheres of an icedem result file; the section is the box they fill."""
    import h5py
    with h5py.File(path, 'r') as f:
        snaps = sorted(f['snapshots'])
        if not snaps or f['snapshots'][snaps[0]].attrs['step'] != 0:
            sys.exit('%s has no snapshot of step 0: run icedem with output.snapshot_every > 0' % path)
        x = f['snapshots'][snaps[0]]['position_m'][:]
        r = f['particles']['radius_m'][:]
    lo = [min(x[i][a] - r[i] for i in range(len(r))) for a in (0, 1)]
    hi = [max(x[i][a] + r[i] for i in range(len(r))) for a in (0, 1)]
    return [tuple(map(float, c)) for c in x], [float(v) for v in r], (hi[0] - lo[0]) * (hi[1] - lo[1])


centres, radii, section = packing(args.packing) if args.packing else lattice(args.scale)
O.materials.append(JCFpmMat(type=1, young=1e9, poisson=0.5, frictionAngle=math.atan(0.1),
                            density=920, tensileStrength=0.74e6, cohesion=0.37e6, label='ice'))
O.materials.append(FrictMat(young=1e9, poisson=0.5, frictionAngle=math.atan(0.1), density=920,
                            label='plate'))
for c, r in zip(centres, radii):
    O.bodies.append(utils.sphere(c, r, material='ice'))
spheres = len(O.bodies)
# The plates touch the lowest and highest sphere surfaces, as icedem's do.
bottom_z = min(c[2] - r for c, r in zip(centres, radii))
top_z = max(c[2] + r for c, r in zip(centres, radii))
bottom = O.bodies.append(utils.wall(bottom_z, axis=2, material='plate'))
plate = O.bodies.append(utils.wall(top_z, axis=2, material='plate'))
speed = args.speeds[0] if args.to_peak else 0.05
O.bodies[plate].state.vel = (0, 0, -speed)

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(aabbEnlargeFactor=BOND_FACTOR, label='aabb'),
                           Bo1_Wall_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(interactionDetectionFactor=BOND_FACTOR, label='ig'),
         Ig2_Wall_Sphere_ScGeom()],
        [Ip2_JCFpmMat_JCFpmMat_JCFpmPhys(cohesiveTresholdIteration=1),
         Ip2_FrictMat_FrictMat_FrictPhys()],
        [Law2_ScGeom_JCFpmPhys_JointedCohesiveFrictionalPM(label='jcfpm'),
         Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=0.7),
]
O.dt = 0.8 * utils.PWaveTimeStep()
O.step()  # the bonds are made at the first step
aabb.aabbEnlargeFactor = ig.interactionDetectionFactor = -1
bonds = sum(1 for i in O.interactions if i.isReal and getattr(i.phys, 'isCohesive', False))


def breaks():
    return jcfpm.nbTensCracks + jcfpm.nbShearCracks


def to_peak(check_every=10):
    """Steps until the load falls below half its peak after a break; the peak and its data."""
    peak, peak_disp, peak_breaks, first_break = 0.0, 0.0, 0, -1
    travel = 0.02 * (top_z - bottom_z)
    while True:
        O.run(check_every, True)
        disp = top_z - O.bodies[plate].state.pos[2]
        force = O.forces.f(plate)[2]  # the particles push the plate up
        if first_break < 0 and breaks() > 0:
            first_break = O.iter
            O.bodies[plate].state.vel = (0, 0, -args.speeds[1])
        if force > peak:
            peak, peak_disp, peak_breaks = force, disp, breaks()
        if (first_break >= 0 and force < 0.5 * peak) or disp >= travel:
            return peak, peak_disp, peak_breaks, first_break


start = time.process_time()
if args.to_peak:
    peak, disp, peak_breaks, first_break = to_peak()
    cpu = time.process_time() - start
    print("yade: spheres %d bonds %d to_peak steps %d cpu_s %.3f peak_stress_MPa %.4g "
          "deflection_at_peak_mm %.4g breaks_before_peak %d breaks %d first_break_step %d dt_s %.4g" %
          (spheres, bonds, O.iter, cpu, peak / section / 1e6, disp * 1e3, peak_breaks, breaks(),
           first_break, O.dt))
else:
    O.run(args.steps, True)
    cpu = time.process_time() - start
    print("yade: spheres %d bonds %d steps %d cpu_s %.3f particle_steps_per_s %.4g dt_s %.4g" %
          (spheres, bonds, args.steps, cpu, spheres * args.steps / cpu, O.dt))
