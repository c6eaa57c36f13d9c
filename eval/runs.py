"""Constant-speed runs with a record of every physics step (the paper's sections 2, 5.1 and 6).

The environments report episode metrics per control step; the seed paper's safety indexes are
r.m.s. values per wheel of the tire forces, and its model check needs the axle heads' velocity
signals. :func:`record_run` therefore drives the environment itself
(:class:`~truckgym.envs.downhill.CustomRoadEnv` on the case's road, ``target_speed`` action mode,
the constant action of the case's speed, :func:`~truckgym.envs.rollout.rollout`) and records
each physics sub-step through the env's ``on_substep`` hook: the env's own start (placed at
``start_station``, rolling at the speed, coasted through the placement transient), its driver
(pure pursuit from the tandem centre, the cruise controller with the grade feed-forward, both at
the episode's driver rate, ``assets/envs/episode.toml``) and its termination criteria. The
control rate is the driver's, so the env checks the end and the record's stations are taken
at every driver tick (dead-reckoned with the speed between ticks). The run ends at
``stop_station`` (front axle) or where the env ends it.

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
from truckgym.eval.arguments import add_run_arguments  # re-exported: the paper experiments' own
from truckgym.eval.sweep import (
    MAX_SLOPE_PCT,
    SPEED_RANGE,
    roughness,
    tire_model,
    vehicle_config,
    vehicle_text,
)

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
        if not (math.isfinite(self.slope_pct) and 0.0 <= self.slope_pct <= MAX_SLOPE_PCT):
            raise ValueError(
                f"RoadCase.slope_pct must be in [0, {MAX_SLOPE_PCT:g}] %, got {self.slope_pct!r}"
            )
        object.__setattr__(
            self, "roughness_class", roughness("RoadCase.roughness_class", self.roughness_class)
        )
        if not (math.isfinite(self.length) and self.length > 0.0):
            raise ValueError(f"RoadCase.length must be > 0 m, got {self.length!r}")

    def spec(self):
        from truckgym.envs.roads import paper_road, straight_grade

        if self.kind == "paper":
            return paper_road(
                slope=self.slope_pct / 100.0,
                road_class=self.roughness_class,
                adhesion=self.adhesion,
                downhill_length=self.downhill_length,
            )
        return straight_grade(
            self.length, self.slope_pct / 100.0, self.roughness_class, adhesion=self.adhesion
        )


@dataclass(frozen=True)
class DriveCase:
    """One constant-speed run (units in the comments). It starts where every episode of the
    envs starts (``start_station`` of ``assets/envs/episode.toml``, 20 m)."""

    road: RoadCase
    speed_kmh: float  # [km/h] target and initial speed
    road_seed: int = 0  # the road's roughness profile (the env's reset option road_seed)
    stop_station: float | None = None  # [m] front axle; None = the envs' end of the road
    tire_model: str = "lugre"
    physics_hz: float | None = None  # [Hz] None = DEFAULT_PHYSICS_HZ
    hubs: bool = False  # record hub velocities and wheel inclinations (one extra query/step)
    tag: dict = field(default_factory=dict, compare=False)  # carried to the result
    vehicle: str = PAPER_VEHICLE  # preset name or vehicle TOML path
    payload: float = 1.0  # [-] fraction of the rated payload, [0, 1.5]

    def __post_init__(self) -> None:
        from truckgym.envs.episode import episode_params

        # validated here (the error names the field); built again in the worker from the name
        object.__setattr__(self, "payload", vehicle_config(self.vehicle, self.payload).payload)
        lo, hi = SPEED_RANGE
        if not (math.isfinite(self.speed_kmh) and lo <= self.speed_kmh <= hi):
            raise ValueError(f"speed_kmh must be in [{lo:g}, {hi:g}] km/h, got {self.speed_kmh!r}")
        tire_model("tire_model", self.tire_model)
        start = episode_params().start_station
        if self.stop_station is not None and not self.stop_station > start:
            raise ValueError(
                f"stop_station must be beyond the start station {start:g} m, got "
                f"{self.stop_station!r}"
            )
        if (
            isinstance(self.road_seed, bool)
            or not isinstance(self.road_seed, int)
            or (self.road_seed < 0)
        ):
            raise ValueError(f"road_seed must be an integer >= 0, got {self.road_seed!r}")

    @property
    def vehicle_config(self) -> VehicleConfig:
        return vehicle_config(self.vehicle, self.payload)


@dataclass(kw_only=True)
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
    slip: np.ndarray  # (n, 6) [-] longitudinal slip
    slip_angle: np.ndarray  # (n, 6) [rad]
    sideslip: np.ndarray  # [rad] body, at the CG
    roll: np.ndarray  # [rad] body roll
    accel_lat: np.ndarray  # [m/s^2] chassis CG, + left
    yaw_rate: np.ndarray  # [rad/s]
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

    def safety(self, mask: np.ndarray):
        """The :class:`~truckgym.envs.metrics.safety.SafetySummary` of the masked samples (with
        the wheels' roll angles when recorded); samples with a non-finite value are left out (a
        run that ended ``numerical`` has them at its end)."""
        from truckgym.envs.metrics.safety import summarize

        wheel = {
            "fx": self.fx,
            "fy": self.fy,
            "fz": self.fz,
            "mz": self.mz,
            "slip": self.slip,
            "slip_angle": self.slip_angle,
        }
        body = {
            "roll": self.roll,
            "sideslip": self.sideslip,
            "lateral_acceleration": self.accel_lat,
            "yaw_rate": self.yaw_rate,
        }
        if self.wheel_inclination is not None:
            wheel["wheel_roll"] = self.wheel_inclination
        ok = mask.copy()
        for v in (*wheel.values(), *body.values()):
            ok &= np.isfinite(v).reshape(len(v), -1).all(axis=1)
        return summarize(1.0 / self.fs, **{k: v[ok] for k, v in (*wheel.items(), *body.items())})


class _Recorder:
    """The env's ``on_substep`` hook of a run: one row per physics sub-step into buffers of
    ``n`` rows (the run's longest), with the front-axle station taken at the driver's ticks
    (each control step's ``info["station"]``) and dead-reckoned with the speed in between."""

    def __init__(self, n: int, dt: float, hubs):
        self.i, self.dt, self.station = 0, dt, 0.0
        self.scalar = np.empty((n, 7))  # station, speed, sideslip, roll, a_y, yaw rate, hot drum
        self.seat = np.empty((n, 3))
        self.tire = np.empty((n, 6, 6))  # fx, fy, fz, mz, slip, slip angle
        self.ltr = np.empty((n, 3))
        self.hubs = hubs  # None, or (truck, wheel link indices)
        if hubs is not None:
            self.hub_v = np.empty((n, 6, 3))
            self.lat = np.empty((n, 2))
            self.incl = np.empty((n, 6))

    def at_tick(self, obs, info) -> None:
        """The reset's or a control step's result: the front axle's station at the tick."""
        self.station = float(info["station"])  # [m] the driver's

    def __call__(self, s) -> None:
        i, t = self.i, s.tires
        self.scalar[i] = (
            self.station,
            s.speed,
            s.sideslip,
            s.roll,
            s.accel_lat,
            s.yaw_rate,
            float(np.max(s.brake_temperature)),
        )
        self.station += s.speed * self.dt  # between ticks: dead reckoning along the road
        self.seat[i] = s.seat_accel
        row = self.tire[i]
        row[0], row[1], row[2], row[3], row[4], row[5] = (
            t.fx,
            t.fy,
            t.fz,
            t.mz,
            t.slip_ratio,
            t.slip_angle,
        )
        self.ltr[i] = s.ltr_axle
        if self.hubs is not None:
            self._hubs(i, s)
        self.i = i + 1

    def _hubs(self, i: int, s) -> None:
        import pybullet as pb

        truck, wheels = self.hubs
        links = pb.getLinkStates(
            truck.body,
            wheels,
            computeLinkVelocity=1,
            computeForwardKinematics=1,
            physicsClientId=truck.cid,
        )
        for k, ls in enumerate(links):
            self.hub_v[i, k] = ls[6]
            qx, qy, qz, qw = ls[5]
            # z component of the link's y (spin) axis: sin of its inclination to the horizontal
            self.incl[i, k] = math.asin(max(-1.0, min(1.0, 2.0 * (qy * qz + qx * qw))))
        self.lat[i] = (-math.sin(s.yaw), math.cos(s.yaw))

    def record(self, case, hz, reason, vehicle) -> DriveRecord:
        n, c, t = self.i, self.scalar[: self.i], self.tire[: self.i]
        hubs = self.hubs is not None
        return DriveRecord(
            case=case,
            fs=hz,
            reason=reason,
            station=c[:, 0].copy(),
            speed=c[:, 1].copy(),
            seat=self.seat[:n].copy(),
            fx=t[:, 0].copy(),
            fy=t[:, 1].copy(),
            fz=t[:, 2].copy(),
            mz=t[:, 3].copy(),
            slip=t[:, 4].copy(),
            slip_angle=t[:, 5].copy(),
            sideslip=c[:, 2].copy(),
            roll=c[:, 3].copy(),
            accel_lat=c[:, 4].copy(),
            yaw_rate=c[:, 5].copy(),
            ltr_axle=self.ltr[:n].copy(),
            brake_temperature=c[:, 6].copy(),
            hub_velocity=self.hub_v[:n].copy() if hubs else None,
            lateral_axis=self.lat[:n].copy() if hubs else None,
            wheel_inclination=self.incl[:n].copy() if hubs else None,
            vehicle=vehicle,
        )


def _wheel_links(truck) -> list[int]:
    import pybullet as pb

    from truckgym.envs.vehicle.truck import WHEEL_LINKS

    names = {}
    for j in range(pb.getNumJoints(truck.body, physicsClientId=truck.cid)):
        info = pb.getJointInfo(truck.body, j, physicsClientId=truck.cid)
        names[info[12].decode()] = j
    return [names[n] for n in WHEEL_LINKS]


def record_run(case: DriveCase) -> DriveRecord:
    """Run ``case`` through the env and return its per-physics-step record (module notes)."""
    from truckgym.agents.controllers import Cruise
    from truckgym.envs.downhill import CustomRoadEnv
    from truckgym.envs.episode import episode_params
    from truckgym.envs.rollout import rollout
    from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ

    hz = float(DEFAULT_PHYSICS_HZ if case.physics_hz is None else case.physics_hz)
    ep = episode_params()
    spec = case.road.spec()
    end = spec.length - ep.end_margin  # [m] where the env ends an episode
    stop = end if case.stop_station is None else case.stop_station
    if stop > end + 1e-9:
        raise ValueError(
            f"stop_station must be within the road ({end:g} m), got {case.stop_station!r}"
        )
    v = case.speed_kmh
    control_hz = ep.driver_rate  # [Hz] one driver tick per control step
    # twice the time to the stop at the case speed, plus a minute: then it is a timeout
    max_steps = math.ceil((2.0 * (stop - ep.start_station) / max(v / 3.6, 1.0) + 60.0) * control_hz)
    env = CustomRoadEnv(
        spec,
        initial_speed_range=(v, v),
        tire_model=case.tire_model,
        control_hz=control_hz,
        physics_hz=hz,
        action_mode="target_speed",
        vehicle=case.vehicle,
        payload=case.payload,
    )
    try:
        truck = env.unwrapped.vehicle.truck
        hubs = (truck, _wheel_links(truck)) if case.hubs else None
        rec = _Recorder(max_steps * round(hz / control_hz), 1.0 / hz, hubs)

        def on_step(obs, reward, terminated, truncated, info) -> bool:
            rec.at_tick(obs, info)
            return info["station"] >= stop

        run = rollout(
            env,
            Cruise(v),
            on_step,
            rec,
            options={"road_seed": case.road_seed},
            max_steps=max_steps,
            on_reset=rec.at_tick,
        )
    finally:
        env.close()
    reason = "end" if run.reason == "stopped" else run.reason
    return rec.record(case, hz, reason, dict(run.info["vehicle"]))


#: the ISO 2631-1 seat values of a run (:func:`seat_values`): the frequency-weighted r.m.s.
#: per axis [m/s^2], the vibration total value a_v [m/s^2], its level [dB] and comfort reaction
SEAT_COLUMNS = ("a_w_x", "a_w_y", "a_w_z", "a_v", "l_aw_db", "comfort_label")


def seat_values(rec: DriveRecord, mask: np.ndarray) -> dict:
    """ISO 2631-1 seat values over the masked samples: the whole record is weighted (so the
    filters have settled) and the r.m.s. taken over the window (the metrics library's
    :func:`~truckgym.envs.metrics.iso2631.weighted`, ``rms``, ``total_value``)."""
    from truckgym.envs.metrics.iso2631 import (
        SEAT_WEIGHTINGS,
        comfort_label,
        level_db,
        rms,
        total_value,
        weighted,
    )

    if not mask.any():
        return {
            "a_w_x": math.nan,
            "a_w_y": math.nan,
            "a_w_z": math.nan,
            "a_v": math.nan,
            "l_aw_db": math.nan,
            "comfort_label": "",
        }
    aw = [rms(weighted(rec.seat[:, k], rec.fs, w)[mask]) for k, w in enumerate(SEAT_WEIGHTINGS)]
    a_v = total_value(aw)  # comfort factors k = (1, 1, 1)
    return {
        "a_w_x": aw[0],
        "a_w_y": aw[1],
        "a_w_z": aw[2],
        "a_v": a_v,
        "l_aw_db": float(level_db(a_v)),
        "comfort_label": comfort_label(a_v),
    }


def paper_sections(downhill_length: float | None = None) -> dict[str, tuple[float, float]]:
    """Stations [m] of the paper road's S-curve and descent (grade section, the vertical curves
    at its ends included) from the preset's geometry."""
    from truckgym.envs.roads.presets import paper_road_params

    p = paper_road_params()
    level = p.intro_length + p.s_curve_length + p.exit_length
    down = p.downhill_length if downhill_length is None else downhill_length
    return {
        "s_curve": (p.intro_length, p.intro_length + p.s_curve_length),
        "descent": (level, level + down),
    }


__all__ = [
    "PAPER_WHEELS",
    "SEAT_COLUMNS",
    "DriveCase",
    "DriveRecord",
    "RoadCase",
    "add_run_arguments",
    "paper_sections",
    "record_run",
    "seat_values",
    "vehicle_config",
    "vehicle_text",
]
