"""Both emulated devices of the cell, over ptys or loopback TCP, around one world.

    with EmulatedCell(transport="pty", byte_timing=False) as cell:
        with Sir1Driver(cell.arm_url) as arm, AstekDriver(cell.sensor_url) as fs:
            ...

The URLs are what `serial.serial_for_url` takes. A "disconnect" fault
replaces a pty with a new one (a new URL, reported through on_url_change and
kept in link_dir/sir1 and link_dir/fs6 when a link_dir is given); over TCP
the port stays the same and the next connection is served.

A world with a conveyor (World.present, e.g. the MuJoCo world) gets a third
line, the object presentation system of §6 (presenter_url, link_dir/present).
"""
from __future__ import annotations

import os
import threading
from typing import Callable, Iterable

from runtime.devices.astek_protocol import BAUD_RATE_CODE

from .astek_emulator import AstekEmulator
from .faults import FaultPlan, FaultSpec
from .links import Link, PtyLink, TcpLink
from .presenter_emulator import PresenterEmulator
from .sir1_emulator import Sir1Emulator
from .world import KinematicWorld, SharedWorld, World

TRANSPORTS = ("pty", "tcp")
LINK_NAMES = {"arm": "sir1", "sensor": "fs6", "presenter": "present"}
PRESENTER_BAUD = 9600


class EmulatedCell:
    def __init__(self, *, transport: str = "pty", world: World | None = None, arm_baud: int = 9600,
                 sensor_baud: int = 9600, byte_timing: bool = True,
                 faults: FaultPlan | Iterable[FaultSpec | str] = (), arm_port: int = 0,
                 sensor_port: int = 0, noise_counts: float = 0.0, seed: int = 0,
                 link_dir: str | None = None, tick_s: float | None = None, check_client_baud: bool = True,
                 on_url_change: Callable[[str, str], None] | None = None, arm_options: dict | None = None,
                 presenter: bool | None = None, presenter_port: int = 0):
        """tick_s None: as the world asks (World.tick_s); presenter None: when the
        world has a conveyor (overrides World.present)."""
        if transport not in TRANSPORTS:
            raise ValueError(f"transport must be one of {TRANSPORTS}: {transport!r}")
        for baud in (arm_baud, sensor_baud):
            if baud not in BAUD_RATE_CODE:
                raise ValueError(f"baud {baud} is not one of {sorted(BAUD_RATE_CODE)}")
        self.transport = transport
        self.faults = faults if isinstance(faults, FaultPlan) else FaultPlan(faults)
        world = world if world is not None else KinematicWorld()
        self.world = SharedWorld(world)
        self.on_url_change = on_url_change
        self.tick_s = float(world.tick_s if tick_s is None else tick_s)
        if presenter is None:
            presenter = type(world).present is not World.present
        lines = [("arm", arm_baud, arm_port), ("sensor", sensor_baud, sensor_port)]
        if presenter:
            lines.append(("presenter", PRESENTER_BAUD, presenter_port))
        links: dict[str, Link] = {}
        try:
            for name, baud, port in lines:
                if transport == "pty":
                    path = os.path.join(link_dir, LINK_NAMES[name]) if link_dir else None
                    links[name] = PtyLink(baud, byte_timing, check_client_baud=check_client_baud,
                                          link_path=path)
                else:
                    links[name] = TcpLink(baud, byte_timing, port=port)
                links[name].on_url_change = (lambda url, n=name: self._url_changed(n, url))
        except OSError:
            for link in links.values():
                link.close()
            raise
        self.arm = Sir1Emulator(links["arm"], self.world, self.faults, **(arm_options or {}))
        self.sensor = AstekEmulator(links["sensor"], self.world, self.faults,
                                    noise_counts=noise_counts, seed=seed)
        self.presenter = (PresenterEmulator(links["presenter"], self.world, self.faults)
                          if "presenter" in links else None)
        self._ticker: threading.Thread | None = None
        self._stop = threading.Event()
        self._started = False

    def _url_changed(self, name: str, url: str) -> None:
        if self.on_url_change is not None:
            self.on_url_change(name, url)

    @property
    def arm_url(self) -> str:
        return self.arm.link.url

    @property
    def sensor_url(self) -> str:
        return self.sensor.link.url

    @property
    def presenter_url(self) -> str | None:
        return self.presenter.link.url if self.presenter is not None else None

    @property
    def devices(self) -> dict:
        out = {"arm": self.arm, "sensor": self.sensor}
        if self.presenter is not None:
            out["presenter"] = self.presenter
        return out

    def errors(self) -> list[BaseException]:
        return [e for d in self.devices.values() for e in d.errors]

    def start(self) -> "EmulatedCell":
        if not self._started:
            self._started = True
            for dev in self.devices.values():
                dev.start()
            if self.tick_s > 0:   # a physics world keeps running when nobody asks
                self._ticker = threading.Thread(target=self._tick, name="emulator-world", daemon=True)
                self._ticker.start()
        return self

    def _tick(self) -> None:
        while not self._stop.wait(self.tick_s):
            self.world.tick()

    def close(self) -> None:
        self._stop.set()
        devices = list(self.devices.values())
        for dev in devices:              # all at once, then wait for all
            dev.request_stop()
        for dev in devices:
            dev.stop()
        if self._ticker is not None:
            self._ticker.join(5.0)
            self._ticker = None
        for dev in devices:
            dev.link.close()
        self.world.close()

    def __enter__(self) -> "EmulatedCell":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()
