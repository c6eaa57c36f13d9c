"""Constant-speed runs with a record of every physics step (the paper's sections 2, 5.1 and 6).

The environments report episode metrics per control step; the seed paper's safety indexes are
r.m.s. values per wheel of the tire forces, and its model check needs the axle heads' velocity
signals. :func:`drive` therefore drives :class:`~truckgym.envs.vehicle.vehicle.Vehicle` directly,
with the environments' own driver set-up (``TruckEnv``): the pure-pursuit
:class:`~truckgym.envs.vehicle.driver.PathFollower` from the tandem centre behind the steering
rate limiter, and the :class:`~truckgym.envs.vehicle.driver.SpeedController` cruise control with
the grade feed-forward at the front axle, both at the episode's driver rate
(``assets/envs/episode.toml``, 30 Hz), the truck placed at ``start_station`` rolling at the
target speed and coasted through the placement transient (``settle_time``, 0.2 s) before the
record starts. The run ends at ``stop_station`` (front axle) or on the envs' termination
criteria (:func:`~truckgym.envs.episode.termination_reason`).

The truck is ``DriveCase.vehicle`` (a preset name or a vehicle TOML,
:class:`~truckgym.envs.vehicle.config.VehicleConfig`; default the seed paper's kind,
``PAPER_VEHICLE``) at ``DriveCase.payload`` (fraction of the rated payload), with the cruise
controller's design capacities of that vehicle (``config.driver``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from truckgym.envs.vehicle.config import PAPER_VEHICLE, VehicleConfig
from truckgym.eval.sweep import SPEED_RANGE, roughness, tire_model

#: wheel names of the paper (L/R, 1 front, 2 middle, 3 rear) in the order of ``urdf.WHEELS``
PAPER_WHEELS = ("L1", "R1", "L2", "R2", "L3", "R3")


@dataclass(frozen=True)
class RoadCase:
    """A road of the presets (picklable; the worker builds it): ``kind`` ``"paper"``
    (:func:`~truckgym.envs.roads.presets.paper_road`) or ``"straight"``
    (:func:`~truckgym.envs.roads.presets.straight_grade`)."""

    kind: str = "paper"
    slope_pct: float = 0.0  # [%] descent (paper: the downhill section; straight: the grade)
    roughness_class: str | None = "B"
    adhesion: str | float = "dry_asphalt"
    length: float = 1000.0  # [m] straight road length (paper: ignored)
    downhill_length: float | None = None  # [m] paper road: None = the preset's 2000 m

    def __post_init__(self) -> None:
        if self.kind not in ("paper", "straight"):
            raise ValueError(f"RoadCase.kind must be 'paper' or 'straight', got {self.kind!r}")
        if not (math.isfinite(self.slope_pct) and 0.0 <= self.slope_pct <= 12.0):
            raise ValueError(f"RoadCase.slope_pct must be in [0, 12] %, got {self.slope_pct!r}")
        object.__setattr__(self, "roughness_class",
                           roughness("RoadCase.roughness_class", self.roughness_class))  # fmt: skip
        if not (math.isfinite(self.length) and self.length > 0.0):
            raise ValueError(f"RoadCase.length must be > 0 m, got {self.length!r}")

    def spec(self):
        from truckgym.envs.roads import paper_road, straight_grade

        if self.kind == "paper":
            return paper_road(slope=self.slope_pct / 100.0, road_class=self.roughness_class,
                              adhesion=self.adhesion,
                              downhill_length=self.downhill_length)  # fmt: skip
        return straight_grade(self.length, self.slope_pct / 100.0, self.roughness_class,
                              adhesion=self.adhesion)  # fmt: skip


@dataclass(frozen=True)
class DriveCase:
    """One constant-speed run (units in the comments)."""

    road: RoadCase
    speed_kmh: float  # [km/h] target and initial speed
    road_seed: int = 0
    start_station: float = 20.0  # [m] front axle at the start
    stop_station: float | None = None  # [m] front axle; None = the envs' end of the road
    tire_model: str = "lugre"
    physics_hz: float | None = None  # [Hz] None = DEFAULT_PHYSICS_HZ
    hubs: bool = False  # record hub velocities and wheel inclinations (one extra query/step)
    tag: dict = field(default_factory=dict, compare=False)  # carried to the result
    vehicle: str = PAPER_VEHICLE  # preset name or vehicle TOML path
    payload: float = 1.0  # [-] fraction of the rated payload, [0, 1.5]

    def __post_init__(self) -> None:
        # validated here (the error names the field); built again in the worker from the name
        object.__setattr__(self, "payload", vehicle_config(self.vehicle, self.payload).payload)
        lo, hi = SPEED_RANGE
        if not (math.isfinite(self.speed_kmh) and lo <= self.speed_kmh <= hi):
            raise ValueError(f"speed_kmh must be in [{lo:g}, {hi:g}] km/h, got {self.speed_kmh!r}")
        tire_model("tire_model", self.tire_model)
        if self.stop_station is not None and not self.stop_station > self.start_station:
            raise ValueError(f"stop_station must be beyond start_station = {self.start_station:g}"
                             f" m, got {self.stop_station!r}")  # fmt: skip

    @property
    def vehicle_config(self) -> VehicleConfig:
        return vehicle_config(self.vehicle, self.payload)


def vehicle_config(vehicle, payload: float = 1.0) -> VehicleConfig:
    """``vehicle`` (a preset name or a vehicle TOML path) at ``payload``; ``ValueError`` naming
    ``vehicle`` or ``payload``."""
    try:
        return VehicleConfig.coerce(vehicle, payload)
    except ValueError as exc:
        text = str(exc)
        if text.startswith(("vehicle", "payload")):
            raise
        # a vehicle TOML that does not build: its errors name the file, not the argument
        raise ValueError(f"vehicle {vehicle!r}: {text}") from exc


def vehicle_text(config: VehicleConfig) -> str:
    """A vehicle for a report: name, gross mass, payload fraction, endurance brake."""
    return (f"`{config.name}` ({config.gross_mass / 1000:.1f} t at payload {config.payload:g}, "
            f"{config.endurance_brake_kind} endurance brake)")  # fmt: skip


@dataclass
class DriveRecord:
    """Per-physics-step record of a run (arrays along time; wheels in ``PAPER_WHEELS`` order)."""

    case: DriveCase
    fs: float  # [Hz] physics rate
    reason: str  # "end" (reached stop_station), or the envs' failure reason, or "timeout"
    station: np.ndarray  # [m] front axle
    speed: np.ndarray  # [m/s]
    seat: np.ndarray  # (n, 3) [m/s^2] seat acceleration, cab axes
    fx: np.ndarray  # (n, 6) [N]
    fy: np.ndarray  # (n, 6) [N]
    fz: np.ndarray  # (n, 6) [N]
    mz: np.ndarray  # (n, 6) [N m]
    slip_angle: np.ndarray  # (n, 6) [rad]
    sideslip: np.ndarray  # [rad] body, at the CG
    roll: np.ndarray  # [rad] body roll
    ltr_axle: np.ndarray  # (n, 3) [-]
    brake_temperature: np.ndarray  # [C] hottest drum
    hub_velocity: np.ndarray | None = None  # (n, 6, 3) [m/s] world
    lateral_axis: np.ndarray | None = None  # (n, 2) horizontal unit vector to the left
    wheel_inclination: np.ndarray | None = None  # (n, 6) [rad] spin axis to the horizontal
    vehicle: dict = field(default_factory=dict)  # VehicleConfig.info() of the truck driven

    @property
    def completed(self) -> bool:
        return self.reason == "end"

    def window(self, s0: float, s1: float) -> np.ndarray:
        """Boolean mask of the samples with the front axle in [s0, s1] [m]."""
        return (self.station >= s0) & (self.station <= s1)


def _wheel_links(truck) -> list[int]:
    import pybullet as pb

    from truckgym.envs.vehicle.truck import WHEEL_LINKS

    names = {}
    for j in range(pb.getNumJoints(truck.body, physicsClientId=truck.cid)):
        info = pb.getJointInfo(truck.body, j, physicsClientId=truck.cid)
        names[info[12].decode()] = j
    return [names[n] for n in WHEEL_LINKS]


def drive(case: DriveCase) -> DriveRecord:
    """Run ``case`` and return its per-step record (see the module notes)."""
    import pybullet as pb

    from truckgym.envs.episode import episode_params, termination_reason
    from truckgym.envs.roads import Road
    from truckgym.envs.vehicle.driver import PathFollower, RateLimiter, SpeedController
    from truckgym.envs.vehicle.params import G
    from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ
    from truckgym.envs.vehicle.vehicle import Controls, Vehicle

    hz = float(DEFAULT_PHYSICS_HZ if case.physics_hz is None else case.physics_hz)
    dt = 1.0 / hz
    ep = episode_params()
    spec = case.road.spec()
    road = Road.build(spec, np.random.default_rng(case.road_seed))
    stop = road.length - ep.end_margin if case.stop_station is None else case.stop_station
    if stop > road.length - ep.end_margin + 1e-9:
        raise ValueError(f"stop_station must be within the road ({road.length - ep.end_margin:g}"
                         f" m), got {case.stop_station!r}")  # fmt: skip
    v_target = case.speed_kmh / 3.6  # [m/s]
    lane_width = spec.cross_section.lane_width  # [m]
    s_grid = np.arange(0.0, road.length + 1.0, 1.0)
    g_grid = np.asarray(road.grade(np.minimum(s_grid, road.length)), dtype=float)

    cid = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0.0, 0.0, -G, physicsClientId=cid)
        cfg = case.vehicle_config
        veh = Vehicle(cid, road, tire_model=case.tire_model, dt=dt, config=cfg)
        if case.tire_model == "bullet":
            from truckgym.envs.roads.terrain import load_terrain

            load_terrain(road, cid, visual=False)
        tandem_x = veh.truck.p.tandem_x  # [m] < 0
        wheelbase = -tandem_x
        follower, limiter = PathFollower(road), RateLimiter.for_steering()
        cruise = SpeedController(cfg.driver)
        k_drv = max(1, round(hz / ep.driver_rate))
        dt_drv = k_drv / hz
        pos, yaw = road.pose(case.start_station)
        pitch = math.atan(-float(np.interp(case.start_station, s_grid, g_grid)))
        veh.reset(pos, yaw, v_target, pitch)
        wheels = _wheel_links(veh.truck) if case.hubs else None

        def tandem(s):
            d = tandem_x * math.cos(s.pitch)
            return float(s.position[0]) + d * math.cos(s.yaw), float(s.position[1]) + d * math.sin(
                s.yaw)

        # settle: coast through the placement transient, as the envs do at reset
        x, y = float(pos[0]) + tandem_x * math.cos(yaw), float(pos[1]) + tandem_x * math.sin(yaw)
        steer = limiter.step(follower.steer(x, y, yaw, v_target), dt_drv)
        for _ in range(max(1, round(ep.settle_time * hz))):
            s = veh.step(Controls(steer=steer))
        follower.reset()
        x, y = tandem(s)
        steer = limiter.step(follower.steer(x, y, s.yaw, s.speed), dt_drv)
        station = follower.station + wheelbase

        n_max = math.ceil((2.0 * (stop - station) / max(v_target, 1.0) + 60.0) * hz)
        rec = _Buffers(n_max, case.hubs)
        lift = 0
        reason = "timeout"
        ctl = None
        for i in range(n_max):
            if i % k_drv == 0:
                grade = float(np.interp(station, s_grid, g_grid))
                c = cruise.control(v_target, s.speed, dt_drv, grade=grade)
                ctl = Controls(c.throttle, c.brake, c.retarder, steer)
            s = veh.step(ctl)
            lift = lift + 1 if abs(s.ltr) >= 1.0 else 0
            rec.put(i, s, station, wheels, veh.truck)
            station += s.speed * dt  # between driver ticks: dead reckoning along the road
            if (i + 1) % k_drv == 0:
                x, y = tandem(s)
                steer = limiter.step(follower.steer(x, y, s.yaw, s.speed), dt_drv)
                station = follower.station + wheelbase
                if not math.isfinite(s.speed) or abs(s.speed) >= ep.numerical_speed_limit:
                    reason = "numerical"
                    break
                why = termination_reason(
                    ep, numerical=False, lift_time=lift / hz, roll=s.roll,
                    offset=follower.lateral_error, lane_width=lane_width,
                    brake_failed=s.brake_failed, speed=s.speed,
                    distance_to_go=road.length - station,
                )  # fmt: skip
                if why is not None:
                    reason = why
                    break
                if station >= stop:
                    reason = "end"
                    break
        out = rec.record(case, hz, reason, i + 1)
        out.vehicle = cfg.info()
        return out
    finally:
        pb.disconnect(physicsClientId=cid)


class _Buffers:
    def __init__(self, n: int, hubs: bool):
        self.station = np.empty(n)
        self.speed = np.empty(n)
        self.seat = np.empty((n, 3))
        self.tire = np.empty((n, 5, 6))  # fx, fy, fz, mz, slip angle
        self.body = np.empty((n, 3))  # sideslip, roll, hottest drum
        self.ltr = np.empty((n, 3))
        self.hubs = hubs
        if hubs:
            self.hub_v = np.empty((n, 6, 3))
            self.lat = np.empty((n, 2))
            self.incl = np.empty((n, 6))

    def put(self, i, s, station, wheels, truck) -> None:
        self.station[i] = station
        self.speed[i] = s.speed
        self.seat[i] = s.seat_accel
        t, row = s.tires, self.tire[i]
        row[0], row[1], row[2], row[3], row[4] = t.fx, t.fy, t.fz, t.mz, t.slip_angle
        self.body[i] = (s.sideslip, s.roll, float(np.max(s.brake_temperature)))
        self.ltr[i] = s.ltr_axle
        if self.hubs:
            import pybullet as pb

            links = pb.getLinkStates(
                truck.body, wheels, computeLinkVelocity=1, computeForwardKinematics=1,
                physicsClientId=truck.cid,
            )  # fmt: skip
            for k, ls in enumerate(links):
                self.hub_v[i, k] = ls[6]
                qx, qy, qz, qw = ls[5]
                # z component of the link's y (spin) axis: sin of its inclination to the horizontal
                self.incl[i, k] = math.asin(max(-1.0, min(1.0, 2.0 * (qy * qz + qx * qw))))
            self.lat[i] = (-math.sin(s.yaw), math.cos(s.yaw))

    def record(self, case, hz, reason, n) -> DriveRecord:
        t = self.tire[:n]
        return DriveRecord(
            case=case, fs=hz, reason=reason, station=self.station[:n].copy(),
            speed=self.speed[:n].copy(), seat=self.seat[:n].copy(), fx=t[:, 0].copy(),
            fy=t[:, 1].copy(), fz=t[:, 2].copy(), mz=t[:, 3].copy(), slip_angle=t[:, 4].copy(),
            sideslip=self.body[:n, 0].copy(), roll=self.body[:n, 1].copy(),
            ltr_axle=self.ltr[:n].copy(), brake_temperature=self.body[:n, 2].copy(),
            hub_velocity=self.hub_v[:n].copy() if self.hubs else None,
            lateral_axis=self.lat[:n].copy() if self.hubs else None,
            wheel_inclination=self.incl[:n].copy() if self.hubs else None,
        )  # fmt: skip


def seat_values(rec: DriveRecord, mask: np.ndarray) -> dict:
    """ISO 2631-1 seat values over the masked samples: the whole record is weighted (so the
    filters have settled) and the r.m.s. taken over the window."""
    from truckgym.envs.metrics.iso2631 import comfort_label, level_db, weighted

    a = rec.seat
    if not mask.any():
        return {"a_w_x": math.nan, "a_w_y": math.nan, "a_w_z": math.nan, "a_v": math.nan,
                "l_aw_db": math.nan, "comfort_label": ""}  # fmt: skip
    w = [weighted(a[:, 0], rec.fs, "Wd"), weighted(a[:, 1], rec.fs, "Wd"),
         weighted(a[:, 2], rec.fs, "Wk")]  # fmt: skip
    aw = [float(np.sqrt(np.mean(x[mask] ** 2))) for x in w]
    a_v = math.sqrt(sum(x * x for x in aw))  # comfort factors k = (1, 1, 1)
    return {"a_w_x": aw[0], "a_w_y": aw[1], "a_w_z": aw[2], "a_v": a_v,
            "l_aw_db": float(level_db(a_v)), "comfort_label": comfort_label(a_v)}  # fmt: skip


def paper_sections(downhill_length: float | None = None) -> dict[str, tuple[float, float]]:
    """Stations [m] of the paper road's S-curve and descent (grade section, the vertical curves
    at its ends included) from the preset's geometry."""
    from truckgym.envs.roads.presets import paper_road_params

    p = paper_road_params()
    level = p.intro_length + p.s_curve_length + p.exit_length
    down = p.downhill_length if downhill_length is None else downhill_length
    return {"s_curve": (p.intro_length, p.intro_length + p.s_curve_length),
            "descent": (level, level + down)}  # fmt: skip


__all__ = ["PAPER_WHEELS", "DriveCase", "DriveRecord", "RoadCase", "drive", "paper_sections",
           "seat_values", "vehicle_config", "vehicle_text"]  # fmt: skip
