"""FLIP: the held part turned over at the cell's flip station, expanded into robot-level steps.

The station (a fixed object with `station = "flip"` in the cell model, the thesis
cell's FLIPPER) is a tipping ledge: the hand, turned to point out along the arm's
radius and TIP_DEG above horizontal, stands the part on its rim on the ledge's
tipping line, leaning past its tipping point, and opens; gravity and the ledge
turn the part over onto its other face. The vision system then locates it and
the hand picks it up from the other side. The steps, each a cell motion:

  1. over the ledge, hand down, the part CLEAR_MM above it;
  2. turn the hand out (the part on edge), CLEAR_MM above the ledge;
  3. down until the rim is DROP_MM above the tipping line (free motion: the FS6-120A
     is under the fixture and does not feel the ledge);
  4. open, and wait FALL_S while the part falls over;
  5. back off up and out of the way, hand down over the ledge;
  6. locate the part (the presenter's vision): a part that is not lying on the
     ledge ("fell"), that stands on edge ("standing") or lies on the face it lay
     on before ("not_turned") ends the task MATFAIL with that kind;
  7. regrasp from above, from the other side: the planner's grasp after a flip
     is FLIP · grasp (tal/planner.py), and lift.

The station tips flat round parts (a cylinder shorter than its diameter, a
washer); a tall part stood on its rim does not fall over, and a box's edge
needs the jaws across it: refused before anything moves (`station_refuses`).
"""
from __future__ import annotations

import math

import numpy as np

from runtime import geometry as G
from runtime import plan as P

TIP_DEG = 10.0        # the hand above horizontal: the part leans this far past its rim
CLEAR_MM = 30.0       # the part above the ledge while the hand turns
DROP_MM = 0.5         # the rim above the ledge when the jaws open
FALL_S = 1.0          # time for the part to fall over and settle
FLAT_DEG = 20.0       # a part tilted more than this is not lying on a face


def station(model):
    """The cell model's flip station (object, its tipping face) or None."""
    for o in model.objects.values():
        if getattr(o, "station", "") == "flip":
            face = next((s for s in o.sides.values() if s.kind == "face"), None)
            if face is not None:
                return o, face
    return None


def station_refuses(model, obj_name: str) -> str | None:
    """Why the cell's flip station cannot turn this part over, or None."""
    st = station(model)
    if st is None:
        return "the cell model has no flip station (an object with station = \"flip\")"
    o = model.objects[obj_name]
    if o.shape != "cylinder" or o.length_mm >= o.diameter_mm:
        return (f"the flip station tips flat round parts over (a cylinder shorter than its diameter); "
                f"{obj_name} is a {o.shape} {o.height_mm:g} mm tall")
    return None


def _flange(model, T_G: np.ndarray) -> np.ndarray:
    """The flange pose that puts the gripper frame at T_G."""
    return T_G @ G.inverse(model.tool.matrix())


def station_moves(model, obj_name: str, T_G_now: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """Steps 1-3 and 5 as (why, gripper pose {G} in {B}), the hand's orientation `T_G_now` when the
    flip starts (it points down after the plan's lift): the part is let go after the third."""
    obj = model.objects[obj_name]
    st_obj, face = station(model)
    T_face = model.object_in_base(st_obj.name) @ face.pose.matrix()
    top = T_face[:3, 3]
    radial = top[:2] / np.linalg.norm(top[:2])
    r, half = obj.diameter_mm / 2, obj.length_mm / 2
    g = obj.grasp.matrix()
    T_down = np.asarray(T_G_now, float)
    # 1. over the ledge, hand down (the held part's centre over the tipping line)
    centre_up = top + np.array([0, 0, CLEAR_MM + r + half])
    out = [("flip_over", _grip_at(T_down, centre_up, g))]
    # 2-3. the hand out along the radius, TIP_DEG up; the jaws horizontal, across the radius
    a = np.array([radial[0] * math.cos(math.radians(TIP_DEG)), radial[1] * math.cos(math.radians(TIP_DEG)),
                  math.sin(math.radians(TIP_DEG))])
    y = np.array([-radial[1], radial[0], 0.0])
    R_G = np.column_stack([np.cross(y, a), y, a])
    R_obj = R_G @ g[:3, :3].T
    low = _lowest_mm(obj, R_obj)                       # the rim below the centre
    rim_out = R_obj @ _rim_offset(obj, R_obj)          # from the centre to the lowest rim point
    centre = top - np.array([rim_out[0], rim_out[1], 0.0]) + np.array([0, 0, low])
    for lift, why in ((CLEAR_MM, "flip_turn"), (DROP_MM, "flip_stand")):
        out.append((why, G.transform(tuple(centre + [0, 0, lift]), R_obj) @ g))
    # 5. (after the release) up and out of its way, hand down
    T_obj = G.transform(tuple(centre + [0, 0, DROP_MM + CLEAR_MM]), R_obj)
    out.append(("flip_back_off", T_obj @ g @ G.translate(0, 0, -CLEAR_MM)))
    out.append(("flip_over", _grip_at(T_down, centre_up + [0, 0, CLEAR_MM], g)))
    return out


def regrasp_moves(model, obj_name: str, T_G_now: np.ndarray, seen: np.ndarray) -> list[tuple[str, np.ndarray]]:
    """Step 7 as (why, {G} in {B}): approach, grasp and lift of the part seen at `seen` (its pose in
    {B}), from the other side: {G} = T_obj · FLIP · grasp, the jaws' yaw as the hand's `T_G_now`
    (the part is round: any turn about its axis is the same grasp). The lift takes it above anything
    standing in the cell: the plan's transfer starts from there, and a joint-interpolated sweep from
    the station's low pose cut through LOCPIN1 standing in the block."""
    obj = model.objects[obj_name]
    g2 = G.FLIP @ obj.grasp.matrix()
    R_obj2 = np.asarray(T_G_now, float)[:3, :3] @ g2[:3, :3].T
    T = G.transform(tuple(np.asarray(seen, float)[:3, 3]), R_obj2) @ g2
    up = max(obj.height_mm, model.defaults.approach_mm)
    lift = _safe_lift_mm(model, float(seen[2, 3]) - obj.height_mm / 2)
    return [("flip_approach", T @ G.translate(0, 0, -up)), ("flip_grasp", T),
            ("flip_lift", T @ G.translate(0, 0, -lift))]


def nominal_turned(model, obj_name: str) -> np.ndarray:
    """Where the part lies after a flip as planned (the checks' stand-in for the vision's look):
    turned over, its centre on the ledge's tipping line."""
    st_obj, face = station(model)
    top = (model.object_in_base(st_obj.name) @ face.pose.matrix())[:3, 3]
    return G.translate(*(top + [0.0, 0.0, model.objects[obj_name].length_mm / 2])) @ G.FLIP


def flip_over(ex, prim) -> tuple[str, str] | None:
    """Run the FLIP on the executor's cell; (failure kind, detail) when the flip failed."""
    model, cell = ex.model, ex.cell
    obj = model.objects[prim.obj]
    st_obj, _ = station(model)
    speed, limit = model.defaults.speed_mm_s, ex.limits.force_n
    T_down = np.asarray(_hand_down(ex), float)

    def go(step):
        why, T_G = step
        T = _flange(model, T_G)
        ex._event("move", why=why, target=P.pose_of(T))
        cell.move_flange(T, speed, limit)

    moves = station_moves(model, prim.obj, T_down)
    for step in moves[:3]:                             # 1-3: over, turned out, the rim on the line
        go(step)
    # 4. let go: it falls over
    cell.release()
    ex._held = None
    ex._event("release", obj=prim.obj, why="flip")
    cell.dwell(FALL_S)
    for step in moves[3:]:                             # 5. up and out of its way, hand down
        go(step)
    # 6. look
    seen = np.asarray(cell.locate(prim.obj), float)
    ex._event("locate", obj=prim.obj, pose=[round(float(v), 3) for v in seen[:3, 3]])
    failed = flip_failed(obj, seen, model.object_in_base(st_obj.name), st_obj)
    if failed:
        return failed
    # 7. regrasp from the other side, and lift
    approach, grasp, lift = regrasp_moves(model, prim.obj, T_down, seen)
    go(approach)
    go(grasp)
    if not cell.grasp(prim.obj):
        ex._closed_empty = True
        return "regrasp", f"the gripper closed without {prim.obj} at the flip station"
    ex._held = (prim.obj, len(ex._route), False)
    ex._event("grasp", obj=prim.obj, why="flip")
    cell.reset_bias()
    go(lift)
    return None


def _safe_lift_mm(model, bottom_z: float) -> float:
    """How far to lift a part whose bottom is at bottom_z so that it clears every fixed object's top
    with the tallest movable part standing on it, and the cell's approach distance."""
    tops = [model.object_in_base(o.name)[2, 3] + o.height_mm / 2 for o in model.objects.values()
            if o.location.kind == "fixed" and not getattr(o, "station", "")]
    tallest = max((o.height_mm for o in model.objects.values() if o.location.kind != "fixed"), default=0.0)
    return max(model.defaults.approach_mm, max(tops, default=bottom_z) + tallest + model.defaults.approach_mm - bottom_z)


def _hand_down(ex) -> np.ndarray:
    """The hand's orientation now (it points down after the plan's lift), as a 4x4."""
    return np.asarray(ex.cell.flange(), float) @ ex.model.tool.matrix()


def _grip_at(T_G_now: np.ndarray, centre: np.ndarray, g: np.ndarray) -> np.ndarray:
    """{G} with its present orientation, placed so that the held part's centre is at `centre`."""
    T = np.array(T_G_now, float)
    T[:3, 3] = 0.0
    off = (T @ G.inverse(g))[:3, 3]                  # the part's centre from {G}, in {B} axes
    T[:3, 3] = centre + off
    return T


def _lowest_mm(obj, R_obj: np.ndarray) -> float:
    """How far the part's lowest point is below its centre, turned by R_obj (a cylinder)."""
    az = abs(float(R_obj[2, 2]))
    return obj.diameter_mm / 2 * math.sqrt(max(0.0, 1 - az * az)) + obj.length_mm / 2 * az


def _rim_offset(obj, R_obj: np.ndarray) -> np.ndarray:
    """The lowest rim point of a cylinder from its centre, in the part's frame."""
    down = R_obj.T @ np.array([0.0, 0.0, -1.0])
    radial = np.array([down[0], down[1], 0.0])
    n = float(np.linalg.norm(radial))
    rim = radial / n * obj.diameter_mm / 2 if n > 1e-9 else np.zeros(3)
    rim[2] = math.copysign(obj.length_mm / 2, down[2])
    return rim


def flip_failed(obj, seen: np.ndarray, T_box: np.ndarray, st_obj) -> tuple[str, str] | None:
    """What the vision says about the part on the ledge: None when it lies turned over."""
    p = (G.inverse(T_box) @ np.append(seen[:3, 3], 1.0))[:3]      # the part's centre in the ledge's frame
    sx, sy, sz = st_obj.size_mm
    on_ledge = abs(p[0]) <= sx / 2 and abs(p[1]) <= sy / 2 and sz / 2 - 1.0 < p[2] < sz / 2 + obj.diameter_mm
    if not on_ledge:
        return "fell", (f"{obj.name} is not on the flip station after the flip: seen at "
                        f"({seen[0, 3]:.1f}, {seen[1, 3]:.1f}, {seen[2, 3]:.1f}) mm")
    up = float(seen[2, 2])                 # the part's z against {B} z: +1 lying as it was, -1 turned over
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, abs(up)))))
    if tilt > FLAT_DEG:
        return "standing", f"{obj.name} did not fall over: it stands {90 - tilt:.0f}° off lying flat"
    if up > 0:
        return "not_turned", f"{obj.name} fell back on the face it lay on: not turned over"
    return None
