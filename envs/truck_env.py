"""Gymnasium environments: downhill speed policy for the loaded 6x4 truck (issue 6).

:class:`TruckEnv` orchestrates; the pieces live next to it: :mod:`~truckgym.envs.scenario`
(roads and initial states), :mod:`~truckgym.envs.observation`, :mod:`~truckgym.envs.reward`,
:mod:`~truckgym.envs.episode` (start, termination, episode metrics) and
:mod:`~truckgym.envs.render`. The concrete environments are in :mod:`~truckgym.envs.downhill`,
the registered ids in :mod:`~truckgym.envs.registration`.
"""

from __future__ import annotations

import logging
import math
from collections import deque
from collections.abc import Mapping
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pybullet as pb
from gymnasium import spaces
from gymnasium.utils import EzPickle

from truckgym.envs import render
from truckgym.envs.episode import FAILURES, EpisodeStats, episode_params, termination_reason
from truckgym.envs.metrics.iso2631 import ComfortMeter, evaluation_params
from truckgym.envs.metrics.safety import safety_params
from truckgym.envs.observation import Observation, RoadTables
from truckgym.envs.reward import TERMS, RewardWeights, reward_terms, total
from truckgym.envs.roads import Road
from truckgym.envs.scenario import ScenarioParams, draw_initial_state
from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig
from truckgym.envs.vehicle.driver import PathFollower, RateLimiter, SpeedController
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G
from truckgym.envs.vehicle.truck import ALL_TIRE_MODELS, DEFAULT_PHYSICS_HZ
from truckgym.envs.vehicle.vehicle import Controls, Vehicle
from truckgym.envs.vehicle_draw import VehicleDraw

log = logging.getLogger(__name__)

DEFAULT_CONTROL_HZ = 10.0  # [Hz]
ACTION_MODES = ("pedal", "target_speed")
TARGET_SPEED_RANGE = (10.0, 110.0)  # [km/h] what action -1 and +1 ask for in target_speed mode


def _copy(d: dict | None) -> dict | None:
    """A fresh dict for every info: callers keep (and may change) what they are given."""
    return None if d is None else dict(d)


class TruckEnv(gym.Env, EzPickle):
    """Throttle, service brake and endurance brake of a heavy truck on long downhill roads.

    ## Description
    A PyBullet truck with LuGre dynamic-friction tires (``truckgym.envs.vehicle``) drives a
    procedurally built road (``truckgym.envs.roads``). The built-in pure-pursuit path follower
    steers along the travel lane; the agent chooses the longitudinal control and is rewarded
    for progress without discomfort (ISO 2631-1 seat vibration) or danger (load transfer,
    sideslip, lane offset, brake heat, wheel lock). Use the subclasses of
    :mod:`truckgym.envs.downhill`: ``LongDownhillEnv`` (``truckgym/LongDownhill-v0``),
    ``RandomHighwayEnv`` (``truckgym/RandomHighway-v0``) or ``CustomRoadEnv`` (any
    :class:`~truckgym.envs.roads.spec.RoadSpec`); this base class takes a road source and the
    validated :class:`~truckgym.envs.scenario.ScenarioParams`.

    ## Action Space
    ``action_mode="pedal"`` (default): ``Box(-1, 1, (2,), float32)``. ``a[0]`` is the pedal:
    ``a[0] > 0`` throttle = ``a[0]``, ``a[0] < 0`` service brake = ``-a[0]`` (never both);
    ``a[1]`` the endurance-brake lever, level ``(a[1] + 1) / 2`` (-1 off, +1 full): the fill of
    a hydrodynamic retarder, or an on/off exhaust brake (on above level 0.5); nothing for a
    vehicle without one. The action's shape is the same for every vehicle.
    ``action_mode="target_speed"``: ``Box(-1, 1, (1,), float32)``, the speed limit for the road
    ahead, ``10 + 50 (a + 1)`` km/h (10-110 km/h); the cruise controller (PI with gravity
    feed-forward, retarder before service brake) tracks it. Actions are held for the control
    step. A wrong shape, NaN, inf or a value outside [-1, 1] raises ``ValueError``.

    ## Observation Space
    ``Box(float32, (36,))``, SI units, never clipped: values are inside their bounds by
    construction or pass a documented monotone soft limit (identity over normal driving,
    ``tanh`` towards the bound beyond; :mod:`truckgym.envs.observation`, ``docs/envs.md``).

    | index | name | unit | linear range / bound |
    |---|---|---|---|
    | 0 | speed | m/s | [-5, 40] / [-10, 60] |
    | 1, 2 | accel_long, accel_lat (step means, + forward / left) | m/s^2 | [-10, 10] / [-20, 20] |
    | 3 | grade at the front axle (dz/ds, < 0 downhill) | - | [-0.12, 0.12] |
    | 4-8 | grade 25, 50, 100, 200, 400 m ahead | - | [-0.12, 0.12] |
    | 9 | curvature at the front axle (+ left) | 1/m | [-0.1, 0.1] |
    | 10-14 | curvature 25 ... 400 m ahead | 1/m | [-0.1, 0.1] |
    | 15 | adhesion theta under the tires (mean) | - | [0, 1.2] |
    | 16-20 | theta of the lane 25 ... 400 m ahead (road-condition report) | - | [0, 1.2] |
    | 21-23 | hottest drum of the front / middle / rear axle group | C | [-40, 700] / 1000 |
    | 24 | endurance-brake power (retarder or exhaust brake) | kW | [0, 500] / 600 |
    | 25 | gear | - | [1, 12] |
    | 26 | engine speed | rpm | [0, 3000] / 4000 |
    | 27 | whole-vehicle LTR (end of step) | - | [-1, 1] |
    | 28 | largest axle abs(LTR) during the step | - | [0, 1] |
    | 29 | lateral offset of the tandem from the lane centre (+ left) | m | [-3, 3] / [-5, 5] |
    | 30 | seat a_v of the episode so far (ISO 2631-1) | m/s^2 | [0, 4] / 6 |
    | 31 | seat a_w, running 1 s r.m.s. (total value) | m/s^2 | [0, 4] / 6 |
    | 32 | distance to go (front axle) | m | [0, 50000] / [-100, 50100] |
    | 33, 34 | applied pedal (throttle - brake), endurance-brake lever | - | [-1, 1], [0, 1] |
    | 35 | r.m.s. profile slope over the next 100 m (ISO 8608 roughness) | mm/m | [0, 1000] / 2000 |

    ## Rewards
    The sum of the named terms in ``info["reward_terms"]`` (:mod:`truckgym.envs.reward`): progress
    (distance / reference speed), time (a cost per second of travel), comfort (1 s seat a_w
    above 0.315 m/s^2, squared), safety (LTR, sideslip, lane offset, brake temperature above
    260 C, wheel lock, and a one-off failure penalty), smoothness (pedal and retarder rates).
    Weights: ``reward_weights``, defaults in ``assets/envs/reward.toml``; every rate term scales
    with the control step, so returns do not depend on ``control_hz``.

    ## Starting State
    Front axle on the travel-lane centre 20 m after the road's start (``Road.pose``), pitched to
    the grade, rolling at a speed drawn uniformly from ``initial_speed_range`` (default 40-60
    km/h), all suspension joints at design height, gear chosen by the driveline, brakes at
    ambient (or drawn from ``brake_temperature_range``); then 0.2 s are coasted to let the
    suspension settle (not part of the episode). All draws come from ``np_random``; the road
    (roughness included) is reused while the scenario does not change.

    ## Episode End
    ``terminated`` with ``info["termination"]`` = ``"rollover"`` (a whole side lifted for 0.1 s or
    roll > 30 deg), ``"lane_departure"`` (tandem > half a lane width off the lane centre),
    ``"brake_failure"`` (a drum above 455 C), ``"runaway"`` (> 120 km/h), ``"numerical"`` (a state
    NaN/inf or outside the physics' range; the observation is then the last valid one) or
    ``"end"`` (front axle within 20 m of the road's end). ``truncated`` only by the registered
    time limit (6000 steps, LongDownhill; 7500, RandomHighway). ``info["metrics"]`` carries the
    episode metrics so far on every step, so the last step has them however the episode ended.

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``slope`` | 0.06; None (RandomHighway) | descent grade in (0, 0.12]; RandomHighway: cap |
    | ``descent_length`` | None (2000 m) | LongDownhill only: the descent [m], in [500, 40000] |
    | ``roughness_class`` | "B" | ISO 8608 class A-H, or None (smooth) |
    | ``adhesion`` | "dry_asphalt" | surface condition name or theta in (0, 1.2] |
    | ``slope_range`` | None | (lo, hi): slope drawn uniformly every episode |
    | ``roughness_classes``, ``adhesion_choices`` | None | drawn uniformly every episode |
    | ``initial_speed_range`` | (40, 60) | km/h, within [0, 110] |
    | ``brake_temperature_range`` | None | C, within [-40, 455): hot brakes at the start |
    | ``vehicle`` | "rigid_6x4_retarder" | preset (``VehicleConfig.presets()``), TOML or config |
    | ``payload`` | None (1.0) | fraction of the rated payload in [0, 1.5] |
    | ``vehicle_choices`` | None | vehicles drawn uniformly every episode (one gear count) |
    | ``payload_range`` | None | (lo, hi) in [0, 1.5]: payload drawn uniformly every episode |
    | ``tire_model`` | "lugre" | "lugre", "lugre_lumped", "magic_formula", "bullet" |
    | ``control_hz`` | 10 | agent rate; must divide ``physics_hz`` |
    | ``physics_hz`` | ``DEFAULT_PHYSICS_HZ`` | physics rate (truck.py's time-step study) |
    | ``action_mode`` | "pedal" | "pedal" or "target_speed" |
    | ``reward_weights`` | None | RewardWeights, or a dict of its fields to override |
    | ``render_mode`` | None | None, "rgb_array" (chase camera, headless), "human" (GUI) |

    Unknown arguments and out-of-range values raise ``ValueError`` naming the argument.

    ``info["vehicle"]`` (reset and every step): ``name``, ``payload`` [-], ``gross_mass`` [kg],
    ``axle_loads`` [kg], ``endurance_brake`` (kind), ``endurance_brake_max_power`` [W],
    ``power_to_weight`` [kW/t]; the reset's also holds the ``config`` itself.

    ## Version History
    * v0: initial version (issue 6). Before the first release (issue 7): a ``time`` term
      (0.2 per second) joined the reward, so that a fixed-length road's return ranks speeds as
      the per-second rates do; the time limits grew from 4000 / 5000 to 6000 / 7500 steps; the
      observation gained the roughness ahead (feature 35), without which a policy could only
      guess the road's ISO 8608 class from the speed-dependent seat vibration; LongDownhill
      takes ``descent_length``.
    """

    metadata: ClassVar[dict] = {"render_modes": ["human", "rgb_array"],
                                "render_fps": DEFAULT_CONTROL_HZ}  # fmt: skip

    def __init__(self, source, scenario: ScenarioParams, *, tire_model: str = "lugre",
                 control_hz: float = DEFAULT_CONTROL_HZ, physics_hz: float = DEFAULT_PHYSICS_HZ,
                 action_mode: str = "pedal",
                 reward_weights: RewardWeights | Mapping[str, float] | None = None,
                 render_mode: str | None = None,
                 vehicle: str | VehicleConfig = DEFAULT_VEHICLE, payload: float | None = None,
                 vehicle_choices: tuple[str | VehicleConfig, ...] | None = None,
                 payload_range: tuple[float, float] | None = None,
                 **unknown) -> None:  # fmt: skip
        if unknown:
            raise ValueError(f"unknown argument(s) {sorted(unknown)} for {type(self).__name__}")
        if tire_model not in ALL_TIRE_MODELS:
            raise ValueError(f"tire_model must be one of {ALL_TIRE_MODELS}, got {tire_model!r}")
        physics_hz = scalar_in_range("physics_hz", physics_hz, 50.0, 10_000.0)
        control_hz = scalar_in_range("control_hz", control_hz, 0.0, physics_hz, lo_open=True)
        n_sub = round(physics_hz / control_hz)
        if abs(physics_hz / control_hz - n_sub) > 1e-9 * n_sub:
            raise ValueError(
                f"control_hz must divide physics_hz = {physics_hz:g} Hz, got {control_hz!r}"
            )
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {action_mode!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        self._weights = RewardWeights.coerce(reward_weights)
        self._fleet = VehicleDraw(vehicle, payload, vehicle_choices, payload_range)
        # the subclasses record their own arguments instead (they are what pickling rebuilds)
        EzPickle.__init__(self, source, scenario, tire_model=tire_model, control_hz=control_hz,
                          physics_hz=physics_hz, action_mode=action_mode,
                          reward_weights=reward_weights, render_mode=render_mode,
                          vehicle=vehicle, payload=payload, vehicle_choices=vehicle_choices,
                          payload_range=payload_range)  # fmt: skip
        self._source, self._scenario = source, scenario
        self.render_mode, self.action_mode, self.tire_model = render_mode, action_mode, tire_model
        self.control_hz, self.physics_hz = control_hz, physics_hz
        self.metadata = {**type(self).metadata, "render_fps": control_hz}
        ep = self._ep = episode_params()
        self._n_sub = n_sub
        self._k = min(n_sub, max(1, round(physics_hz / ep.driver_rate)))  # physics steps/tick
        self._dt_drv = self._k / physics_hz  # [s]
        self._cid = render.connect(render_mode)
        try:
            pb.setGravity(0.0, 0.0, -G, physicsClientId=self._cid)
            # built once per vehicle on a placeholder ground; each road is set with set_ground
            self.vehicle = None
            self._build_vehicle(self._fleet.default)
            self._camera = render.ChaseCamera(self._cid) if render_mode == "rgb_array" else None
        except Exception:
            pb.disconnect(physicsClientId=self._cid)
            raise
        self._limiter = RateLimiter.for_steering()
        self._meter = ComfortMeter(physics_hz)
        self._k2 = (self._meter.factors**2).tolist()
        self._ring = deque(maxlen=max(1, round(evaluation_params().mtvv_window * control_hz)))
        self._brake_limit = safety_params().brake_temperature_limit  # [C]
        self._obs = Observation(self._fleet.n_gears)
        self.observation_space = self._obs.space
        self.action_space = spaces.Box(-1.0, 1.0, (2 if action_mode == "pedal" else 1,),
                                       dtype=np.float32)  # fmt: skip
        self._states = [None] * n_sub
        # physics steps after which the driver runs: every k-th and the last of the step
        self._ticks = [(i + 1) % self._k == 0 or i + 1 == n_sub for i in range(n_sub)]
        # the terrain mesh is loaded at reset when the physics or the GUI need it, and for
        # rgb_array at the first render of a road: SB3's make_vec_env asks string ids for
        # rgb_array, and a mesh per new road would cost ~1 s and ~120 MB that is never freed
        self._needs_terrain = tire_model == "bullet" or render_mode == "human"
        self._terrain = self._terrain_key = self.road = self._road_key = None
        self._warned = False  # about PyBullet's mesh memory (once per env)
        self._last_obs = None

    # ------------------------------------------------------------------ vehicle
    def _build_vehicle(self, config: VehicleConfig) -> None:
        """Put ``config``'s truck in the client (replacing the last one) on the current road."""
        if self.vehicle is not None:
            if self.vehicle.config == config:
                return
            pb.removeBody(self.vehicle.truck.body, physicsClientId=self._cid)
            self.vehicle = None
        vehicle = Vehicle(self._cid, PlaneGround(), tire_model=self.tire_model,
                          dt=1.0 / self.physics_hz, config=config)  # fmt: skip
        if getattr(self, "road", None) is not None:
            vehicle.set_ground(self.road)
        self.vehicle = vehicle
        self._tandem_x = vehicle.truck.p.tandem_x  # [m] follower reference, < 0
        self._wheelbase = -self._tandem_x  # [m] front axle to the tandem centre
        self._cruise = SpeedController(config.driver)
        self._brake_fail = vehicle.brakes.params.failure_temperature  # [C]
        self._vehicle_info = config.info()
        self._wheel_groups = config.wheel_groups

    @property
    def vehicle_config(self) -> VehicleConfig:
        """The vehicle of the current episode."""
        return self.vehicle.config

    # ------------------------------------------------------------------ road
    def _load_road(self, spec, road_seed: int) -> None:
        # drop the old road first, so its ~7 MB of tables are free before the new ones exist
        self.road = self._tables = self._follower = self._road_key = None
        road = Road.build(spec, np.random.default_rng(road_seed))
        ep = self._ep
        if road.length < ep.start_station + ep.end_margin + 1.0:
            raise ValueError(f"the road ({road.length:g} m) is too short for an episode: "
                             f"it must exceed {ep.start_station + ep.end_margin + 1.0:g} m")
        self._tables = RoadTables(road, spec.cross_section.lane_centre)
        self._follower = PathFollower(road)
        if self._needs_terrain:
            self._load_terrain(road, (spec, road_seed))
        self.vehicle.set_ground(road)
        self.road = road
        extent = road.downhill_extent
        if extent is None:
            self._descent = None
        else:  # what a brake-temperature-aware controller plans with (GSRS)
            s0, s1 = extent
            grade = float(road.elevation(s1) - road.elevation(s0)) / (s1 - s0)
            self._descent = {"start": float(s0), "end": float(s1), "grade": grade}
        self._lane_width = spec.cross_section.lane_width  # [m]
        self._departure = ep.lane_departure_fraction * self._lane_width  # [m]
        self._road_key = (spec, road_seed)

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if options:
            raise ValueError(f"options takes no keys, got {sorted(options)}")
        rng = self.np_random
        # always drawn, so the stream does not depend on whether the road is rebuilt
        road_seed = int(rng.integers(2**63 - 1))
        spec = self._source.draw(rng)
        speed, brake_t = draw_initial_state(self._scenario, rng)
        self._build_vehicle(self._fleet.draw(rng))  # draws only when randomised
        key = self._road_key
        # reuse the road while the spec stays the same; a seeded reset gets the road of its seed
        if key is None or spec != key[0] or (seed is not None and road_seed != key[1]):
            self._load_road(spec, road_seed)
        road, tables, s0 = self.road, self._tables, self._ep.start_station
        pos, yaw = road.pose(s0)
        pitch = math.atan(-tables.grade_at(s0))  # [rad] nose down positive on a descent
        self.vehicle.reset(pos, yaw, speed, pitch, brake_temperature=brake_t)
        self._follower.reset()
        self._limiter.reset(0.0)
        self._cruise.reset()
        self._meter.reset()
        self._ring.clear()
        x, y = self._tandem(pos, yaw, math.cos(pitch))
        steer = self._limiter.step(self._follower.steer(x, y, yaw, speed), self._dt_drv)
        # The truck is placed level on a cambered road with every joint at design height: its
        # suspension and tires take ~0.1 s to settle (a wheel-load swing of |LTR| 0.5). That
        # placement transient is coasted through before the episode starts.
        coast = Controls(steer=steer)
        for _ in range(max(1, round(self._ep.settle_time * self.physics_hz))):
            s = self.vehicle.step(coast)
        self._pos, self._yaw = s.position, s.yaw
        x, y = self._tandem(s.position, s.yaw, math.cos(s.pitch))
        self._follower.reset()
        self._steer = self._limiter.step(self._follower.steer(x, y, s.yaw, s.speed),
                                         self._dt_drv)  # fmt: skip
        self._station = self._follower.station + self._wheelbase  # [m] front axle
        self._speed, self._pedal, self._retarder, self._lift = s.speed, 0.0, 0.0, 0
        self._stats = EpisodeStats(road.downhill_extent)
        self._comfort()
        self._fill(s.speed, 0.0, 0.0, float(s.tires.theta.mean()), s.brake_temperature,
                   s.retarder_power, s.gear, s.engine_speed * 30.0 / math.pi, s.ltr,
                   float(np.abs(s.ltr_axle).max()), self._follower.lateral_error, 0.0)  # fmt: skip
        obs = self._obs.build()
        if obs is None:
            raise RuntimeError("the initial state is outside the observation's valid range")
        self._last_obs = obs.copy()
        if self.render_mode == "human":
            self.render()
        return obs, {"metrics": self.episode_metrics(), "termination": None,
                     "station": self._station, "speed": self._speed,
                     "descent": _copy(self._descent),
                     "vehicle": {**self._vehicle_info, "config": self.vehicle.config}}  # fmt: skip

    def _tandem(self, pos, yaw: float, cos_pitch: float) -> tuple[float, float]:
        """World (x, y) [m] of the follower's reference, the tandem centre behind the front
        axle ``pos``."""
        d = self._tandem_x * cos_pitch
        return float(pos[0]) + d * math.cos(yaw), float(pos[1]) + d * math.sin(yaw)

    def _comfort(self) -> None:
        """Episode seat values so far: a_w per axis and the total value a_v [m/s^2]."""
        a = self._a_w = self._meter.a_w
        self._a_v = math.sqrt(sum(k * x * x for k, x in zip(self._k2, a, strict=True)))

    def _fill(self, speed, accel_long, accel_lat, theta, brake_t, retarder_w, gear, rpm, ltr,
              ltr_axle, offset, a_w) -> None:  # fmt: skip
        """Write this step's values into the raw observation (units of the Feature table)."""
        raw = self._obs.raw
        raw[0], raw[1], raw[2] = speed, accel_long, accel_lat
        self._tables.preview(self._station, raw, slice(3, 9), slice(9, 15), slice(16, 21))
        raw[15] = theta
        t = brake_t.tolist()
        g0, g1, g2 = self._wheel_groups  # the hottest drum of each axle group
        raw[21], raw[22], raw[23] = (max(t[i] for i in g0), max(t[i] for i in g1),
                                     max(t[i] for i in g2))  # fmt: skip
        raw[24], raw[25], raw[26] = retarder_w / 1000.0, gear, rpm
        raw[27], raw[28], raw[29] = ltr, ltr_axle, offset
        raw[30], raw[31] = self._a_v, a_w
        raw[32] = self.road.length - self._station
        raw[33], raw[34] = self._pedal, self._retarder
        raw[35] = self._tables.roughness_ahead(self._station)

    # ------------------------------------------------------------------ step
    def _action(self, action) -> tuple[float, float]:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"action must be numeric, got {action!r}") from exc
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        a0, a1 = float(a[0]), float(a[-1])
        if not (-1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0):  # NaN fails the comparison too
            raise ValueError(f"action must be finite and in [-1, 1], got {a.tolist()}")
        return a0, a1

    def step(self, action):
        a0, a1 = self._action(action)
        target = None
        if self.action_mode == "pedal":
            throttle, brake, retarder = max(a0, 0.0), max(-a0, 0.0), 0.5 * (a1 + 1.0)
        else:
            lo, hi = TARGET_SPEED_RANGE
            target = (lo + 0.5 * (a0 + 1.0) * (hi - lo)) / 3.6  # [m/s]
            throttle, brake, retarder = self._cruise_cmd(target, self._speed, self._station)
        veh_step, follower, limiter = self.vehicle.step, self._follower, self._limiter
        states, n, ticks = self._states, self._n_sub, self._ticks
        vlim = self._ep.numerical_speed_limit  # [m/s]
        steer, tx, m, numerical, offset = self._steer, self._tandem_x, 0, False, 0.0
        controls = Controls(throttle, brake, retarder, steer)
        try:
            for i in range(n):
                s = veh_step(controls)
                states[i] = s
                m = i + 1
                v = s.speed
                if not -vlim < v < vlim:  # also catches NaN
                    numerical = True
                    break
                if ticks[i]:
                    pos, yaw = s.position, s.yaw
                    d = tx * math.cos(s.pitch)
                    x, y = float(pos[0]) + d * math.cos(yaw), float(pos[1]) + d * math.sin(yaw)
                    steer = limiter.step(follower.steer(x, y, yaw, v), self._dt_drv)
                    offset = max(offset, abs(follower.lateral_error))
                    if m < n:
                        if target is not None:
                            throttle, brake, retarder = self._cruise_cmd(
                                target, v, follower.station + self._wheelbase)
                        controls = Controls(throttle, brake, retarder, steer)
        except ValueError as exc:  # a vehicle layer refused a non-finite or out-of-range state
            log.warning("physics left its valid range: %s", exc)
            numerical = True
        self._steer = steer
        return self._finish(states[:m], numerical, offset, throttle - brake, retarder)

    def _cruise_cmd(self, target: float, speed: float, station: float):
        """Cruise controller: (throttle, brake, retarder) for ``target`` and ``speed`` [m/s] with
        the grade feed-forward at the front axle's ``station`` [m]."""
        grade = self._tables.grade_at(station)
        c = self._cruise.control(target, speed, self._dt_drv, grade=grade)
        return c.throttle, c.brake, c.retarder

    def _finish(self, sts, numerical, offset, pedal, retarder):
        dt = len(sts) / self.physics_hz  # [s] simulated in this step
        terms = dict.fromkeys(TERMS, 0.0)
        obs, s = None, sts[-1] if sts else None
        if s is not None and not numerical:
            seat = np.array([r.seat_accel for r in sts])
            if np.isfinite(seat).all():
                w = self._meter.update_chunk(seat[:, 0], seat[:, 1], seat[:, 2])
                sq = (w * w).sum(axis=1).tolist()
                self._ring.append((sum(k * q for k, q in zip(self._k2, sq, strict=True)),
                                   len(sts)))  # fmt: skip
                a_w = math.sqrt(sum(q for q, _ in self._ring) / sum(c for _, c in self._ring))
                self._comfort()
                ltr_axle = np.abs(np.array([r.ltr_axle for r in sts])).max(axis=0)
                lift = self._lift  # physics steps in a row with one side fully lifted
                for r in sts:
                    lift = lift + 1 if abs(r.ltr) >= 1.0 else 0
                self._lift = lift
                beta = max([abs(r.sideslip) for r in sts])  # [rad]
                roll = max([abs(r.roll) for r in sts])  # [rad]
                ay = sum([r.accel_lat for r in sts])  # [m/s^2] summed over the step
                station = self._follower.station + self._wheelbase
                ds, self._station = station - self._station, station
                t_brake = float(s.brake_temperature.max())
                tires = s.tires
                theta = float(tires.theta.mean())
                rpm = s.engine_speed * 30.0 / math.pi
                accel = (s.speed - self._speed) / dt
                self._stats.add(dt, ds, station, ltr_axle, beta, t_brake, s.speed)
                d_pedal, d_ret = (pedal - self._pedal) / dt, (retarder - self._retarder) / dt
                self._pedal, self._retarder = pedal, retarder
                self._fill(s.speed, accel, ay / len(sts), theta, s.brake_temperature,
                           s.retarder_power, s.gear, rpm, s.ltr, float(ltr_axle.max()),
                           self._follower.lateral_error, a_w)  # fmt: skip
                obs = self._obs.build()
        reason = None
        if obs is None:
            numerical, obs = True, self._last_obs.copy()
        else:
            # a copy: the caller may change the array it gets, the fallback must not change
            self._last_obs = obs.copy()
            self._speed, self._pos, self._yaw = s.speed, s.position, s.yaw
            reason = termination_reason(
                self._ep, numerical=False, lift_time=lift / self.physics_hz, roll=roll,
                offset=offset, lane_width=self._lane_width,
                brake_failed=s.brake_failed, speed=s.speed,
                distance_to_go=self.road.length - self._station,
            )  # fmt: skip
            locked = int(np.count_nonzero(tires.slip_ratio <= -self._weights.lock_slip)) / 6.0
            terms = reward_terms(
                self._weights, dt=dt, distance=ds, a_w=a_w, ltr=float(ltr_axle.max()),
                sideslip=beta, offset=offset, departure_offset=self._departure,
                brake_temperature=t_brake, brake_limit=self._brake_limit,
                brake_failure=self._brake_fail, locked_fraction=locked, pedal_rate=d_pedal,
                retarder_rate=d_ret, failed=reason in FAILURES,
            )  # fmt: skip
        if numerical:
            reason = "numerical"
            terms["safety_failure"] = -self._weights.failure
        info = {
            "reward_terms": terms,
            "termination": reason,
            "metrics": self.episode_metrics(),
            "station": self._station,  # [m] front axle
            "speed": self._speed,  # [m/s]
            "descent": _copy(self._descent),  # the longest descent: stations [m], mean grade
            "vehicle": dict(self._vehicle_info),
        }
        if self.render_mode == "human":
            self.render()
        return obs, total(terms), reason is not None, False, info

    def _load_terrain(self, road: Road, key) -> None:
        from truckgym.envs.roads.terrain import load_terrain

        if self._terrain is not None:
            self._terrain.remove()  # its bodies leave the client (their memory does not)
            self._terrain = self._terrain_key = None
            if not self._warned:
                self._warned = True
                log.warning(
                    "a new road for a terrain: PyBullet keeps the memory of removed meshes "
                    "(about 120 MB per 3.7 km road), so a scenario that changes every "
                    "episode grows this process with rendering or 'bullet' tires"
                )
        # The whole road at once: streaming tiles would load (and leak) meshes every
        # episode, and nothing is gained for a road that is reused
        self._terrain = load_terrain(road, self._cid, visual=self.render_mode is not None)
        self._terrain_key = key

    # ------------------------------------------------------------------ render, close
    def render(self):
        if self.render_mode is None:
            return None
        self.vehicle.truck.sync_visual_wheels()
        if self.render_mode == "rgb_array":
            if self.road is not None and self._terrain_key != self._road_key:
                self._load_terrain(self.road, self._road_key)
            return self._camera.rgb(self._pos, self._yaw)
        render.follow(self._cid, self._pos, self._yaw)
        return None

    def close(self) -> None:
        cid, self._cid = getattr(self, "_cid", None), None
        if cid is not None and pb.isConnected(physicsClientId=cid):
            pb.disconnect(physicsClientId=cid)

    def __setstate__(self, state: dict) -> None:
        # EzPickle: rebuild from the constructor arguments. The client moves to this object,
        # so the temporary one must not disconnect it when it is collected.
        out = type(self)(*state["_ezpickle_args"], **state["_ezpickle_kwargs"])
        self.__dict__.update(out.__dict__)
        out._cid = None

    def __del__(self):
        # at interpreter shutdown pybullet, and contextlib itself, may already be gone
        try:  # noqa: SIM105
            self.close()
        except Exception:
            pass

    @property
    def client_id(self) -> int | None:
        """The PyBullet client this environment owns (``None`` once closed)."""
        return self._cid

    def episode_metrics(self) -> dict:
        """The episode metrics so far (as in ``info["metrics"]``)."""
        return self._stats.metrics(self._a_w, self._a_v)


__all__ = ["ACTION_MODES", "TARGET_SPEED_RANGE", "TruckEnv"]
