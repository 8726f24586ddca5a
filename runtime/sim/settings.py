"""Physics settings of the simulated cell, in one place.

The numbers were measured on this cell (see tests/test_sim_physics.py and the
`python -m runtime.sim.bench` figures); the reasons:

* A C = 0.001 fit leaves 16.5 µm of radial clearance (D = 25.460, d = 25.427).
  MuJoCo's default contacts (solref 0.02, solimp 0.9 0.95 0.001) sink tens of
  µm, more than the clearance, so the fit would not really be simulated. A
  stiff, nearly hard contact (time constant 4 timesteps, impedance 0.95..0.99
  reached within 0.1 mm) keeps sliding penetration at a few µm.
* Elliptic friction cones: pyramidal cones make the friction anisotropic,
  which matters for a round peg sliding in a round hole.
* implicitfast integration keeps the stiff servo damping stable.
"""
from __future__ import annotations

TIMESTEP_S = 0.0005
SOLREF = (0.002, 1.0)                       # contact time constant (s), damping ratio
SOLIMP = (0.95, 0.995, 5e-6, 0.5, 1.0)      # d rises 0.95 -> 0.995 over the first 5 µm
# Welds (the grasp) and joint limits (the backlash stops) are as stiff as contacts.
EQ_SOLREF = (0.002, 1.0)
EQ_SOLIMP = (0.95, 0.99, 0.0001, 0.5, 2.0)
# GJK/EPA tolerance (m): a µm-scale fit needs a collider error well below 1 µm.
CCD_TOLERANCE_M = 1e-9
CCD_ITERATIONS = 50
# Torsional and rolling friction (relative to the Coulomb μ of the cell model).
TORSION_RATIO = 0.01
ROLLING_RATIO = 0.0001

# Hole walls: facets per ring. The ring turns with the part probing it (see
# hole.py), so the worst gap error is clearance · (1/cos(π/N) − 1):
# 0.3 µm at N = 16 for the 16.5 µm clearance of C = 0.001.
HOLE_FACETS = 16

# Collision groups (contype/conaffinity bits).
GROUP_STATIC = 1   # fixture, block, holes, conveyor, floor
GROUP_PART = 2     # movable parts: collide with everything
