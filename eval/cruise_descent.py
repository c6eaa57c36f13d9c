"""Constant-speed descents under the vehicle's own cruise controller, gear held.

:class:`CruiseRig` is what every such run sets up: the vehicle in a PyBullet world of its own
(:func:`bullet_world`), reset at the start of the descent, the cruise controller
(:class:`~truckgym.envs.vehicle.driver.SpeedController` of the vehicle's driver) stepped at the
envs' driver rate, and the energy books (:class:`~truckgym.eval.energy_books.EnergyBooks`).
:func:`descend` drives one :class:`DescentCase` with it (``truckgym r13`` and the thirty-minute
validation runs); ``truckgym gsrs-compare`` drives the rig with reads of its own
(:func:`truckgym.eval.gsrs_compare_sim.simulate`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from truckgym.eval.energy_books import EnergyBooks

HOLD_WINDOW_M = 1000.0  # [m] the tail of a descent its held speed is read over (at most L / 6)


def connect() -> int:
    """A new PyBullet DIRECT client with gravity G along -z; its id."""
    import pybullet as pb

    from truckgym.envs.vehicle.params import G

    cid = pb.connect(pb.DIRECT)
    pb.setGravity(0.0, 0.0, -G, physicsClientId=cid)
    return cid


@contextmanager
def bullet_world() -> Iterator[int]:
    """A PyBullet client of its own (:func:`connect`), disconnected on leaving."""
    import pybullet as pb

    cid = connect()
    try:
        yield cid
    finally:
        pb.disconnect(physicsClientId=cid)


class CruiseRig:
    """``config`` on ``ground`` in the PyBullet client ``cid``, reset at ``start`` heading
    ``yaw`` [rad] at ``speed`` [m/s], pitched to the downgrade ``grade`` [-, > 0 downhill], the
    drums at ``brake_temperature`` [C] (None: the brakes' ambient), under its cruise controller.

    ``hz`` [Hz] is the physics rate, ``k_drv`` the physics steps per driver step (the envs'
    driver rate), ``dt`` and ``dt_drv`` [s] their steps; ``books`` the energy books (not yet
    open)."""

    def __init__(
        self,
        cid: int,
        ground,
        config,
        *,
        start,
        yaw: float,
        speed: float,
        grade: float,
        brake_temperature=None,
    ):
        from truckgym.envs.episode import episode_params
        from truckgym.envs.vehicle.driver import SpeedController
        from truckgym.envs.vehicle.params import G
        from truckgym.envs.vehicle.vehicle import Vehicle

        self.vehicle = veh = Vehicle(cid, ground, config=config)
        self.grade = grade
        self.hz = round(1.0 / veh.dt)
        self.k_drv = max(1, round(self.hz / episode_params().driver_rate))
        self.dt, self.dt_drv = veh.dt, self.k_drv * veh.dt
        self.cruise = SpeedController(config.driver)
        veh.reset(start, yaw, speed, pitch=math.atan(grade), brake_temperature=brake_temperature)
        self.books = EnergyBooks(veh, G)

    def controls(
        self, target: float, speed: float, *, steer: float = 0.0, lever_only: bool = False
    ):
        """One driver step's :class:`~truckgym.envs.vehicle.vehicle.Controls` at ``speed``
        towards ``target`` [m/s], gear held: the cruise controller's throttle, service brake
        and endurance lever (endurance brake first, the drums for the rest) or, with
        ``lever_only``, the endurance lever alone (the controller told it has no service
        brake, no throttle)."""
        from truckgym.envs.vehicle.vehicle import Controls

        if lever_only:
            c = self.cruise.control(
                target, speed, self.dt_drv, grade=-self.grade, brake_capacity=1e-6
            )
            return Controls(retarder=c.retarder, steer=steer, hold_gear=True)
        c = self.cruise.control(target, speed, self.dt_drv, grade=-self.grade)
        return Controls(c.throttle, c.brake, c.retarder, steer, hold_gear=True)


@dataclass(frozen=True)
class DescentCase:
    """A descent at a constant target speed under the vehicle's cruise controller, gear held
    (picklable: the vehicle by name or TOML path).

    ``grade`` is the downgrade (> 0); ``road_class`` None drives a
    :class:`~truckgym.envs.vehicle.ground.PlaneGround` straight ahead (no steering), an ISO 8608
    class a straight road of that roughness (100 m level, then the grade; ``seed`` its
    profile) with the path follower. ``lever_only``: no throttle and no service brake, the
    endurance lever alone (R13 Type II-A). The run ends after ``length_m`` [m] along the road,
    after ``duration_s`` [s] if given, or at ``runaway_kmh`` if given. The energy books open
    after the first second."""

    vehicle: str
    payload: float
    grade: float
    speed_kmh: float
    length_m: float
    lever_only: bool = False
    road_class: str | None = None
    seed: int = 0
    duration_s: float | None = None
    runaway_kmh: float | None = None
    hold_window_m: float = HOLD_WINDOW_M


def _ground(case: DescentCase, cfg):
    """The descent's ground, path follower (None on a plane) and start pose."""
    from truckgym.envs.vehicle.driver import PathFollower
    from truckgym.envs.vehicle.ground import PlaneGround

    if case.road_class is None:
        return PlaneGround(float(case.grade)), None, np.zeros(3), 0.0
    from truckgym.envs.roads import Road, straight_grade

    ground = Road.build(
        straight_grade(
            case.length_m + 500.0, float(case.grade), case.road_class, lead_in=100.0, runout=0.0
        ),
        np.random.default_rng(case.seed),
    )
    follower = PathFollower(ground, cfg.driver)
    start, yaw = ground.pose(150.0)
    return ground, follower, start, yaw


def descend(case: DescentCase) -> dict:
    """Drive ``case``; the end state, the drums, the energy books, the speed every second."""
    from truckgym.envs.vehicle.config import VehicleConfig

    cfg = VehicleConfig.coerce(case.vehicle, case.payload)
    grade, v0 = float(case.grade), case.speed_kmh / 3.6  # [-], [m/s]
    t0 = time.perf_counter()
    with bullet_world() as cid:
        ground, follower, start, yaw = _ground(case, cfg)
        rig = CruiseRig(cid, ground, cfg, start=start, yaw=yaw, speed=v0, grade=grade)
        veh, books, hz, dt = rig.vehicle, rig.books, rig.hz, rig.dt
        tandem_x = veh.truck.p.tandem_x  # [m] the path follower's reference, behind the front
        x0 = np.array(start, dtype=float)
        n_max = round((3.0 * case.length_m / v0 + 60.0) * hz)
        if case.duration_s is not None:
            n_max = min(n_max, round(case.duration_s * hz))
        window = min(case.hold_window_m, case.length_m / 6.0)
        levers, tail, speeds, v_max, finite = [], [], [], 0.0, True
        ctl, steer, s = None, 0.0, None
        distance, outcome = 0.0, "end" if case.duration_s is not None else "timeout"
        for i in range(n_max):
            if i % rig.k_drv == 0:
                v = v0 if s is None else s.speed
                if follower is not None and s is not None:
                    d = tandem_x * math.cos(s.pitch)
                    x = float(s.position[0]) + d * math.cos(s.yaw)
                    y = float(s.position[1]) + d * math.sin(s.yaw)
                    steer = follower.steer(x, y, s.yaw, v)
                ctl = rig.controls(v0, v, steer=steer, lever_only=case.lever_only)
                levers.append(ctl.retarder)
            s = veh.step(ctl)
            if i == hz - 1:
                books.open(s)
            elif i >= hz:
                books.add(s)
            if (i + 1) % hz == 0:
                finite = finite and bool(np.all(np.isfinite(s.tires.fz)))
                speeds.append(s.speed)
            if not math.isfinite(s.speed):
                outcome, finite = "numerical", False
                break
            distance += s.speed * dt  # [m] along the road from the start
            v_max = max(v_max, s.speed)
            if distance >= case.length_m - window:
                tail.append(s.speed)
            if case.runaway_kmh is not None and s.speed * 3.6 >= case.runaway_kmh:
                outcome = "runaway"
                break
            if distance >= case.length_m:
                outcome = "end"
                break
        e = books.close()
        temps = veh.brakes.temperature
        by_axle = {
            ax.name: float(max(temps[2 * k], temps[2 * k + 1])) for k, ax in enumerate(cfg.axles)
        }
        return {
            "vehicle": cfg.name,
            "payload": cfg.payload,
            "grade": grade,
            "outcome": outcome,
            "end_speed_kmh": s.speed * 3.6,
            "max_speed_kmh": v_max * 3.6,
            "mean_tail_speed_kmh": float(np.mean(tail)) * 3.6 if tail else math.nan,
            "tail_speed_range_kmh": (min(tail) * 3.6, max(tail) * 3.6) if tail else None,
            "distance_m": distance,
            "time_s": s.time,
            "mean_lever": float(np.mean(levers)),
            "gear": s.gear,
            "drum_by_axle_c": by_axle,
            "drum_max_c": float(np.max(temps)),
            "brake_failed": bool(s.brake_failed),
            "energy": e,
            "speeds": speeds,
            "finite": finite,
            "lateral_m": float(s.position[1] - x0[1]),
            "wall_time_s": time.perf_counter() - t0,
        }


__all__ = ["HOLD_WINDOW_M", "CruiseRig", "DescentCase", "bullet_world", "connect", "descend"]
