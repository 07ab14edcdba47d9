# -*- coding: utf-8 -*-
"""What the YADE scripts of the flow cases (repose.py, heap.py) share: the glass-bead
micro-parameters of cases.md (the paper's Table 1), the stop rule, the CohFrictMat materials
and the engine list with the cohesive-frictional moment law (the law `dem` implements).

Imported by the scripts, which put their own folder on sys.path first (YADE runs them with -x).
"""
import math

from yade.wrapper import (CohFrictMat, ForceResetter, InsertionSortCollider, Bo1_Sphere_Aabb,
                          Bo1_Box_Aabb, InteractionLoop, Ig2_Sphere_Sphere_ScGeom6D,
                          Ig2_Box_Sphere_ScGeom6D, Ip2_CohFrictMat_CohFrictMat_CohFrictPhys,
                          Law2_ScGeom6D_CohFrictPhys_CohesionMoment, NewtonIntegrator, Omega)

E = 2.16e6                                    # contact Young's modulus, Pa
NU = 0.3                                      # ks/kn ratio (YADE semantics)
RHO = 2500.0                                  # kg/m3
MU = 0.5                                      # grain-grain friction coefficient
PHI_WALL = math.radians(22.0)                 # grain-wall friction angle
ETA_ROLL = 0.05                               # rolling (and twisting) friction
BETA = 2.0                                    # rolling (and twisting) stiffness coefficient
DAMPING = 0.4                                 # Cundall local damping
DT_FACTOR = 0.5                               # dt = DT_FACTOR x the P-wave time step

UNB_TOL = 0.01                                # stable below this unbalanced-force ratio
CHECK_EVERY = 200                             # steps between checks of the stop rule


def cohfrict(phi, label):
    """A cohesionless CohFrictMat of the parameters above with friction angle `phi` (rad)."""
    return Omega().materials.append(CohFrictMat(
        young=E, poisson=NU, density=RHO, frictionAngle=phi,
        etaRoll=ETA_ROLL, alphaKr=BETA, etaTwist=ETA_ROLL, alphaKtw=BETA,
        momentRotationLaw=True, normalCohesion=0.0, shearCohesion=0.0,
        isCohesive=False, label=label))


def engines():
    """Spheres and boxes, the cohesive-frictional law with moments, damped Newton under gravity."""
    return [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom6D(), Ig2_Box_Sphere_ScGeom6D()],
            [Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=False, setCohesionOnNewContacts=False)],
            [Law2_ScGeom6D_CohFrictPhys_CohesionMoment(always_use_moment_law=True, useIncrementalForm=True)],
        ),
        NewtonIntegrator(damping=DAMPING, gravity=(0, 0, -9.81)),
    ]
