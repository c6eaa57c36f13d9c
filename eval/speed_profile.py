"""The speed-limit profile of a road: truck speed-limit signs from a drive, checked by a drive.

``truckgym speed-profile --road FILE --vehicle PRESET --payload P --controller NAME`` reads a
road (OpenDRIVE ``.xodr``, optionally a ``--route`` of road ids, or a design-profile ``.csv``),
drives the controller along it (``CustomRoadEnv``) and derives, on a station grid, the fastest
speed each criterion allows there; the lowest, rounded *down* to the sign step, is the advised
truck limit. The stations are merged into signed segments, and the road is driven again by a
truck that obeys the signs (:class:`SignController`) with emergency stops where they are most
critical: a violated criterion lowers the signs concerned by one step, and the road is driven
again (bounded). Parameters: ``assets/eval/speed_profile.toml`` (:class:`SignParams`).

**The limit at a station** ``s`` for a candidate speed ``V`` (a grid of ``speed_resolution``):

======== =====================================================================================
brake    the reduced brake model (:mod:`truckgym.envs.vehicle.descent`: the driveline's
         long-downgrade engine braking and the endurance brake full on, the service brakes
         absorbing the rest, our drum heat balance) marched at constant ``V`` from ``s`` to the
         road's end over the actual grades, from the drum temperature the drive had at ``s``:
         the hottest drum must stay below 260 C (``criteria.toml``). The planner's safe speed
         from the remaining descent and the current drum state, on the real profile.
stop     an emergency stop from ``V`` with the drums as hot as at ``s``: JTG's reaction
         distance, the brakes' pneumatic lag, then the deceleration of the service brakes
         (cold torque times the lining fade at that temperature, at most the ABS's share of the
         adhesion) less the grade, within JTG D20's truck stopping sight distance for the
         design class of ``V`` on the grade (:func:`~truckgym.envs.emergency.sight_distance`).
curve    the lateral acceleration ``V^2 |k| - g e`` (``e`` the superelevation towards the
         inside) within JTG D20's side-friction factor of the design class of ``V``,
         ``mu = V^2 / (127 R_lim) - e_max`` from the limit radius (``jtg_d20.toml``).
stability the steady load-transfer ratio, the drive's measured |LTR| per m/s^2 of lateral
         acceleration times ``V^2 |k| - g e``, at most ``ltr_design``.
comfort  the drive's seat a_w (1 s r.m.s., averaged over ``comfort_window``) scaled by
         ``(V / v_drive)^0.5`` below the slope rule's comfort limit (2 m/s^2).
cap      none binds: the legal truck maximum and the road's design speed.
======== =====================================================================================

A criterion's limit is the largest grid speed below which every grid speed passes. The advised
speed is their minimum, floored to the sign step, within [``min_sign_speed``, cap]; its binding
criterion is the one with the lowest limit. A lower limit is signed ``(v1^2 - v2^2) / (2 a)``
ahead of where it is needed (the truck slows only after the sign); segments shorter than
``min_segment_length`` take the lower of their neighbours' values or grow into them (no station
ever gets a faster sign than its own limit). Before any verification, the drum temperatures of
a truck at the signed speeds (the reduced model) replace the drive's where hotter, and the
limits are derived again until the signs no longer change.

**Which drive.** The default is the reference PPO policy (``ppo``), if it loads and completes
the road; the model-based planner (``gsrs``, alias ``model``: :class:`GSRSRule`, our brake
model's safe descent speed) drives too, as a cross-check: its advised speed per segment is in
the segment table. If the policy cannot drive the road, the planner's drive is used and the
report says why. The drive matters through the drum temperature it leaves (where the trucks
arrive with hot brakes), its seat vibration and its load transfer in the curves.

Outputs in ``--out``: ``speed_profile.csv`` (per station), ``speed_signs.csv`` (per segment),
``speed_profile.png``, ``speed_profile.geojson`` (when the file has a geo-reference that can be
mapped to WGS 84) and ``report.md``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import logging
import math
import re
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from truckgym.envs.params import check_positive, from_asset, unit
from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE
from truckgym.eval import report as rp

log = logging.getLogger(__name__)

#: the criteria a segment's limit can be bound by, and ``cap`` when none binds
CRITERIA = ("brake", "stop", "stability", "curve", "comfort")
BINDING = (*CRITERIA, "cap")
G = 9.80665  # [m/s^2]
ASSET = "eval/speed_profile.toml"
#: controller specs with a meaning here beyond make_controller's
ALIASES = {"model": "gsrs"}

#: columns of speed_profile.csv (one row per station)
STATION_COLUMNS = (
    "station_m",
    "x_m",
    "y_m",
    "elevation_m",
    "grade",
    "curvature_1pm",
    "cross_slope",
    "drive_speed_kmh",
    "drive_brake_temperature_c",
    "drive_ltr",
    *(f"limit_{c}_kmh" for c in CRITERIA),
    "cap_kmh",
    "limit_kmh",
    "binding",
    "advised_kmh",
    "sign_kmh",
    "sign_binding",
    "cross_check_speed_kmh",
    "cross_check_brake_temperature_c",
    "verify_speed_kmh",
    "verify_brake_temperature_c",
)
#: columns of speed_signs.csv (one row per signed segment)
SEGMENT_COLUMNS = (
    "segment",
    "start_m",
    "end_m",
    "length_m",
    "sign_kmh",
    "binding",
    "advised_min_kmh",
    "cross_check_kmh",
    "lowered_steps",
    "mean_grade",
    "min_radius_m",
    "verify_max_speed_kmh",
    "verify_max_overspeed_kmh",
    "verify_max_brake_temperature_c",
    "verify_max_ltr",
    "stop_station_m",
    "stop_margin_m",
    "ok",
    "violations",
)


# ----------------------------------------------------------------------------- parameters
@dataclass(frozen=True)
class SignParams:
    """How limits become signs (``assets/eval/speed_profile.toml``)."""

    sign_step: float = field(metadata=unit("km/h", "speed-limit sign step"))
    min_sign_speed: float = field(metadata=unit("km/h", "slowest sign posted"))
    max_sign_speed: float = field(metadata=unit("km/h", "legal truck maximum"))
    cap_at_design_speed: bool = field(metadata=unit("-", "never above the design speed"))
    min_segment_length: float = field(metadata=unit("m", "shortest signed segment"))
    station_step: float = field(metadata=unit("m", "station grid"))
    speed_resolution: float = field(metadata=unit("km/h", "speed grid of the checks"))
    sign_deceleration: float = field(metadata=unit("m/s^2", "slowing after a sign"))
    ltr_design: float = field(metadata=unit("-", "steady |LTR| a limit may give"))
    ltr_fit_min_accel: float = field(metadata=unit("m/s^2", "samples that fit LTR/a_y"))
    roll_amplification: float = field(metadata=unit("-", "LTR over the rigid-body value"))
    comfort_exponent: float = field(metadata=unit("-", "a_w ~ speed^exponent"))
    comfort_window: float = field(metadata=unit("m", "a_w averaging window"))
    abs_adhesion_utilisation: float = field(metadata=unit("-", "share of peak friction"))
    initial_speed: float = field(metadata=unit("km/h", "speed the drives start at"))
    stop_checks: int = field(metadata=unit("-", "simulated emergency stops"))
    max_iterations: int = field(metadata=unit("-", "verification drives at most"))

    def __post_init__(self) -> None:
        check_positive(
            self,
            "sign_step",
            "min_sign_speed",
            "max_sign_speed",
            "min_segment_length",
            "station_step",
            "speed_resolution",
            "sign_deceleration",
            "ltr_design",
            "ltr_fit_min_accel",
            "roll_amplification",
            "comfort_exponent",
            "comfort_window",
            "abs_adhesion_utilisation",
            "initial_speed",
            "max_iterations",
        )
        if not 0 < self.min_sign_speed <= self.max_sign_speed <= 120.0:
            raise ValueError(
                "SignParams: need 0 < min_sign_speed <= max_sign_speed <= 120 km/h, "
                f"got {self.min_sign_speed!r}, {self.max_sign_speed!r}"
            )
        for name in ("min_sign_speed", "max_sign_speed"):
            v = getattr(self, name)
            if abs(v / self.sign_step - round(v / self.sign_step)) > 1e-9:
                raise ValueError(
                    f"SignParams.{name} must be a multiple of sign_step "
                    f"{self.sign_step:g} km/h, got {v!r}"
                )
        if not self.ltr_design < 1.0:
            raise ValueError(f"SignParams.ltr_design must be in (0, 1), got {self.ltr_design!r}")
        if not self.abs_adhesion_utilisation <= 1.0:
            raise ValueError(
                "SignParams.abs_adhesion_utilisation must be in (0, 1], got "
                f"{self.abs_adhesion_utilisation!r}"
            )
        for name in ("stop_checks", "max_iterations"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 0:
                raise ValueError(f"SignParams.{name} must be an integer >= 0, got {v!r}")

    @classmethod
    def from_asset(cls, **overrides) -> SignParams:
        return from_asset(cls, ASSET, **overrides)


# ----------------------------------------------------------------------------- sign rules
def sign_floor(speed_kmh, step: float = 10.0, lo: float = 20.0, hi: float = 100.0) -> np.ndarray:
    """[km/h] ``speed_kmh`` rounded *down* to the sign ``step``, within [``lo``, ``hi``]."""
    v = np.asarray(speed_kmh, dtype=float)
    if not np.all(np.isfinite(v) | (v == np.inf)):
        raise ValueError(f"speed_kmh must be finite or +inf, got {speed_kmh!r}")
    out = np.floor(np.minimum(v, hi) / step + 1e-9) * step
    return np.clip(out, lo, hi)


def lead_signs(stations, signs, deceleration: float, binding=None):
    """Each drop of ``signs`` [km/h] moved upstream by the distance a truck at the upstream
    sign needs to slow to it at ``deceleration`` [m/s^2], ``(v1^2 - v2^2) / (2 a)``: the
    lower value (and its ``binding`` name) covers the stations before it. Returns
    ``(signs, binding)``; no station gets a faster sign than it had."""
    s = np.asarray(stations, dtype=float)
    v = np.asarray(signs, dtype=float).copy()
    b = np.array(["cap"] * len(v) if binding is None else list(binding), dtype=object)
    v0, b0 = v.copy(), b.copy()
    for j in np.flatnonzero(v0[1:] < v0[:-1]) + 1:  # the drops, on the values as given
        i = j - 1
        while i >= 0 and v0[i] > v0[j]:
            need = ((v0[i] / 3.6) ** 2 - (v0[j] / 3.6) ** 2) / (2.0 * deceleration)  # [m]
            if s[j] - s[i] > need:
                break
            if v0[j] < v[i]:
                v[i], b[i] = v0[j], b0[j]
            i -= 1
    return v, b


@dataclass(frozen=True)
class Segment:
    """One signed segment: stations [start, end) [m], the sign [km/h] and its binding name."""

    start: float  # [m]
    end: float  # [m]
    sign: float  # [km/h]
    binding: str

    @property
    def length(self) -> float:
        return self.end - self.start


def _runs(stations, signs, binding) -> list[list]:
    out = []
    for i, (v, b) in enumerate(zip(signs, binding, strict=True)):
        if out and out[-1][2] == v:
            out[-1][1] = i + 1
        else:
            out.append([i, i + 1, float(v), str(b)])
    return out


def merge_segments(stations, signs, binding, min_length: float) -> list[Segment]:
    """Signed segments from per-station ``signs`` [km/h]: a break wherever the value changes,
    then every segment shorter than ``min_length`` [m] is resolved without raising any
    station: one faster than a neighbour takes the faster of its slower neighbours' values; a
    dip (slower than both) grows into its neighbours, half each way, to ``min_length``. Station
    ``i`` covers ``[s_i, s_{i+1})``; the last one ends at the last station."""
    s = np.asarray(stations, dtype=float)
    v = np.asarray(signs, dtype=float).copy()
    b = np.array(list(binding), dtype=object)
    if len(s) < 2 or len(v) != len(s) or len(b) != len(s):
        raise ValueError("stations, signs and binding must have the same length >= 2")
    if np.any(np.diff(s) <= 0):
        raise ValueError("stations must increase")
    if not math.isfinite(min_length) or min_length < 0:
        raise ValueError(f"min_length must be >= 0 m, got {min_length!r}")
    edges = np.append(s[:-1], s[-1])  # station i's start; the end of the road
    ends = np.append(s[1:], s[-1])

    def length(r):
        return ends[r[1] - 1] - edges[r[0]]

    total = s[-1] - s[0]
    for _ in range(4 * len(s)):
        runs = _runs(s, v, b)
        short = [r for r in runs if length(r) < min_length - 1e-9]
        if len(runs) == 1 or not short:
            break
        r = min(short, key=lambda q: (length(q), -q[2]))
        k = runs.index(r)
        nb = [runs[k + d] for d in (-1, 1) if 0 <= k + d < len(runs)]
        slower = [q for q in nb if q[2] < r[2]]
        if slower:  # r is faster than a neighbour: it takes the faster of the slower ones
            q = max(slower, key=lambda q: q[2])
            v[r[0] : r[1]], b[r[0] : r[1]] = q[2], q[3]
            continue
        # a dip: grow it into its neighbours (half each way; all of it where one side is short)
        want = min(min_length, total) - length(r)
        i0, i1 = r[0], r[1]
        left, right = 0.5 * want, 0.5 * want
        room_l, room_r = edges[i0] - s[0], s[-1] - ends[i1 - 1]
        if room_l < left:
            right += left - room_l
        if room_r < right:
            left += right - room_r
        while i0 > 0 and edges[r[0]] - edges[i0] < left - 1e-9:
            i0 -= 1
        while i1 < len(s) and ends[i1 - 1] - ends[r[1] - 1] < right - 1e-9:
            i1 += 1
        grow = v[i0:i1] > r[2]
        v[i0:i1][grow] = r[2]
        b[i0:i1][grow] = r[3]
    runs = _runs(s, v, b)
    return [Segment(float(edges[r[0]]), float(ends[r[1] - 1]), r[2], r[3]) for r in runs]


def binding_criterion(limits: dict, cap) -> np.ndarray:
    """Per station, the name in :data:`BINDING` of the lowest limit (``limits``: criterion ->
    [km/h] array; ``cap`` [km/h]): ``"cap"`` when the cap is at or below every criterion's
    limit; ties go to the first in :data:`CRITERIA`."""
    unknown = set(limits) - set(CRITERIA)
    if unknown:
        raise ValueError(f"limits must be keyed by {CRITERIA}, got {sorted(unknown)}")
    names = [c for c in CRITERIA if c in limits]
    stack = np.vstack(
        [np.asarray(limits[c], dtype=float) for c in names]
        + [np.broadcast_to(np.asarray(cap, dtype=float), np.shape(limits[names[0]]))]
    )
    low = np.min(stack[:-1], axis=0)
    idx = np.argmin(stack[:-1], axis=0)
    out = np.array([names[i] for i in idx], dtype=object)
    out[stack[-1] <= low] = "cap"
    return out


def signs_at(segments, station) -> float:
    """[km/h] the sign in force at ``station`` [m] (the first segment's before the road)."""
    for seg in segments:
        if station < seg.end:
            return seg.sign
    return segments[-1].sign


# ----------------------------------------------------------------------------- road
def load_road(
    road,
    *,
    route=None,
    road_id=None,
    lane=None,
    roughness_class="B",
    adhesion="dry_asphalt",
    design_speed=None,
):
    """The :class:`RoadSpec` of ``road``: an OpenDRIVE file (``.xodr``; ``route`` a list of
    road ids or a comma-separated string, or ``road_id``) or a design-profile table
    (``.csv``). ``ValueError`` naming the argument."""
    from truckgym.envs.roads import opendrive_spec, profile_csv_spec

    if not isinstance(road, (str, Path)) or not str(road).strip():
        raise ValueError(f"road must be the path of an .xodr or .csv file, got {road!r}")
    path = Path(road)
    if not path.is_file():
        raise ValueError(f"road file {str(path)!r} does not exist")
    if isinstance(route, str):
        route = [r.strip() for r in route.split(",") if r.strip()]
    suffix = path.suffix.lower()
    kw = {"road_class": roughness_class, "surface": adhesion, "design_speed": design_speed}
    if suffix == ".xodr":
        if route is not None and road_id is not None:
            raise ValueError("give route or road_id, not both")
        return opendrive_spec(path, road_id=road_id, lane=lane, route=route or None, **kw)
    if suffix == ".csv":
        for name, value in (("route", route), ("road_id", road_id), ("lane", lane)):
            if value:
                raise ValueError(
                    f"{name} only goes with an OpenDRIVE road (.xodr), got "
                    f"{name}={value!r} for {str(path)!r}"
                )
        return profile_csv_spec(path, **kw)
    raise ValueError(
        f"road must be an OpenDRIVE (.xodr) or design-profile (.csv) file, got {str(path)!r}"
    )


def road_profile(spec, step: float) -> dict:
    """The road along a station grid of ``step`` [m]: station, local x, y, elevation, grade,
    curvature, cross slope, heading."""
    from truckgym.envs.roads import Road

    road = Road(spec, np.zeros((2, 2)))  # geometry only: the roughness is not needed here
    n = max(2, math.ceil(spec.length / step) + 1)
    s = np.linspace(0.0, spec.length, n)
    x, y, _ = road.centreline(s)
    return {
        "station": s,
        "x": np.asarray(x),
        "y": np.asarray(y),
        "z": np.asarray(road.elevation(s)),
        "grade": np.asarray(road.grade(s)),
        "curvature": np.asarray(road.curvature(s)),
        "cross_slope": np.asarray(road.cross_slope(s)),
        "heading": np.asarray(road.heading(s)),
    }


# ----------------------------------------------------------------------------- drives
@dataclass(frozen=True)
class DriveTask:
    """One drive along the road (picklable for the process pool)."""

    spec: object  # RoadSpec
    controller: str  # spec string, or "signs"
    vehicle: str
    payload: float
    seed: int
    anti_lock: bool
    initial_speed: float  # [km/h]
    tire_model: str = "lugre"
    control_hz: float = 10.0
    signs: tuple = ()  # ((start [m], end [m], sign [km/h]), ...) for "signs"
    stop_at: float | None = None  # [m] emergency stop station
    stop_design_speed: float | None = None  # [km/h] its JTG class
    max_time: float = 3600.0  # [s] of simulated driving
    label: str = ""


class SignController:
    """Follows the signed limit at the front axle's station (``info["station"]``) in
    ``target_speed`` mode: the env's cruise controller holds it, slowing at its rate after a
    lower sign. ``segments``: :class:`Segment` s or ``(start, end, sign)`` tuples."""

    action_mode = "target_speed"

    def __init__(self, segments):
        segs = [
            s if isinstance(s, Segment) else Segment(float(s[0]), float(s[1]), float(s[2]), "")
            for s in segments
        ]
        if not segs:
            raise ValueError("segments must hold at least one signed segment")
        self.segments = segs
        self.name = "signs"

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs, info) -> np.ndarray:
        from truckgym.envs.spec import target_action

        return target_action(signs_at(self.segments, float((info or {}).get("station", 0.0))))


def make_drive_controller(spec: str):
    """A controller for a drive: ``model`` (the planner, :class:`GSRSRule`), or any spec of
    :func:`~truckgym.agents.controllers.make_controller`."""
    from truckgym.agents.controllers import make_controller

    return make_controller(ALIASES.get(spec, spec))


def drive(task: DriveTask) -> dict:
    """Drive the road once; the trace per control step and the outcome."""
    from truckgym.envs.downhill import CustomRoadEnv
    from truckgym.envs.observation import brake_names, feature_index, feature_slice
    from truckgym.envs.rollout import rollout

    t0, c0 = time.perf_counter(), time.process_time()
    ctrl = (
        SignController(task.signs)
        if task.controller == "signs"
        else make_drive_controller(task.controller)
    )
    v0 = task.initial_speed
    env = CustomRoadEnv(
        task.spec,
        action_mode=ctrl.action_mode,
        vehicle=task.vehicle,
        payload=task.payload,
        initial_speed_range=(v0, v0),
        tire_model=task.tire_model,
        control_hz=task.control_hz,
        anti_lock=task.anti_lock,
        emergency_stop_at=task.stop_at,
        emergency_stop_design_speed=task.stop_design_speed,
    )
    check = getattr(ctrl, "check_spaces", None)
    if check is not None:
        check(env.observation_space, env.action_space)
    i_v, i_ltr = feature_index("speed"), feature_index("ltr_axle_max")
    i_ay, i_aw = feature_index("accel_lat"), feature_index("comfort_a_w_1s")
    i_t = feature_slice(brake_names())
    rows: list[tuple] = []
    stop: dict = {}

    def on_step(obs, reward, terminated, truncated, info):
        if info.get("emergency_stop") is not None:
            stop.update(info["emergency_stop"])
            return False
        o = np.asarray(obs, dtype=float)
        rows.append(
            (
                float(info["station"]),
                float(o[i_v]),
                float(np.max(o[i_t])),
                float(o[i_ltr]),
                float(o[i_ay]),
                float(o[i_aw]),
            )
        )
        return False

    try:
        rec = rollout(
            env,
            ctrl,
            on_step=on_step,
            seed=task.seed,
            max_steps=math.ceil(task.max_time * task.control_hz),
        )
    finally:
        env.close()
    a = np.array(rows, dtype=float).reshape(-1, 6)
    m = rec.info["metrics"]
    return {
        "label": task.label,
        "controller": getattr(ctrl, "name", task.controller),
        "reason": rec.reason,
        "completed": rec.reason in ("end", "emergency_stop"),
        "station": a[:, 0],
        "speed": a[:, 1],
        "brake_temperature": a[:, 2],
        "ltr": a[:, 3],
        "accel_lat": a[:, 4],
        "a_w_1s": a[:, 5],
        "max_brake_temperature": float(m["max_brake_temperature"]),
        "max_ltr": float(m["max_ltr"]),
        "a_v": float(m["a_v"]),
        "end_station": float(rec.info["station"]),
        "stop": stop or None,
        "stop_at": task.stop_at,
        "sim_time": float(m["time"]),
        "wall_time": time.perf_counter() - t0,
        "cpu_time": time.process_time() - c0,
    }


def on_grid(trace: dict, key: str, stations) -> np.ndarray:
    """A drive's ``key`` at the grid ``stations`` [m] (largest value of the steps that end in
    each grid cell, linear in between; the first value before the drive's start)."""
    st = np.maximum.accumulate(np.asarray(trace["station"], dtype=float))
    val = np.asarray(trace[key], dtype=float)
    grid = np.asarray(stations, dtype=float)
    if st.size == 0:
        return np.zeros_like(grid)
    out = np.interp(grid, st, val, left=val[0], right=val[-1])
    return np.nan_to_num(out, nan=0.0, posinf=0.0, neginf=0.0)


# ----------------------------------------------------------------------------- limits
@dataclass
class Model:
    """The vehicle data the limits need (reduced models)."""

    config: object
    params: SignParams
    cap: float  # [km/h]
    comfort_limit: float  # [m/s^2]
    adhesion: float  # theta of the carriageway

    def __post_init__(self) -> None:
        from truckgym.assets import load_toml
        from truckgym.envs.emergency import sight_distance
        from truckgym.envs.vehicle.descent import vehicle_driveline
        from truckgym.eval.criteria import default_limits

        c = self.config
        self.mass = float(c.gross_mass)  # [kg]
        torques = np.asarray(c.brake_torques, dtype=float)  # [N m] cold, full pedal
        self.share = float(torques.max() / torques.sum())  # hottest drum's share of the power
        self.torque = float(torques.sum())
        self.radius = float(c.wheel.radius)  # [m]
        self.brakes = c.brakes
        self.lag = float(c.brakes.dead_time + c.brakes.time_constant)  # [s] pneumatic
        mu = float(load_toml("tires/truck_315_80R22.5_lugre.toml")["params"]["mu_sx"]["value"])
        self.a_adhesion = self.params.abs_adhesion_utilisation * mu * self.adhesion * G
        self.driveline = vehicle_driveline(c)
        self.brake_limit = default_limits().brake_temperature  # [C]
        self.ltr_limit = default_limits().ltr
        self.sight = sight_distance()
        jtg = load_toml("roads/jtg_d20.toml")
        e_max = float(
            load_toml("roads/cross_section.toml")["params"]["max_superelevation"]["value"]
        )
        self.jtg_speeds = np.array(jtg["design_speed"]["value"], dtype=float)
        r_lim = np.array(jtg["min_radius_limit"]["value"], dtype=float)
        # JTG's R = V^2 / (127 (mu + e)) at the limit radius with e_max: the side friction
        self.jtg_mu = self.jtg_speeds**2 / (127.0 * r_lim) - e_max
        self.ssf = float(c.static_stability_factor())  # [g]
        self.grid = np.arange(
            self.params.min_sign_speed,
            self.cap + 0.5 * self.params.speed_resolution,
            self.params.speed_resolution,
        )  # [km/h]
        self.retarding = np.array(
            [self.driveline.max_retarding_force(v / 3.6, 1.0)[0] for v in self.grid]
        )  # [N]

    def design_class(self, v_kmh) -> np.ndarray:
        """[km/h] the smallest JTG class at or above each speed (120 above)."""
        speeds = np.sort(self.jtg_speeds)
        k = np.searchsorted(speeds, np.asarray(v_kmh, dtype=float) - 1e-9)
        return speeds[np.minimum(k, len(speeds) - 1)]

    def side_friction(self, v_kmh) -> np.ndarray:
        cls = self.design_class(v_kmh)
        order = {float(v): float(m) for v, m in zip(self.jtg_speeds, self.jtg_mu, strict=True)}
        return np.array([order[float(c)] for c in np.atleast_1d(cls)])

    def brake_power(self, grade) -> np.ndarray:
        """[W] the hottest drum's power at each grid speed on each ``grade`` (dz/ds): (n, v)."""
        from truckgym.envs.vehicle.resistance import MAX_GRADE, steady_descent_brake_power

        v = self.grid / 3.6
        out = np.zeros((len(grade), len(v)))
        for j, g in enumerate(grade):
            d = min(max(-float(g), 0.0), MAX_GRADE)
            if d > 0.0:
                out[j] = steady_descent_brake_power(
                    v, d, self.mass, self.retarding, None, self.config.road_loads
                )
        return out * self.share

    def march(self, stations, grade, t0, speeds_kmh=None) -> np.ndarray:
        """The hottest drum's temperature [C] at each station of a truck driving ``speeds_kmh``
        (per station; default every grid speed, constant) from ``t0`` [C] at the first."""
        from truckgym.envs.vehicle.brakes import thermal_step

        s = np.asarray(stations, dtype=float)
        mid = 0.5 * (np.asarray(grade[:-1]) + np.asarray(grade[1:]))
        ds = np.diff(s)
        if speeds_kmh is None:
            p = self.brake_power(mid)  # (n-1, v)
            v = self.grid / 3.6
            temp = np.full(len(v), float(t0))
            out = np.empty((len(s), len(v)))
            out[0] = temp
            for j in range(len(ds)):
                temp = thermal_step(temp, p[j], v, ds[j] / v, self.brakes)[0]
                out[j + 1] = temp
            return out
        vs = np.maximum(np.asarray(speeds_kmh, dtype=float), 1.0)
        idx = np.clip(np.searchsorted(self.grid, vs), 0, len(self.grid) - 1)
        p = self.brake_power(mid)
        temp = float(t0)
        out = np.empty(len(s))
        out[0] = temp
        for j in range(len(ds)):
            v = vs[j] / 3.6
            temp = float(thermal_step(temp, p[j, idx[j]], v, ds[j] / v, self.brakes)[0])
            out[j + 1] = temp
        return out


def _largest_ok(grid, ok) -> np.ndarray:
    """Per row of ``ok`` (stations x grid speeds), the largest grid speed below which every
    grid speed passes; 0 where even the first fails."""
    bad = ~ok
    first = np.where(bad.any(axis=1), bad.argmax(axis=1), ok.shape[1])
    out = np.where(first > 0, grid[np.maximum(first - 1, 0)], 0.0)
    return np.where(first >= ok.shape[1], np.inf, out)


def brake_limit(model: Model, prof: dict, temperature) -> np.ndarray:
    """[km/h] per station: the fastest grid speed at which the rest of the road, driven at that
    constant speed from the drum ``temperature`` [C] there, keeps the hottest drum below the
    brake limit (inf: every grid speed does)."""
    from truckgym.envs.vehicle.brakes import thermal_step

    s, grade = prof["station"], prof["grade"]
    mid = 0.5 * (grade[:-1] + grade[1:])
    p = model.brake_power(mid)  # (n-1, v)
    v = model.grid / 3.6
    t0 = np.asarray(temperature, dtype=float)
    temp = np.repeat(t0[:, None], len(v), axis=1)  # (starts, v)
    hottest = temp.copy()
    ds = np.diff(s)
    heated = np.flatnonzero(np.any(p > 0.0, axis=1))
    last = int(heated[-1]) if heated.size else -1  # past it the drums only cool
    for j in range(last + 1):
        # starts at or before station j march on; the later ones wait at their own t0
        act = slice(0, j + 1)
        temp[act] = thermal_step(
            temp[act], p[j][None, :], v[None, :], (ds[j] / v)[None, :], model.brakes
        )[0]
        np.maximum(hottest[act], temp[act], out=hottest[act])
    return _largest_ok(model.grid, hottest < model.brake_limit)


def stop_distance(model: Model, v_kmh, temperature, grade) -> np.ndarray:
    """[m] the emergency stop's total distance from ``v_kmh`` with the drums at
    ``temperature`` [C] on ``grade`` (dz/ds): JTG's reaction distance of the design class,
    the pneumatic lag, and the braking at the faded service-brake deceleration (at most the
    ABS's adhesion) less the grade; inf where it cannot decelerate."""
    from truckgym.envs.vehicle.brakes import fade_factor

    v_kmh = np.asarray(v_kmh, dtype=float)
    v = v_kmh / 3.6  # [m/s]
    react = {float(c): model.sight.reaction_time_for(c) for c in model.jtg_speeds}
    t_react = np.vectorize(lambda c: react[float(c)], otypes=[float])(model.design_class(v_kmh))
    fade = np.asarray(fade_factor(np.asarray(temperature, dtype=float), model.brakes))
    a_brake = np.minimum(model.torque * fade / (model.radius * model.mass), model.a_adhesion)
    a = a_brake + G * np.asarray(grade, dtype=float)  # [m/s^2] net; grade < 0 downhill
    brake = v * v / (2.0 * np.maximum(a, 0.05))  # [m]
    return np.where(a > 0.05, v * t_react + v * model.lag + brake, np.inf)


def stop_limit(model: Model, prof: dict, temperature) -> tuple[np.ndarray, np.ndarray]:
    """[km/h] per station the fastest grid speed whose modelled stop stays within JTG's sight
    distance (inf: every one), and [m] the margin at the station's own limit speed grid."""
    g = _ahead_mean(prof["station"], prof["grade"], 100.0)
    vv = model.grid[None, :]
    cls = model.design_class(model.grid)
    sight = np.array([[model.sight.distance(c, float(gi)) for c in cls] for gi in g])
    dist = stop_distance(
        model,
        np.broadcast_to(vv, sight.shape),
        np.asarray(temperature, dtype=float)[:, None],
        g[:, None],
    )
    ok = dist <= sight
    return _largest_ok(model.grid, ok), sight - dist


def _ahead_mean(s, values, window: float) -> np.ndarray:
    """The mean of ``values`` over the next ``window`` [m] at each station."""
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(s))))
    end = np.minimum(s + window, s[-1])
    c_end = np.interp(end, s, cum)
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (c_end - cum) / (end - s)
    return np.where(end - s > 1e-9, out, values)


def lateral(prof: dict, v_kmh) -> np.ndarray:
    """[m/s^2] the net lateral acceleration ``v^2 |k| - g e_in`` (e_in the cross slope towards
    the curve's inside) at each station for each speed (stations x speeds)."""
    k = np.abs(prof["curvature"])[:, None]
    e_in = (-np.sign(prof["curvature"]) * prof["cross_slope"])[:, None]
    v = np.asarray(v_kmh, dtype=float)[None, :] / 3.6
    return v * v * k - G * e_in


def ltr_gain(model: Model, traces) -> tuple[float, str]:
    """[1/(m/s^2)] |LTR| per m/s^2 of lateral acceleration: the 90th percentile of the drives'
    samples above ``ltr_fit_min_accel``, else the rigid-body value times the roll
    amplification. Returns it and how it was found."""
    p = model.params
    ratios = []
    for tr in traces:
        ay = np.abs(np.asarray(tr["accel_lat"]))
        keep = ay >= p.ltr_fit_min_accel
        ratios.append(np.abs(np.asarray(tr["ltr"]))[keep] / ay[keep])
    r = np.concatenate(ratios) if ratios else np.zeros(0)
    rigid = p.roll_amplification / (model.ssf * G)
    if r.size >= 20:
        return float(max(np.percentile(r, 90.0), 0.5 / (model.ssf * G))), (
            f"fitted on {r.size} drive samples with |a_y| >= {p.ltr_fit_min_accel:g} m/s^2"
        )
    return rigid, (
        f"rigid-body 1/(g T/2h) x {p.roll_amplification:g} (the drive had only "
        f"{r.size} curve samples)"
    )


def station_limits(model: Model, prof: dict, trace: dict, temperature, gain: float) -> dict:
    """Every criterion's limit [km/h] per station, from ``trace`` (a drive, for its seat a_w
    and speed) and the drum ``temperature`` [C] per station."""
    p = model.params
    s = prof["station"]
    grid = model.grid
    out = {"brake": brake_limit(model, prof, temperature)}
    out["stop"], _ = stop_limit(model, prof, temperature)
    a_net = lateral(prof, grid)  # (n, v)
    out["curve"] = _largest_ok(grid, a_net <= model.side_friction(grid)[None, :] * G + 1e-12)
    out["stability"] = _largest_ok(grid, gain * a_net <= p.ltr_design)
    v_drive = np.maximum(on_grid(trace, "speed", s), 0.0)  # [m/s]
    aw = on_grid(trace, "a_w_1s", s)
    aw = np.sqrt(np.maximum(_window_mean(s, aw * aw, p.comfort_window), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(
            v_drive[:, None] > 1.0,
            (grid[None, :] / 3.6 / np.maximum(v_drive[:, None], 1.0)) ** p.comfort_exponent,
            0.0,
        )
    out["comfort"] = _largest_ok(grid, aw[:, None] * scale < model.comfort_limit)
    return out


def _window_mean(s, values, window: float) -> np.ndarray:
    cum = np.concatenate(([0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(s))))
    a = np.maximum(s - 0.5 * window, s[0])
    b = np.minimum(s + 0.5 * window, s[-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        out = (np.interp(b, s, cum) - np.interp(a, s, cum)) / (b - a)
    return np.where(b - a > 1e-9, out, values)


def advise(model: Model, prof: dict, limits: dict) -> dict:
    """The advised speed per station: the lowest limit, its binding name, and the sign
    (floored to the step), led and merged into segments."""
    p = model.params
    low = np.min(np.vstack([limits[c] for c in CRITERIA]), axis=0)
    limit = np.minimum(low, model.cap)
    binding = binding_criterion(limits, model.cap)
    unsafe = low < p.min_sign_speed
    sign = sign_floor(limit, p.sign_step, p.min_sign_speed, model.cap)
    led, led_b = lead_signs(prof["station"], sign, p.sign_deceleration, binding)
    segs = merge_segments(prof["station"], led, led_b, p.min_segment_length)
    return {"limit": limit, "binding": binding, "advised": sign, "unsafe": unsafe, "segments": segs}


def per_station(segments, stations) -> tuple[np.ndarray, np.ndarray]:
    """The sign [km/h] and its binding name at each station."""
    v = np.array([signs_at(segments, float(x)) for x in stations])
    b = np.array(
        [next((g.binding for g in segments if x < g.end), segments[-1].binding) for x in stations],
        dtype=object,
    )
    return v, b


def min_segments(a, b) -> list[Segment]:
    """``b``'s segments where each is no faster than ``a`` anywhere along it (a station grid
    of ``a`` and ``b`` break points; the lower value and its binding win)."""
    cuts = sorted({g.start for g in a} | {g.start for g in b} | {a[-1].end})
    out: list[Segment] = []
    for x0, x1 in itertools.pairwise(cuts):
        m = 0.5 * (x0 + x1)
        ga = next(g for g in a if m < g.end or g is a[-1])
        gb = next(g for g in b if m < g.end or g is b[-1])
        g = ga if ga.sign < gb.sign else gb
        if out and out[-1].sign == g.sign and out[-1].binding == g.binding:
            out[-1] = replace(out[-1], end=x1)
        else:
            out.append(Segment(x0, x1, g.sign, g.binding))
    return out


# ----------------------------------------------------------------------------- verification
def violations(model: Model, prof: dict, segments, result: dict, stops: list[dict]) -> list:
    """What the sign-obeying drive violated: ``(criterion, station [m], text)``."""
    from truckgym.eval.criteria import default_limits

    lim = default_limits()
    out = []
    st, v, t = result["station"], result["speed"], result["brake_temperature"]
    hot = np.flatnonzero(t >= model.brake_limit)
    if hot.size or result["reason"] == "brake_failure":
        x = float(st[hot[0]]) if hot.size else result["end_station"]
        out.append(
            (
                "brake",
                x,
                f"hottest drum {result['max_brake_temperature']:.0f} C "
                f">= {model.brake_limit:g} C from {x:.0f} m",
            )
        )
    over = 3.6 * v - allowed_speed(segments, st, model.params.sign_deceleration)
    if over.size and (over.max() > lim.speed_hold or result["reason"] == "runaway"):
        k = int(np.argmax(over))
        out.append(("runaway", float(st[k]), f"{over[k]:.1f} km/h over the sign at {st[k]:.0f} m"))
    bad_ltr = np.flatnonzero(np.abs(result["ltr"]) >= model.ltr_limit)
    if bad_ltr.size or result["reason"] in ("rollover", "lane_departure"):
        x = float(st[bad_ltr[0]]) if bad_ltr.size else result["end_station"]
        out.append(
            ("stability", x, f"{result['reason']} / |LTR| {result['max_ltr']:.2f} at {x:.0f} m")
        )
    if not result["completed"] and result["reason"] not in (
        "brake_failure",
        "runaway",
        "rollover",
        "lane_departure",
    ):
        out.append(("invalid", result["end_station"], f"the drive ended {result['reason']}"))
    for r in stops:
        s = r.get("stop")
        if not s:
            out.append(("stop", float(r["stop_at"]), f"no stop ran ({r['reason']})"))
            continue
        if s["outcome"] != "stopped" or s["margin"] < 0.0:
            out.append(
                (
                    "stop",
                    float(r["stop_at"]),
                    f"stop {s['outcome']}, overran JTG's {s['sight_distance']:.0f} m by "
                    f"{-s['margin']:.1f} m",
                )
            )
    return out


def allowed_speed(segments, stations, deceleration: float) -> np.ndarray:
    """[km/h] the speed a sign-obeying truck may have at ``stations`` [m]: the sign, except
    after a lower sign, where it slows from the previous one at ``deceleration`` [m/s^2]:
    ``max(sign, sqrt(v_prev^2 - 2 a (x - start)))``."""
    out = []
    for x in np.asarray(stations, dtype=float):
        k = next((i for i, g in enumerate(segments) if x < g.end), len(segments) - 1)
        v = segments[k].sign
        if k > 0 and segments[k - 1].sign > v:
            prev = segments[k - 1].sign / 3.6  # [m/s]
            left = prev * prev - 2.0 * deceleration * max(x - segments[k].start, 0.0)
            v = max(v, 3.6 * math.sqrt(max(left, 0.0)))
        out.append(v)
    return np.array(out)


def lower(model: Model, prof: dict, segments, found) -> tuple[list[Segment], list[str]]:
    """One sign step off the segments each violation concerns: a brake violation the segments
    from the top of its descent (the highest point before it) to it; the others their own."""
    p = model.params
    segs = list(segments)
    notes = []
    hit: set[int] = set()
    for crit, x, _ in found:
        if crit == "invalid":
            continue
        if crit == "brake":
            s, z = prof["station"], prof["z"]
            up = s <= x
            top = float(s[up][np.argmax(z[up])]) if up.any() else 0.0
            idx = [i for i, g in enumerate(segs) if g.end > top and g.start <= x]
        else:
            idx = [next((i for i, g in enumerate(segs) if x < g.end), len(segs) - 1)]
        hit.update(idx)
    for i in sorted(hit):
        g = segs[i]
        new = g.sign - p.sign_step
        if new < p.min_sign_speed:
            notes.append(
                f"{g.start:.0f}-{g.end:.0f} m is at the slowest sign "
                f"{p.min_sign_speed:g} km/h already: not lowered"
            )
            continue
        segs[i] = Segment(g.start, g.end, new, g.binding)
        notes.append(f"{g.start:.0f}-{g.end:.0f} m lowered {g.sign:g} -> {new:g} km/h")
    return segs, notes


def stop_stations(model: Model, prof: dict, segments, temperature, n: int) -> list[float]:
    """[m] up to ``n`` stations for the simulated emergency stops: the smallest modelled stop
    margins at the signed speeds with the drums at ``temperature`` [C], one per segment, the
    road's first and last 100 m left out."""
    if n <= 0:
        return []
    s = prof["station"]
    v, _ = per_station(segments, s)
    g = _ahead_mean(s, prof["grade"], 100.0)
    cls = model.design_class(v)
    sight = np.array([model.sight.distance(c, float(gi)) for c, gi in zip(cls, g, strict=True)])
    margin = sight - stop_distance(model, v, temperature, g)
    # prefer hot drums on a descent: rank by margin, ties to the hotter drum
    order = np.lexsort((-np.asarray(temperature, dtype=float), margin))
    out: list[float] = []
    used: set[int] = set()
    for k in order:
        if s[k] < 100.0 or s[k] > s[-1] - max(100.0, sight[k] + 50.0):
            continue
        seg = next(i for i, x in enumerate(segments) if s[k] < x.end or x is segments[-1])
        if seg in used:
            continue
        used.add(seg)
        out.append(float(s[k]))
        if len(out) >= n:
            break
    return out


# ----------------------------------------------------------------------------- outputs
def plot(path: Path, prof: dict, segments, columns: dict, title: str) -> Path:
    """Elevation and curvature above; advised speed, signs and drum temperature below."""
    plt = rp.pyplot()
    s_km = prof["station"] / 1000.0
    fig, (ax1, ax2) = plt.subplots(
        2, 1, figsize=(11, 7), sharex=True, gridspec_kw={"height_ratios": [1, 1.4]}
    )
    ax1.plot(s_km, prof["z"], color="k", lw=1.5, label="elevation")
    ax1.set_ylabel("elevation [m]")
    ax1b = ax1.twinx()
    ax1b.plot(s_km, 1000.0 * prof["curvature"], color="tab:purple", lw=1.0, label="curvature")
    ax1b.set_ylabel("curvature [1/km]", color="tab:purple")
    ax1.set_title(title, fontsize=10)
    ax1.grid(alpha=0.3)
    ax2.plot(s_km, columns["limit_kmh"], color="0.6", lw=0.8, label="lowest limit (unrounded)")
    ax2.plot(
        s_km,
        columns["drive_speed_kmh"],
        color="tab:blue",
        lw=1.0,
        alpha=0.8,
        label=f"drive ({columns['drive_name']})",
    )
    if columns.get("verify_speed_kmh") is not None:
        ax2.plot(
            s_km,
            columns["verify_speed_kmh"],
            color="tab:green",
            lw=1.0,
            label="verification drive (signs obeyed)",
        )
    xs = [g.start / 1000.0 for g in segments] + [segments[-1].end / 1000.0]
    ys = [g.sign for g in segments] + [segments[-1].sign]
    ax2.step(xs, ys, where="post", color="tab:red", lw=2.0, label="signed limit")
    for g in segments:
        ax2.annotate(
            f"{g.sign:.0f}",
            (g.start / 1000.0, g.sign),
            xytext=(0, 10),
            textcoords="offset points",
            ha="center",
            fontsize=8,
            fontweight="bold",
            bbox={"boxstyle": "circle", "fc": "white", "ec": "red", "lw": 1.5},
        )
        ax2.text(
            0.5 * (g.start + g.end) / 1000.0,
            3.0,
            g.binding,
            ha="center",
            fontsize=7,
            rotation=90,
            va="bottom",
            color="0.3",
        )
    ax2.set_ylabel("speed [km/h]")
    ax2.set_xlabel("station [km]")
    ax2.set_ylim(0, max(ys) + 25)
    ax2.grid(alpha=0.3)
    ax2b = ax2.twinx()
    ax2b.plot(
        s_km,
        columns["drive_brake_temperature_c"],
        color="tab:orange",
        lw=1.0,
        ls="--",
        label="drum T, drive",
    )
    if columns.get("verify_brake_temperature_c") is not None:
        ax2b.plot(
            s_km,
            columns["verify_brake_temperature_c"],
            color="tab:orange",
            lw=1.5,
            label="drum T, verification",
        )
    ax2b.axhline(columns["brake_limit"], color="tab:orange", lw=0.8, ls=":")
    ax2b.set_ylabel("hottest drum [C]", color="tab:orange")
    ax2b.set_ylim(
        0,
        max(
            columns["brake_limit"] * 1.3, 1.1 * float(np.max(columns["drive_brake_temperature_c"]))
        ),
    )
    h1, l1 = ax2.get_legend_handles_labels()
    h2, l2 = ax2b.get_legend_handles_labels()
    ax2.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper right", ncol=2)
    fig.tight_layout()
    return rp.save(fig, path)


_ELLIPSOIDS = {
    "WGS84": (6378137.0, 1 / 298.257223563),
    "GRS80": (6378137.0, 1 / 298.257222101),
    "CGCS2000": (6378137.0, 1 / 298.257222101),
}


def _proj_terms(text: str) -> dict:
    terms = {}
    for tok in re.findall(r"\+(\w+)(?:=(\S+))?", text):
        terms[tok[0]] = tok[1] if tok[1] else True
    return terms


def geo_transform(geo_reference: str):
    """A function ``(x, y) -> (lon, lat)`` [deg] from the file's projected coordinates to
    WGS 84, or ``(None, reason)``: pyproj if installed (any CRS), else PROJ strings of
    ``+proj=utm`` / ``+proj=tmerc`` / ``+proj=longlat`` on WGS 84, GRS 80 or CGCS2000 (an inverse
    transverse Mercator; CGCS2000 is taken as WGS 84, within a few cm)."""
    text = (geo_reference or "").strip()
    if not text:
        return None, "the road file has no geo-reference (OpenDRIVE <geoReference>)"
    try:
        import pyproj

        t = pyproj.Transformer.from_crs(
            pyproj.CRS.from_user_input(text), "EPSG:4326", always_xy=True
        )
        return (lambda x, y: t.transform(x, y)), ""
    except ImportError:
        pass
    except Exception as exc:  # pyproj could not read it
        return None, f"the geo-reference {text!r} is not a CRS pyproj reads ({exc})"
    t = _proj_terms(text)
    proj = t.get("proj")
    ell = str(t.get("ellps", t.get("datum", "WGS84"))).upper()
    if ell not in _ELLIPSOIDS:
        return None, (
            f"the geo-reference's ellipsoid {ell!r} is not one of "
            f"{tuple(_ELLIPSOIDS)} (install pyproj for any CRS)"
        )
    a, f = _ELLIPSOIDS[ell]
    if proj in ("longlat", "latlong", "lonlat"):
        return (lambda x, y: (np.asarray(x), np.asarray(y))), ""
    if proj == "utm":
        try:
            zone = int(t["zone"])
        except (KeyError, ValueError):
            return None, f"the geo-reference {text!r} names no UTM zone"
        lon0, k0, x0, y0 = 6.0 * zone - 183.0, 0.9996, 500000.0, 10000000.0 if "south" in t else 0.0
        lat0 = 0.0
    elif proj == "tmerc":
        lon0, lat0 = float(t.get("lon_0", 0.0)), float(t.get("lat_0", 0.0))
        k0 = float(t.get("k_0", t.get("k", 1.0)))
        x0, y0 = float(t.get("x_0", 0.0)), float(t.get("y_0", 0.0))
    else:
        return None, (
            f"the geo-reference's projection {proj!r} is not utm, tmerc or longlat "
            "(install pyproj for any CRS)"
        )
    return (
        lambda x, y: _inverse_tmerc(
            np.asarray(x, float), np.asarray(y, float), a, f, lon0, lat0, k0, x0, y0
        )
    ), ""


def _meridian(phi, a, e2):
    """[m] the meridian arc from the equator to latitude ``phi`` [rad] (Snyder 3-21)."""
    e4, e6 = e2 * e2, e2 * e2 * e2
    return a * (
        (1 - e2 / 4 - 3 * e4 / 64 - 5 * e6 / 256) * phi
        - (3 * e2 / 8 + 3 * e4 / 32 + 45 * e6 / 1024) * np.sin(2 * phi)
        + (15 * e4 / 256 + 45 * e6 / 1024) * np.sin(4 * phi)
        - (35 * e6 / 3072) * np.sin(6 * phi)
    )


def _inverse_tmerc(x, y, a, f, lon0, lat0, k0, x0, y0):
    """Inverse transverse Mercator (Snyder, Map Projections - A Working Manual, USGS PP 1395,
    eqs. 8-18 to 8-25): projected (x, y) [m] to (lon, lat) [deg]; mm-level within a zone."""
    e2 = f * (2 - f)
    ep2 = e2 / (1 - e2)
    m = _meridian(math.radians(lat0), a, e2) + (y - y0) / k0
    mu = m / (a * (1 - e2 / 4 - 3 * e2 * e2 / 64 - 5 * e2**3 / 256))
    e1 = (1 - math.sqrt(1 - e2)) / (1 + math.sqrt(1 - e2))
    phi1 = (
        mu
        + (3 * e1 / 2 - 27 * e1**3 / 32) * np.sin(2 * mu)
        + (21 * e1**2 / 16 - 55 * e1**4 / 32) * np.sin(4 * mu)
        + (151 * e1**3 / 96) * np.sin(6 * mu)
        + (1097 * e1**4 / 512) * np.sin(8 * mu)
    )
    c1 = ep2 * np.cos(phi1) ** 2
    t1 = np.tan(phi1) ** 2
    n1 = a / np.sqrt(1 - e2 * np.sin(phi1) ** 2)
    r1 = a * (1 - e2) / (1 - e2 * np.sin(phi1) ** 2) ** 1.5
    d = (x - x0) / (n1 * k0)
    lat = phi1 - (n1 * np.tan(phi1) / r1) * (
        d**2 / 2
        - (5 + 3 * t1 + 10 * c1 - 4 * c1**2 - 9 * ep2) * d**4 / 24
        + (61 + 90 * t1 + 298 * c1 + 45 * t1**2 - 252 * ep2 - 3 * c1**2) * d**6 / 720
    )
    lon = (
        d
        - (1 + 2 * t1 + c1) * d**3 / 6
        + (5 - 2 * c1 + 28 * t1 - 3 * c1**2 + 8 * ep2 + 24 * t1**2) * d**5 / 120
    ) / np.cos(phi1)
    return lon0 + np.degrees(lon), np.degrees(lat)


def write_geojson(path: Path, prof: dict, segments, placement) -> tuple[Path | None, str]:
    """A GeoJSON FeatureCollection (RFC 7946, WGS 84 lon/lat): one LineString per signed
    segment with ``speed_limit_kmh`` and ``binding`` as properties, and a Point per sign.
    ``(None, reason)`` when the road has no usable geo-reference."""
    if placement is None:
        return None, "the road has no placement in a source file (no geo-reference)"
    fn, why = geo_transform(placement.geo_reference)
    if fn is None:
        return None, why
    wx, wy, _ = placement.to_world(prof["x"], prof["y"])
    lon, lat = fn(np.asarray(wx), np.asarray(wy))
    lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
    if not (np.all(np.isfinite(lon)) and np.all(np.abs(lat) <= 90.0)):
        return None, "the geo-reference maps the road outside WGS 84's range"
    s = prof["station"]
    feats = []
    for i, g in enumerate(segments):
        keep = (s >= g.start - 1e-9) & (s <= g.end + 1e-9)
        coords = [
            [round(float(a), 8), round(float(b), 8)]
            for a, b in zip(lon[keep], lat[keep], strict=True)
        ]
        if len(coords) < 2:
            k = int(np.searchsorted(s, g.start))
            coords = [
                [float(lon[max(k - 1, 0)]), float(lat[max(k - 1, 0)])],
                [float(lon[min(k, len(s) - 1)]), float(lat[min(k, len(s) - 1)])],
            ]
        props = {
            "segment": i + 1,
            "speed_limit_kmh": g.sign,
            "binding": g.binding,
            "start_station_m": round(g.start, 2),
            "end_station_m": round(g.end, 2),
        }
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": props,
            }
        )
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": coords[0]},
                "properties": {"sign": f"truck speed limit {g.sign:.0f} km/h", **props},
            }
        )
    doc = {"type": "FeatureCollection", "features": feats}
    path.write_text(json.dumps(doc, indent=1))
    return path, ""


# ----------------------------------------------------------------------------- command
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--road", required=True, help="the road: an OpenDRIVE .xodr or a design-profile .csv"
    )
    parser.add_argument(
        "--route", default=None, help="OpenDRIVE road ids driven in order, comma-separated"
    )
    parser.add_argument("--road-id", default=None, help="OpenDRIVE road id (default: the only)")
    parser.add_argument(
        "--lane",
        type=int,
        default=None,
        help="OpenDRIVE lane id (default: the outermost driving lane)",
    )
    parser.add_argument(
        "--vehicle", default=DEFAULT_VEHICLE, help="vehicle preset or TOML (default %(default)s)"
    )
    parser.add_argument(
        "--payload",
        type=float,
        default=1.0,
        help="fraction of the rated payload, 0-1.5 (default 1)",
    )
    parser.add_argument(
        "--controller",
        default="ppo",
        help="the drive: ppo (reference policy, default), gsrs or model "
        "(the planner), cruise:<km/h>, jtg, module:Class",
    )
    parser.add_argument(
        "--cross-check",
        default="gsrs",
        help="a second drive for comparison (default gsrs, the model-based "
        "planner; 'none' for none)",
    )
    parser.add_argument(
        "--roughness-class", default="B", help="ISO 8608 class A-H or 'smooth' (default B)"
    )
    parser.add_argument(
        "--adhesion", default="dry_asphalt", help="surface condition name or theta in (0, 1.2]"
    )
    parser.add_argument(
        "--design-speed",
        type=float,
        default=None,
        help="road design speed [km/h] (default: the road file's or derived)",
    )
    parser.add_argument("--tire-model", default="lugre", help="lugre (default) or another")
    parser.add_argument("--seed", type=int, default=0, help="env seed (roughness, start)")
    parser.add_argument(
        "--no-abs",
        dest="anti_lock",
        action="store_false",
        help="service brakes without ABS (default with)",
    )
    parser.add_argument(
        "--max-iterations",
        type=int,
        default=None,
        help="verification drives at most (default the asset's)",
    )
    parser.add_argument(
        "--stop-checks",
        type=int,
        default=None,
        help="simulated emergency stops per verification (default the asset's)",
    )
    parser.add_argument(
        "--no-verify",
        dest="verify",
        action="store_false",
        help="skip the drive at the signed limits",
    )
    parser.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="local worker processes (default: the CPUs available)",
    )
    parser.add_argument("--out", default="out/speed-profile", help="output directory")


def _check_args(vehicle, payload, controller, cross_check, seed, jobs):
    from truckgym.envs.vehicle.config import VehicleConfig

    scalar_in_range("payload", payload, 0.0, 1.5)
    try:
        cfg = VehicleConfig.coerce(vehicle, payload)
    except (TypeError, ValueError, FileNotFoundError) as exc:
        raise ValueError(f"vehicle {vehicle!r}: {exc}") from exc
    for name, spec in (("controller", controller), ("cross_check", cross_check)):
        if spec in (None, "none") and name == "cross_check":
            continue
        if not isinstance(spec, str) or not spec.strip() or spec == "signs":
            raise ValueError(
                f"{name} must be a controller spec (ppo, gsrs, model, "
                f"cruise:<km/h>, module:Class), got {spec!r}"
            )
        try:
            make_drive_controller(spec)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from exc
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if jobs is not None and (isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1):
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    return cfg


def run(
    road,
    *,
    route=None,
    road_id=None,
    lane=None,
    vehicle: str = DEFAULT_VEHICLE,
    payload: float = 1.0,
    controller: str = "ppo",
    cross_check: str | None = "gsrs",
    roughness_class: str | None = "B",
    adhesion="dry_asphalt",
    design_speed: float | None = None,
    tire_model: str = "lugre",
    seed: int = 0,
    anti_lock: bool = True,
    max_iterations: int | None = None,
    stop_checks: int | None = None,
    verify: bool = True,
    jobs: int | None = None,
    out: str = "out/speed-profile",
    params: SignParams | None = None,
) -> dict:
    """The speed-limit profile of ``road`` (module notes); writes the CSVs, the figure, the
    GeoJSON (or says why not) and ``report.md`` to ``out``. Returns the segments, the station
    columns, the verification outcome, the paths and the wall and CPU times [s]."""
    from truckgym.eval.backend import run_tasks
    from truckgym.eval.tables import SlopeRule

    t_wall, t_cpu = time.perf_counter(), time.process_time()
    if roughness_class == "smooth":
        roughness_class = None
    cross_check = None if cross_check in (None, "none", "") else cross_check
    cfg = _check_args(vehicle, payload, controller, cross_check, seed, jobs)
    p = params or SignParams.from_asset()
    overrides = {}
    if max_iterations is not None:
        overrides["max_iterations"] = max_iterations
    if stop_checks is not None:
        overrides["stop_checks"] = stop_checks
    if overrides:
        for k, v in overrides.items():
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{k} must be an integer >= 0, got {v!r}")
        p = replace(p, **overrides)
    spec = load_road(
        road,
        route=route,
        road_id=road_id,
        lane=lane,
        roughness_class=roughness_class,
        adhesion=adhesion,
        design_speed=design_speed,
    )
    from truckgym.envs.roads.surface import theta_of

    cap = p.max_sign_speed
    if p.cap_at_design_speed:
        cap = min(cap, float(spec.design_speed))
    cap = float(sign_floor(cap, p.sign_step, p.min_sign_speed, p.max_sign_speed))
    model = Model(
        cfg,
        p,
        cap,
        SlopeRule.named("extremely uncomfortable").comfort_limit,
        float(theta_of(spec.surface)),
    )
    prof = road_profile(spec, p.station_step)
    out_path = rp.out_dir(out)
    s = prof["station"]
    log.info(
        "road %s: %.0f m, drop %.0f m, design speed %g km/h; vehicle %s at payload %g",
        Path(road).name,
        spec.length,
        float(prof["z"][0] - prof["z"].min()),
        spec.design_speed,
        cfg.name,
        payload,
    )

    # --- the drives: the controller and the cross-check, in parallel
    max_time = 2.0 * spec.length / (p.min_sign_speed / 3.6) + 60.0  # [s]
    base = DriveTask(
        spec,
        controller,
        vehicle,
        float(payload),
        seed,
        anti_lock,
        min(p.initial_speed, cap),
        tire_model,
        max_time=max_time,
    )
    tasks = [replace(base, label="controller")]
    if cross_check is not None:
        tasks.append(replace(base, controller=cross_check, label="cross-check"))
    results = run_tasks(drive, tasks, jobs=jobs, desc="drives (controller, cross-check)")
    cpu_tasks = sum(r["cpu_time"] for r in results)
    primary, check = results[0], (results[1] if len(results) > 1 else None)

    def sound(r) -> str:
        """'' if the drive is one a sign can build on, else why not."""
        if not r["completed"]:
            return f"did not complete the road ({r['reason']} at {r['end_station']:.0f} m)"
        if r["max_brake_temperature"] >= model.brake_limit:
            return (
                f"overheated its brakes ({r['max_brake_temperature']:.0f} C >= "
                f"{model.brake_limit:g} C)"
            )
        if r["max_ltr"] >= model.ltr_limit:
            return f"lifted a wheel (|LTR| {r['max_ltr']:.2f})"
        return ""

    why = sound(primary)
    choice = (
        f"`{controller}` drove the road to its end within the brake and stability limits; "
        "its drive sets the drum state, seat vibration and load transfer the limits use"
    )
    if why:
        if check is not None and not sound(check):
            choice = (
                f"`{controller}` {why}, so the cross-check `{cross_check}` (which did "
                "not) sets the drive the limits use"
            )
            primary, check = check, primary
        else:
            choice = f"`{controller}` {why} and no other drive did better; the limits use it"
    log.info("drive: %s", choice)

    # --- limits from the drive; then the drum state at the signs, until the signs settle
    gain, gain_text = ltr_gain(model, [r for r in results if r["station"].size])
    temp_drive = on_grid(primary, "brake_temperature", s)
    temp = temp_drive.copy()
    limits = station_limits(model, prof, primary, temp, gain)
    adv = advise(model, prof, limits)
    segments = adv["segments"]
    t_sign = temp_drive
    for _ in range(10):
        sign_v, _ = per_station(segments, s)
        t_sign = model.march(s, prof["grade"], temp_drive[0], sign_v)
        new_temp = np.maximum(temp_drive, t_sign)
        if np.allclose(new_temp, temp, atol=0.5):
            break
        temp = new_temp
        limits = station_limits(model, prof, primary, temp, gain)
        adv = advise(model, prof, limits)
        segments = min_segments(segments, adv["segments"])
    check_segs = None
    if check is not None:
        t_check = np.maximum(on_grid(check, "brake_temperature", s), t_sign)
        check_segs = advise(model, prof, station_limits(model, prof, check, t_check, gain))[
            "segments"
        ]

    # --- verification: the signs obeyed, emergency stops where most critical; lower, repeat
    lowered = dict.fromkeys(range(len(segments)), 0)
    history, verified, stops, vres = [], None, [], None
    iterations = p.max_iterations if verify else 0
    for it in range(iterations):
        sign_tuple = tuple((g.start, g.end, g.sign) for g in segments)
        at = stop_stations(model, prof, segments, temp, p.stop_checks)
        vtask = replace(
            base,
            controller="signs",
            signs=sign_tuple,
            initial_speed=min(segments[0].sign, p.initial_speed * 2),
            label=f"verification {it + 1}",
        )
        stasks = [
            replace(
                vtask,
                stop_at=x,
                label=f"stop at {x:.0f} m",
                stop_design_speed=float(model.design_class(signs_at(segments, x))),
            )
            for x in at
        ]
        res = run_tasks(
            drive,
            [vtask, *stasks],
            jobs=jobs,
            desc=f"verification {it + 1} (drive + {len(stasks)} stops)",
        )
        cpu_tasks += sum(r["cpu_time"] for r in res)
        vres, stops = res[0], res[1:]
        found = violations(model, prof, segments, vres, stops)
        history.append(
            {
                "iteration": it + 1,
                "signs": [g.sign for g in segments],
                "violations": found,
                "stops": [(r["stop_at"], r["stop"]) for r in stops],
            }
        )
        log.info(
            "verification %d: %s", it + 1, "; ".join(f[2] for f in found) or "no criterion violated"
        )
        if not found:
            verified = True
            break
        if any(f[0] == "invalid" for f in found):
            verified = False
            break
        new, notes = lower(model, prof, segments, found)
        history[-1]["notes"] = notes
        if [g.sign for g in new] == [g.sign for g in segments]:
            verified = False
            break
        for i, (a, b) in enumerate(zip(segments, new, strict=True)):
            if b.sign < a.sign:
                lowered[i] += 1
        segments = new
        verified = False
    # the verification's drum temperature, where the signs were driven
    if vres is not None and not verified and history and history[-1].get("notes"):
        log.warning(
            "the signs were lowered after the last verification drive and are not "
            "verified again (max_iterations %d)",
            p.max_iterations,
        )

    # --- outputs
    sign_v, sign_b = per_station(segments, s)
    cols = {
        "station_m": s,
        "x_m": prof["x"],
        "y_m": prof["y"],
        "elevation_m": prof["z"],
        "grade": prof["grade"],
        "curvature_1pm": prof["curvature"],
        "cross_slope": prof["cross_slope"],
        "drive_speed_kmh": 3.6 * on_grid(primary, "speed", s),
        "drive_brake_temperature_c": temp_drive,
        "drive_ltr": on_grid(primary, "ltr", s),
        **{f"limit_{c}_kmh": np.minimum(limits[c], cap) for c in CRITERIA},
        "cap_kmh": np.full(len(s), cap),
        "limit_kmh": adv["limit"],
        "binding": adv["binding"],
        "advised_kmh": adv["advised"],
        "sign_kmh": sign_v,
        "sign_binding": sign_b,
        "cross_check_speed_kmh": 3.6 * on_grid(check, "speed", s) if check else np.zeros(len(s)),
        "cross_check_brake_temperature_c": (
            on_grid(check, "brake_temperature", s) if check else np.zeros(len(s))
        ),
        "verify_speed_kmh": 3.6 * on_grid(vres, "speed", s) if vres else np.zeros(len(s)),
        "verify_brake_temperature_c": (
            on_grid(vres, "brake_temperature", s) if vres else np.zeros(len(s))
        ),
    }
    rows = [
        {k: (cols[k][i] if np.ndim(cols[k]) else cols[k]) for k in STATION_COLUMNS}
        for i in range(len(s))
    ]
    for r in rows:
        for k, v in r.items():
            if isinstance(v, float | np.floating) and not math.isfinite(v):
                r[k] = cap if k.startswith("limit_") else 0.0
    csv_path = rp.write_csv(out_path / "speed_profile.csv", rows, STATION_COLUMNS)
    seg_rows = segment_rows(model, prof, segments, adv, check_segs, vres, stops, lowered, history)
    seg_path = rp.write_csv(out_path / "speed_signs.csv", seg_rows, SEGMENT_COLUMNS)
    title = (
        f"{Path(road).name}: {cfg.name}, payload {payload:g}; drive {primary['controller']}"
        f"; signs every >= {p.min_segment_length:g} m in {p.sign_step:g} km/h steps"
    )
    fig_cols = {
        **cols,
        "drive_name": primary["controller"],
        "brake_limit": model.brake_limit,
        "verify_speed_kmh": cols["verify_speed_kmh"] if vres else None,
        "verify_brake_temperature_c": (cols["verify_brake_temperature_c"] if vres else None),
    }
    fig_path = plot(out_path / "speed_profile.png", prof, segments, fig_cols, title)
    geo_path, geo_why = write_geojson(
        out_path / "speed_profile.geojson", prof, segments, spec.placement
    )
    if geo_path is None:
        log.warning("no GeoJSON: %s", geo_why)
    wall = time.perf_counter() - t_wall
    cpu = time.process_time() - t_cpu + cpu_tasks
    result = {
        "spec": spec,
        "segments": segments,
        "rows": rows,
        "segment_rows": seg_rows,
        "choice": choice,
        "ltr_gain": gain,
        "ltr_gain_text": gain_text,
        "drives": results,
        "verification": vres,
        "stops": stops,
        "history": history,
        "verified": verified,
        "csv": csv_path,
        "signs_csv": seg_path,
        "figure": fig_path,
        "geojson": geo_path,
        "geojson_reason": geo_why,
        "wall_time_s": wall,
        "cpu_time_s": cpu,
        "cross_check_segments": check_segs,
        "params": p,
        "cap": cap,
    }
    result["report"] = write_report(out_path / "report.md", road, cfg, payload, result)
    log.info(
        "speed profile: %d signed segments, verification %s; %.0f s wall, %.0f s CPU; %s",
        len(segments),
        {True: "passed", False: "FAILED", None: "not run"}[verified],
        wall,
        cpu,
        out_path,
    )
    return result


def segment_rows(model, prof, segments, adv, check_segs, vres, stops, lowered, history):
    """One row per signed segment (``SEGMENT_COLUMNS``)."""
    s = prof["station"]
    found = history[-1]["violations"] if history else []
    rows = []
    for i, g in enumerate(segments):
        keep = (
            (s >= g.start - 1e-9) & (s < g.end - 1e-9)
            if i < len(segments) - 1
            else (s >= g.start - 1e-9)
        )
        if not keep.any():
            keep = np.abs(s - g.start) == np.min(np.abs(s - g.start))
        k = np.abs(prof["curvature"][keep])
        row = {
            "segment": i + 1,
            "start_m": g.start,
            "end_m": g.end,
            "length_m": g.length,
            "sign_kmh": g.sign,
            "binding": g.binding,
            "advised_min_kmh": float(np.min(adv["advised"][keep])),
            "cross_check_kmh": (
                min(x.sign for x in check_segs if x.end > g.start and x.start < g.end)
                if check_segs
                else 0.0
            ),
            "lowered_steps": lowered.get(i, 0),
            "mean_grade": float(
                (prof["z"][keep][-1] - prof["z"][keep][0]) / max(s[keep][-1] - s[keep][0], 1e-9)
            ),
            "min_radius_m": float(1.0 / k.max()) if k.max() > 1e-6 else 0.0,
        }
        if vres is not None and vres["station"].size:
            st = vres["station"]
            m = (st >= g.start) & (st < g.end)
            if m.any():
                over = 3.6 * vres["speed"][m] - allowed_speed(
                    segments, st[m], model.params.sign_deceleration
                )
                row.update(
                    {
                        "verify_max_speed_kmh": float(3.6 * vres["speed"][m].max()),
                        "verify_max_overspeed_kmh": float(max(over.max(), 0.0)),
                        "verify_max_brake_temperature_c": float(vres["brake_temperature"][m].max()),
                        "verify_max_ltr": float(np.abs(vres["ltr"][m]).max()),
                    }
                )
        for r in stops:
            if g.start <= r["stop_at"] < g.end:
                row["stop_station_m"] = r["stop_at"]
                row["stop_margin_m"] = float(r["stop"]["margin"]) if r["stop"] else -1e9
        v = [f[2] for f in found if g.start <= f[1] < g.end or (f[0] == "invalid")]
        row["violations"] = "; ".join(v)
        row["ok"] = not v if vres is not None else None
        for key in SEGMENT_COLUMNS:
            row.setdefault(key, 0.0 if key not in ("ok", "violations") else "")
        rows.append(row)
    return rows


def write_report(path: Path, road, cfg, payload, res: dict) -> Path:
    """``report.md``: the choice of drive, the signs, the verification, the times."""
    p = res["params"]
    lines = [
        f"# Truck speed-limit profile: {Path(road).name}",
        "",
        f"Vehicle {cfg.name}, payload {payload:g} ({cfg.gross_mass / 1000:.1f} t); "
        f"cap {res['cap']:g} km/h; sign step {p.sign_step:g} km/h; segments >= "
        f"{p.min_segment_length:g} m.",
        "",
        f"Drive: {res['choice']}.",
        "",
        f"LTR per m/s^2: {res['ltr_gain']:.3f} ({res['ltr_gain_text']}).",
        "",
        rp.md_table(
            (
                "segment",
                "from [m]",
                "to [m]",
                "sign [km/h]",
                "binding",
                "cross-check [km/h]",
                "verify max T [C]",
                "verify max |LTR|",
                "stop margin [m]",
                "ok",
            ),
            [
                (
                    r["segment"],
                    f"{r['start_m']:.0f}",
                    f"{r['end_m']:.0f}",
                    f"{r['sign_kmh']:.0f}",
                    r["binding"],
                    f"{r['cross_check_kmh']:.0f}",
                    f"{r['verify_max_brake_temperature_c']:.0f}",
                    f"{r['verify_max_ltr']:.2f}",
                    f"{r['stop_margin_m']:.1f}" if r["stop_station_m"] else "-",
                    {True: "yes", False: "NO", None: "-"}[r["ok"]] if r["ok"] != "" else "-",
                )
                for r in res["segment_rows"]
            ],
        ),
        "",
    ]
    for h in res["history"]:
        lines.append(
            f"- verification {h['iteration']}: signs {h['signs']}; "
            + ("; ".join(v[2] for v in h["violations"]) or "no criterion violated")
            + ("; " + "; ".join(h.get("notes", [])) if h.get("notes") else "")
        )
    lines += [
        "",
        f"Verified: {res['verified']}.",
        "",
        f"GeoJSON: {res['geojson'] or 'not written: ' + res['geojson_reason']}.",
        "",
        f"Run time: {res['wall_time_s']:.0f} s wall, {res['cpu_time_s']:.0f} s CPU "
        "(this process and the drives' workers).",
        "",
    ]
    path.write_text("\n".join(lines))
    return path


__all__ = [
    "BINDING",
    "CRITERIA",
    "SEGMENT_COLUMNS",
    "STATION_COLUMNS",
    "DriveTask",
    "Model",
    "Segment",
    "SignController",
    "SignParams",
    "add_arguments",
    "binding_criterion",
    "drive",
    "geo_transform",
    "lead_signs",
    "load_road",
    "merge_segments",
    "run",
    "sign_floor",
    "signs_at",
    "write_geojson",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
