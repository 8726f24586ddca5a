"""Collision shapes of the SIR-1's links and its gripper, and the fingers' opening.

The same palm and fingers are every arm's gripper: a robot built from its own data
(sim_arm.BodySimArm, the UR5e) gets them on the body the grasp hangs from (its flange
sensor's tool side, so the sensor feels what they touch), massless there: the gripper's
mass stays on the flange where that arm has always carried it.

Until these existed the arm was visual only, so a plan that drove the forearm
through the fixture, or the fingers into a neighbouring peg, ran
"successfully". The shapes are the arm's drawing (arm.py's visuals), made solid:

  * the upper arm (a2 = 250 mm) and the forearm (a3 = 204 mm) are capsules of
    25 mm radius along their D-H x axes, the wrist housing a 30 mm sphere at
    the wrist point (the base, out of every reach, stays visual);
  * the palm is a 60 x 30 x 20 mm box at the wrist point, along the approach;
  * two fingers, 8 mm thick, 10 mm wide, reach from the palm to the grip
    frame {G} (the cell model's `tool`): their tips end at {G}, the point the
    grasp model closes on, so a part is held between their tips.

The fingers close along the gripper's y axis (runtime/jaws.py: the cell model's
grasp frame turns the hand so that they straddle the part). Open, their inner
faces stand OPEN_MARGIN_MM beyond the widest part of the cell on each side, the
grasp model's capture (cell.py: GRASP_CAPTURE_MM); closed, they rest on the
part's two sides at its nominal width across the jaws. The held part does not collide with the fingers or the links
(the grasp weld holds it: contact bits in settings.py); every other contact
of an arm shape is an unplanned one, a collision.

Contact bits (settings.py): arm shapes are GROUP_ARM and meet the static
geometry and placed parts; a held part is GROUP_HELD, which the arm does not
meet.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from runtime import jaws
from runtime.jaws import jaw_width_mm
from runtime.sim import settings as S

LINK_RADIUS_M = 0.025         # arm.py's visual capsules
SHOULDER_RADIUS_M = 0.03
PALM_HALF_M = (0.03, 0.015, jaws.PALM_MM / 2000.0)
FINGER_THICK_HALF_M = jaws.FINGER_THICK_MM / 2000.0
FINGER_WIDE_HALF_M = jaws.FINGER_WIDE_MM / 2000.0
PALM_BOTTOM_M = jaws.PALM_MM / 1000.0     # the fingers start at the palm's face
OPEN_MARGIN_MM = 3.0          # cell.py's GRASP_CAPTURE_MM: what the open jaws can still capture
FINGER_NAMES = ("finger_a", "finger_b")


def arm_kw() -> dict:
    """Contact bits and parameters of every arm shape."""
    return dict(contype=S.GROUP_ARM, conaffinity=S.GROUP_STATIC | S.GROUP_PART, group=0,
                **S.contact_kw(0.5))


def add_fingers(wrist, tz_m: float, mass_kg: float) -> None:
    """The palm and the two fingers on the wrist body (tips at the grip frame, `tz_m` out)."""
    wrist.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PALM_HALF_M),
                   pos=[0, 0, PALM_HALF_M[2]], mass=mass_kg * 0.6, rgba=[0.2, 0.2, 0.25, 1], **arm_kw())
    half_len = (tz_m - PALM_BOTTOM_M) / 2
    for k, name in enumerate(FINGER_NAMES):
        side = -1 if k == 0 else 1
        # A body of its own, moved as a whole to open and close: MuJoCo's collision culling
        # keeps each body's bounding boxes from compile time, so a geom must not move in its body.
        finger = wrist.add_body(name=name, pos=[0, side * 0.02, PALM_BOTTOM_M + half_len])
        finger.gravcomp = 1.0
        finger.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX,
                        size=[FINGER_WIDE_HALF_M, FINGER_THICK_HALF_M, half_len], mass=mass_kg * 0.2,
                        rgba=[0.25, 0.25, 0.3, 1], **arm_kw())


@dataclass
class Gripper:
    """The compiled fingers: set their opening, and list what the arm touches."""
    model: mujoco.MjModel
    fingers: np.ndarray          # the two finger geom ids
    bodies: np.ndarray           # and their bodies
    arm_geoms: np.ndarray        # bool per geom: an arm shape
    open_half_mm: float          # inner face from the grip axis, open
    width_mm: float = 0.0        # what it closes on (0: open)

    @classmethod
    def of(cls, model: mujoco.MjModel, cell) -> "Gripper":
        fingers = np.array([model.geom(n).id for n in FINGER_NAMES], dtype=int)
        arm = np.array([model.geom_contype[g] == S.GROUP_ARM for g in range(model.ngeom)], bool)
        widest = max((jaw_width_mm(o) for o in cell.objects.values() if o.location.kind != "fixed"),
                     default=20.0)
        g = cls(model, fingers, model.geom_bodyid[fingers].copy(), arm, widest / 2 + OPEN_MARGIN_MM)
        g.open()
        return g

    def _set(self, half_mm: float) -> None:
        """Inner faces `half_mm` either side of the grip axis, along gripper y."""
        for k, body in enumerate(self.bodies):
            side = -1.0 if k == 0 else 1.0
            self.model.body_pos[body][1] = side * (half_mm * 1e-3 + FINGER_THICK_HALF_M)

    def open(self) -> None:
        self.width_mm = 0.0
        self._set(self.open_half_mm)

    def close_on(self, obj) -> None:
        """The fingers on the part's two sides at its nominal width across the jaws."""
        self.width_mm = jaw_width_mm(obj)
        self._set(self.width_mm / 2)

    def contacts(self, data: mujoco.MjData) -> list[tuple[int, int]]:
        """(arm geom, other geom) of every contact an arm shape has now."""
        n = data.ncon
        if not n:
            return []
        g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
        hit = self.arm_geoms[g1] | self.arm_geoms[g2]
        out = []
        for a, b in zip(g1[hit], g2[hit]):
            out.append((int(a), int(b)) if self.arm_geoms[a] else (int(b), int(a)))
        return out
