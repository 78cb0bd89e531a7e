# Peer check of `mesogran biaxial` with YADE (Debian package yade 2023.02a), same grains and
# parameters: drained biaxial test of a prepared quasi-2D sample (spheres, z translation and
# x/y rotations blocked), lateral walls servo-controlled at sigma_0, top wall at a constant
# true axial strain rate, frictionless walls, Cundall damping 0.05 (thesis §4.1.2).
#
#   yade -j1 -n -x tools/peer/yade_biaxial.py RUN/sample.csv yade.csv [final_strain] [rate] [period]
#
# period: steps between calls of the Python wall control (default 1, as mesogran's servo; 10
# measures YADE's own speed with less Python overhead).
#
# RUN/sample.csv is written by mesogran after the preparation (grains and wall positions).
# Writes yade.csv (axial_strain,lateral_strain,volumetric_strain,sxx,syy,p,q,kinetic_energy)
# and prints the q/p peak, q/p at 10 % axial strain and the run time.
import math
import sys
import time

from yade import *
from yade import utils

sample, out = sys.argv[1], sys.argv[2]
final_strain = float(sys.argv[3]) if len(sys.argv) > 3 else 0.1
rate = float(sys.argv[4]) if len(sys.argv) > 4 else 0.1
period = int(sys.argv[5]) if len(sys.argv) > 5 else 1
sigma0, E, alpha, phi, rho, damping = 1e5, 356e6, 0.42, 35.0, 24000.0, 0.05

walls_at, grains, thickness = {}, [], None
for line in open(sample):
    if line.startswith('# wall'):
        _, _, name, pos = line.split()
        walls_at[name] = float(pos)
    elif line.startswith('# prepared'):
        thickness = float(line.split('thickness')[1].split()[0])
    elif line[0].isdigit() or line[0] == '-':
        grains.append([float(v) for v in line.split(',')])

grain_mat = O.materials.append(FrictMat(young=E, poisson=alpha, frictionAngle=math.radians(phi),
                                        density=rho))
wall_mat = O.materials.append(FrictMat(young=E, poisson=alpha, frictionAngle=0, density=0))
for x, y, r in grains:
    b = utils.sphere((x, y, 0), r, material=grain_mat)
    b.state.blockedDOFs = 'zXY'  # quasi-2D: centres in the plane, spin about z only
    O.bodies.append(b)
wall = {}
for name, axis, sense in [('left', 0, 1), ('right', 0, -1), ('bottom', 1, 1), ('top', 1, -1)]:
    p = [0, 0, 0]
    p[axis] = walls_at[name]
    wall[name] = O.bodies.append(utils.wall(p, axis=axis, sense=sense, material=wall_mat))

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Wall_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack()]),
    NewtonIntegrator(damping=damping, gravity=(0, 0, 0)),
    PyRunner(command='control()', iterPeriod=period),
]
O.dt = 0.5 * utils.PWaveTimeStep()

def pos(name):
    return O.bodies[wall[name]].state.pos

H0 = pos('top')[1] - pos('bottom')[1]
W0 = pos('right')[0] - pos('left')[0]
rows = []

def control():
    H = pos('top')[1] - pos('bottom')[1]
    W = pos('right')[0] - pos('left')[0]
    fx = 0.5 * (abs(O.forces.f(wall['left'])[0]) + abs(O.forces.f(wall['right'])[0]))
    fy = 0.5 * (abs(O.forces.f(wall['bottom'])[1]) + abs(O.forces.f(wall['top'])[1]))
    sxx, syy = fx / (H * thickness), fy / (W * thickness)
    # Lateral servo: close a fraction of the force gap per step with the wall stiffness
    # estimated from its contacts (kn = E r per contact in YADE's wall geometry).
    for name, s in (('left', 1), ('right', -1)):
        k = sum(i.phys.kn for i in O.interactions.withBody(wall[name]) if i.isReal)
        f = abs(O.forces.f(wall[name])[0])
        v = 0.3 * (f - sigma0 * H * thickness) / max(k, 1e-30) / (O.dt * period) if k > 0 else -0.01 * s
        v = max(-0.2, min(0.2, v))
        O.bodies[wall[name]].state.vel = (-s * v, 0, 0)
    O.bodies[wall['top']].state.vel = (0, -rate * H, 0)
    ea, el = math.log(H0 / H), math.log(W0 / W)
    if O.iter % 200 < period:
        p, q = 0.5 * (sxx + syy), abs(syy - sxx)
        ek = sum(0.5 * b.state.mass * b.state.vel.squaredNorm() for b in O.bodies
                 if isinstance(b.shape, Sphere))
        rows.append((ea, el, ea + el, sxx, syy, p, q, ek))
    if ea >= final_strain:
        O.pause()

t0 = time.time()
O.run()
O.wait()
seconds = time.time() - t0
with open(out, 'w') as f:
    f.write('axial_strain,lateral_strain,volumetric_strain,sxx,syy,p,q,kinetic_energy\n')
    for r in rows:
        f.write(','.join('%.10g' % v for v in r) + '\n')
ratio = [(r[0], r[6] / r[5]) for r in rows if r[5] > 0]
# Peak over a 1 % strain window, as mesogran's summary.json.
peak, at = 0, 0
for e, _ in ratio:
    w = [q for ee, q in ratio if abs(ee - e) <= 0.005]
    if sum(w) / len(w) > peak:
        peak, at = sum(w) / len(w), e
at10 = next((q for e, q in ratio if e >= 0.1), float('nan'))  # first row at or past 10 %
print('YADE %s: %d grains, %d steps, dt %.3g s, %.1f s; q/p peak %.3f at %.4f, at 10%% %.3f'
      % (Version if 'Version' in dir() else '2023.02a', len(grains), O.iter, O.dt, seconds, peak,
         at, at10))
