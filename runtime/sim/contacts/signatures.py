"""Each contact model's measured signature against its formula, for the thesis cell's parts.

    python -m runtime.sim.contacts.signatures [CELL.toml]

Standalone scenes (one model each), the example programs' thresholds.
"""
from __future__ import annotations

import sys
import time

import mujoco
import numpy as np

from runtime.cellmodel import load_cell
from runtime.sim.contacts import bayonet as B, press as P, snap as N, thread as T
from runtime.sim.contacts.scene import standalone_spec, warnings


def _scene(add):
    spec = standalone_spec()
    handle = add(spec, spec.worldbody.add_body(name="mouth"))
    m = spec.compile()
    return m, mujoco.MjData(m), handle.bind(m)


def _timed(run, m, d, h):
    t0 = time.perf_counter()
    rec = run(m, d, h)
    wall = time.perf_counter() - t0
    return rec, f"{d.time / wall:.1f}× real time, warnings {warnings(d) or 'none'}"


def screw(cell) -> list[str]:
    o, s = cell.objects, cell.sides
    ts = T.thread_from_cell(o["BOLT"], s["BOLT_SIDE1"], s["BLOCKS_SIDE6"], slip_torque_nm=2.0)
    m, d, th = _scene(lambda spec, b: T.ScrewThread.add(spec, b, ts))
    push = 5.0
    rec, speed = _timed(lambda m, d, h: T.run_down(m, d, h, 0.8, ts.seat_mm, push_n=push, speed_dps=720.0), m, d, th)
    a, z, t, c = (np.array(v) for v in (rec.angle_deg, rec.advance_mm, rec.torque_nm, rec.clamp_n))
    run = (a > 360) & (z < ts.seat_mm - 1)
    lead = np.polyfit(a[run] / 360, z[run], 1)[0]
    rundown = push * (0.58 * ts.mu_thread * ts.d2_mm - 0.16 * ts.pitch_mm) * 1e-3 + ts.prevailing_nm
    loaded = c > 50
    k = np.polyfit(a[loaded], c[loaded], 1)[0]
    return [f"SCREW  BOLT in BLOCKS_SIDE6 ({rec.outcome}, {speed})",
            f"  advance per turn {lead:.3f} mm (pitch {ts.pitch_mm} mm)",
            f"  run-down torque {np.median(t[run]) * 1e3:.2f} mN·m (ISO 16047 with the {push:g} N push: {rundown * 1e3:.2f})",
            f"  at the stop: {t[-1]:.3f} N·m with {c[-1]:.0f} N clamp (ISO 16047 for that clamp: {ts.torque_nm(c[-1]):.3f})",
            f"  clamp per degree past seating {k:.2f} N/° (k·P/360: {ts.joint_stiffness_n_mm * ts.pitch_mm / 360:.2f})",
            f"  head seated at {z[-1]:.3f} mm (thread {ts.thread_length_mm:g} mm, hole {ts.hole_depth_mm:g} mm)"]


def force_fit(cell) -> list[str]:
    o, s = cell.objects, cell.sides
    ps = P.press_from_cell(o["DOWEL1"], s["DOWEL1_SIDE1"], s["BLOCKS_SIDE8"])
    m, d, fit = _scene(lambda spec, b: P.PressFit.add(spec, b, ps))
    rec, speed = _timed(lambda m, d, h: P.press(m, d, h, 35.0, ps.shoulder_mm), m, d, fit)
    z, f = np.array(rec.depth_mm), np.array(rec.force_n)
    run = (z > ps.chamfer_mm + 1) & (z < ps.shoulder_mm - 1)
    slope = np.polyfit(z[run], f[run], 1)[0]
    return [f"FORCE_FIT  DOWEL1 in BLOCKS_SIDE8 ({rec.outcome}, {speed})",
            f"  Lamé pressure {ps.pressure_mpa:.2f} MPa; force per mm engaged {slope:.2f} N/mm (μ·p·π·d: {ps.slope_n_mm:.2f})",
            f"  before the shoulder {f[z < ps.shoulder_mm - 0.05].max():.1f} N (μ·p·π·d·L: {ps.force_n(ps.shoulder_mm):.1f});"
            f" then {f[-1]:.1f} N at {z[-1]:.3f} mm (seated)"]


def peg_retain(cell) -> list[str]:
    o, s = cell.objects, cell.sides
    ss = N.snap_from_cell(o["CLIP1"], s["CLIP1_SIDE1"], s["PEG1_SIDE2"])
    m, d, sn = _scene(lambda spec, b: N.Snap.add(spec, b, ss))
    rec, speed = _timed(lambda m, d, h: N.snap_on(m, d, h, 40.0), m, d, sn)
    z, f = np.array(rec.depth_mm), np.array(rec.force_n)
    k = int(np.argmax(np.where(z < -0.05, f, -np.inf)))
    land = (z > z[k] + 0.3) & (z < -0.3)
    return [f"PEG_RETAIN  CLIP1 on PEG1_SIDE2 ({rec.outcome}, {speed})",
            f"  peak {f[k]:.1f} N (Bayer's W = n·P·(μ + tan α)/(1 − μ·tan α): {ss.mating_force_n:.1f});"
            f" on the land {np.median(f[land]):.2f} N (n·μ·P: {ss.hooks * ss.mu * ss.deflection_force_n:.2f})",
            f"  the drop below half the peak {rec.snap_at_mm - z[k]:.2f} mm after it; strain {ss.strain * 100:.1f} %"
            f" (permissible {ss.permissible_strain * 100:.0f} %); retained under the 10 N pull: {rec.outcome == 'ok'}"]


def push_twist(cell) -> list[str]:
    o, s = cell.objects, cell.sides
    bs = B.bayonet_from_cell(o["CAP1"], s["CAP1_SIDE1"], s["BLOCKS_SIDE10"])
    m, d, bay = _scene(lambda spec, b: B.Bayonet.add(spec, b, bs))
    rec, speed = _timed(lambda m, d, h: B.push_twist(m, d, h, 10.0, bs.twist_deg, 0.5), m, d, bay)
    z, _, f, _ = B.depth_series(rec, "push")
    on = (z > bs.spring_start_mm + 0.3) & (z < bs.slot_depth_mm - 0.3)
    rate = np.polyfit(z[on], f[on], 1)[0]
    _, a, _, t = B.depth_series(rec, "twist")
    stop = next((x for x, y in zip(a, t) if y > 0.2), float("nan"))
    zc, _, _, _ = B.depth_series(rec, "check")
    return [f"PUSH_TWIST  CAP1 in BLOCKS_SIDE10 ({rec.outcome}, {speed})",
            f"  spring {rate:.2f} N/mm ({bs.spring_rate_n_mm:g}); push at the slot depth {f[-1]:.1f} N (spring alone"
            f" {bs.spring_force_at_depth_n:.1f} N, then the floor)",
            f"  twist friction {np.median(t[(a > 3) & (a < bs.twist_deg - 3)]) * 1e3:.1f} mN·m; the stop at {stop:.1f}°"
            f" (geometry {bs.stop_deg:.1f}°); locked {zc[-1]:.2f} mm deep"
            f" (slot − clearance − detent: {bs.slot_depth_mm - bs.leg_clearance_mm - bs.detent_mm:.2f})"]


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    cell = load_cell(argv[0] if argv else "programs/cells/thesis.toml")
    for part in (screw, force_fit, peg_retain, push_twist):
        print("\n".join(part(cell)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
