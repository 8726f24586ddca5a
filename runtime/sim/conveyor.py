"""The moving belt of the cell model's [conveyor] in the simulated cell (thesis §2.2, §6).

    belt = SimBelt(sim)                  # hooks itself to sim.advance
    grant = belt.request("PEG3", wait)   # feed, convey, sense, locate: a runtime.conveyor.Grant

What happens to a requested part:
  1. the feeder puts it on the belt after a seeded exponential interval (mean `feed_interval`),
     once the belt has a free place (`capacity`: parts fed, riding or waiting at the end), at the
     belt's start, scattered across it (`scatter`, `scatter_angle`);
  2. the belt carries it along +x of {C} at `speed`;
  3. mode "track": the presence sensor (`sense_at` before the pick point) triggers the vision
     system, whose GNT comes `locate_time` later with the position, velocity and timestamp of the
     image, each within the cell model's noise (the part's `noise`, `noise_angle`; the belt's
     `velocity_noise`, `time_noise`). The part rides on: nobody grasps it in time, it passes the
     end of the run-out and falls off (`on_miss = "fall_off"`: into the scrap bin, the feeder has
     another) or goes round again (`"recirculate"`: back at the feeder after a lap);
     mode "stop_at_end": the part rides to the end stop, where it lies as before the belt was
     modelled (SimCell.present: nominal pose plus the end stop's scatter), and is located there.

A part on the belt is moved kinematically with it (no slip: its pose is where the belt has taken
it), weightless and without contacts while it rides; a part let go onto the belt (put back after
a failed try, or a removed part put down) rides off the end the same way.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from runtime import geometry as G
from runtime.conveyor import Grant, belt_direction, disc
from runtime.sim import settings as S
from runtime.sim.cell import CONVEYOR, MM, SimError, _quat, frame_from_matrix

ON_BELT_MM = 5.0            # a let-go part this close to its resting height on the belt is riding it
MAX_WAIT_S = 600.0          # a request that would wait longer for the belt is refused


@dataclass
class _Rider:
    t0: float
    T0: np.ndarray            # its pose in {B} (mm) at t0
    leaving: bool = False     # put down to be carried off (not a miss)


class SimBelt:
    def __init__(self, sim, conveyor=None):
        self.sim = sim
        self.c = conveyor if conveyor is not None else sim.cell.conveyor
        if not self.c.given:
            raise SimError("the cell model has no [conveyor]: parts are presented at the end of the belt at once")
        self.T_C = sim.cell.T_C_B.matrix()
        self.T_C_inv = G.inverse(self.T_C)
        self.dir = belt_direction(self.T_C)
        self.v = self.c.speed_mm_s * self.dir
        self.riders: dict[str, _Rider] = {}
        self.waiting: set[str] = set()          # stop_at_end: stopped at the end, not yet grasped
        self.back_at: dict[str, float] = {}     # recirculating: when it is back at the feeder
        self.events: list[dict] = []            # fed, fell_off, recirculated, carried_off (for the trace)
        self.scrapped = 0
        self._ghosts: set[str] = set()          # parts whose contacts the belt switched off
        self._last = 0.0                        # the time of the last service
        sim.after_advance.append(self.service)

    # ------------------------------------------------------------ geometry
    def _x(self, T: np.ndarray) -> float:
        """How far along the belt from the pick point ({C}'s origin plane), mm."""
        return float(np.dot(T[:3, 3] - self.T_C[:3, 3], self.dir))

    def _nominal(self, name: str) -> np.ndarray:
        return self.T_C @ self.sim.cell.objects[name].location.pose.matrix()

    def pick_point(self, name: str) -> np.ndarray:
        return self._nominal(name)[:3, 3]

    def on_belt(self) -> int:
        return len(self.riders) + len(self.waiting)

    # ------------------------------------------------------------ request
    def request(self, name: str, wait, stop_at_end: bool | None = None) -> Grant:
        """Present `name` and return its GNT. `wait(seconds)` lets the cell's time go by (the
        backend's, which keeps the arm where it is). `stop_at_end` overrides the cell model's
        mode (a host that cannot track asks for the part stopped at the end)."""
        steps = self.presenting(name, stop_at_end)
        while True:
            try:
                wait(next(steps))
            except StopIteration as done:
                return done.value

    def presenting(self, name: str, stop_at_end: bool | None = None):
        """The presentation as a generator: it yields the seconds to let go by before it goes on,
        and returns the Grant (the emulated presenter drives it as its world's time passes)."""
        sim = self.sim
        so = sim._object(name)
        if not so.movable or so.obj.location.kind != "presented":
            raise SimError(f"{name} is not presented on the conveyor")
        if so.state == "held":
            raise SimError(f"{name} is in the gripper")
        stop = self.c.mode == "stop_at_end" if stop_at_end is None else stop_at_end
        yield from self._until(lambda: name not in self.riders and name not in self.back_at,
                               f"{name} to come off the belt")
        self.waiting.discard(name)
        yield from self._until(lambda: self.on_belt() < self.c.capacity, "a free place on the belt")
        yield float(sim.rng.exponential(self.c.feed_interval_s)) if self.c.feed_interval_s > 0 else 0.0
        yield from self._until(lambda: self.on_belt() < self.c.capacity, "a free place on the belt")
        self._feed(name)
        if stop:
            return (yield from self._at_end(name))
        return (yield from self._tracked(name))

    def _until(self, ready, what: str):
        t_end = self.sim.time + MAX_WAIT_S
        while not ready():
            if self.sim.time > t_end:
                raise SimError(f"waited {MAX_WAIT_S:g} s for {what}")
            yield 0.05

    def _feed(self, name: str) -> None:
        sim, c = self.sim, self.c
        nominal = self._nominal(name)
        dy = sim.rng.uniform(-c.scatter_mm, c.scatter_mm)
        turn = sim.rng.uniform(-c.scatter_deg, c.scatter_deg)
        # at the belt's start, across it by dy, turned about the belt's normal
        shift = G.translate(*(-c.length_mm * self.dir))
        across = self.T_C[:3, 1] * dy
        T = shift @ G.translate(*across) @ nominal
        R_C = self.T_C[:3, :3]
        T[:3, :3] = R_C @ G.rot_z(turn) @ R_C.T @ T[:3, :3]      # about the belt's normal
        self._ride(name, T)
        self.events.append({"event": "fed", "obj": name, "t": sim.time})

    def _ride(self, name: str, T: np.ndarray, leaving: bool = False) -> None:
        so = self.sim._object(name)
        m = self.sim.model
        self.riders[name] = _Rider(self.sim.time, np.array(T, float), leaving)
        m.body_gravcomp[so.body] = 1.0
        for g in so.geoms:
            m.geom_contype[g] = 0
            m.geom_conaffinity[g] = 0
        self._ghosts.add(name)
        so.state = "placed"
        self.sim._placed_changed()
        self._set(name, T)

    def _set(self, name: str, T: np.ndarray) -> None:
        sim = self.sim
        so = sim._object(name)
        m, d = sim.model, sim.data
        adr = m.jnt_qposadr[m.body_jntadr[so.body]]
        dof = m.body_dofadr[so.body]
        d.qpos[adr:adr + 3] = T[:3, 3] * MM
        d.qpos[adr + 3:adr + 7] = _quat(T[:3, :3])
        d.qvel[dof:dof + 6] = 0.0
        d.qvel[dof:dof + 3] = self.v * MM         # the belt's speed: it moves on between two services

    def _at_end(self, name: str):
        """stop_at_end: ride to the end stop, lie there (SimCell.present), be located."""
        r = self.riders[name]
        to_go = max(0.0, self._x(self._nominal(name)) - self._x(r.T0))
        yield to_go / self.c.speed_mm_s
        self.riders.pop(name, None)
        seen = self.sim.present(name)          # the end stop's scatter, the vision's noise
        self.waiting.add(name)
        t_img = self.sim.time
        yield self.c.locate_time_s
        return Grant(name, seen.matrix(), (0.0, 0.0, 0.0), t_img)

    def _tracked(self, name: str):
        """track: ride to the presence sensor, image, GNT after the vision's latency."""
        sim, c = self.sim, self.c
        r = self.riders[name]
        x_sensor = self._x(self._nominal(name)) - c.sense_at_mm
        yield max(0.0, x_sensor - self._x(r.T0)) / c.speed_mm_s
        if name not in self.riders:
            raise SimError(f"{name} left the belt before the presence sensor")
        t_img = sim.time
        truth = self.pose(name)
        loc = sim.cell.objects[name].location
        seen = truth @ sim._planar_noise(loc.noise_mm, loc.noise_deg)
        v = self.v + self._plane(disc(sim.rng, c.velocity_noise_mm_s))
        stamp = t_img + sim.rng.uniform(-c.time_noise_s, c.time_noise_s)
        yield c.locate_time_s
        return Grant(name, frame_from_matrix(seen).matrix(), (float(v[0]), float(v[1]), float(v[2])), stamp)

    def _plane(self, xy: np.ndarray) -> np.ndarray:
        """A vector of the belt's plane, from its x, y in {C}."""
        return self.T_C[:3, 0] * xy[0] + self.T_C[:3, 1] * xy[1]

    def pose(self, name: str) -> np.ndarray:
        """Where a riding part is now ({B}, mm)."""
        r = self.riders[name]
        T = np.array(r.T0)
        T[:3, 3] += self.v * (self.sim.time - r.t0)
        return T

    # ------------------------------------------------------------ the belt runs
    def service(self) -> None:
        """After every advance: move the riders on, drop those past the end, take on the parts let
        go onto the belt, bring recirculated parts back to the feeder."""
        sim = self.sim
        now = sim.time
        if now < self._last - 1e-9:          # a scene reset (the changeover): the belt starts empty
            self.riders.clear()
            self.waiting.clear()
            self.back_at.clear()
        self._last = now
        end = self.c.run_out_mm
        for name in list(self.riders):
            so = sim._object(name)
            if so.state != "placed":            # grasped, or parked by a scene reset
                del self.riders[name]
                continue
            T = self.pose(name)
            if self._x(T) - self._x(self._nominal(name)) > end:
                self._off_the_end(name)
            else:
                self._set(name, T)
        for name in list(self.waiting):
            if sim._object(name).state != "placed":
                self.waiting.discard(name)
        for name, t in list(self.back_at.items()):
            if now >= t:
                del self.back_at[name]
        for name in list(self._ghosts):
            self._solid_again(name)
        if self.c.mode == "track":
            self._take_on_let_go()

    def _solid_again(self, name: str) -> None:
        """A part grasped off the belt takes part in contacts again once it is lifted clear of it."""
        so = self.sim._object(name)
        if so.state == "parked":
            self._ghosts.discard(name)
        elif so.state == "held":
            up = float(np.dot(self.sim.object_pose(name)[:3, 3] - self._nominal(name)[:3, 3], self.T_C[:3, 2]))
            if up > ON_BELT_MM:
                m = self.sim.model
                for g in so.geoms:
                    m.geom_contype[g] = S.GROUP_HELD         # in the fingers: not in contact with the arm
                    m.geom_conaffinity[g] = S.GROUP_STATIC | S.GROUP_PART
                self._ghosts.discard(name)

    def _off_the_end(self, name: str) -> None:
        r = self.riders.pop(name)
        sim = self.sim
        sim._park(sim._object(name))
        if r.leaving:
            kind = "carried_off"
        elif self.c.on_miss == "recirculate":
            kind = "recirculated"
            self.back_at[name] = sim.time + (self.c.length_mm + self.c.run_out_mm) / self.c.speed_mm_s
        else:
            kind = "fell_off"
            self.scrapped += 1
        self.events.append({"event": kind, "obj": name, "t": sim.time})

    def _take_on_let_go(self) -> None:
        """A presented part lying free on the belt (let go there: put back after a failed try) rides it."""
        sim = self.sim
        for name in sim._part_names:
            so = sim._object(name)
            if name in self.riders or name in self.waiting or so.state != "placed" \
                    or so.obj.location.kind != "presented":
                continue
            T = sim.object_pose(name)
            p = self.T_C_inv @ T[:, 3]
            rest = so.obj.location.pose.xyz_mm[2]                 # its resting height on the belt, in {C}
            if -self.c.length_mm <= p[0] <= self.c.run_out_mm and abs(p[1]) <= CONVEYOR["width_mm"] / 2 \
                    and abs(p[2] - rest) < ON_BELT_MM:
                self._ride(name, T)

    def carry_away(self, name: str) -> bool:
        """A removed part put down on the belt: it rides off the end. False when the belt does not
        move (stop_at_end: the caller takes it away as before)."""
        if self.c.mode != "track":
            return False
        so = self.sim._object(name)
        if so.state == "placed":
            self._ride(name, self.sim.object_pose(name), leaving=True)
        return True
