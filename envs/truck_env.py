"""Gymnasium environments: downhill speed policy for the loaded 6x4 truck.

:class:`TruckEnv` orchestrates; the pieces live next to it: :mod:`~truckgym.envs.spec` (what
an action means), :mod:`~truckgym.envs.scenario` (roads and initial states),
:mod:`~truckgym.envs.step` (a control step's summary, the driver),
:mod:`~truckgym.envs.observation`, :mod:`~truckgym.envs.reward`, :mod:`~truckgym.envs.episode`
(termination, episode metrics), :mod:`~truckgym.envs.rollout` (one episode) and
:mod:`~truckgym.envs.render`. The concrete environments are in :mod:`~truckgym.envs.downhill`,
the registered ids in :mod:`~truckgym.envs.registration`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Mapping
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pybullet as pb
from gymnasium import spaces
from gymnasium.utils import EzPickle

from truckgym.envs import render
from truckgym.envs.episode import Episode, episode_params, termination
from truckgym.envs.metrics.iso2631 import ComfortMeter, evaluation_params
from truckgym.envs.metrics.safety import safety_params
from truckgym.envs.observation import Observation, ObservationBuilder, RoadTables
from truckgym.envs.reward import RewardWeights, reward_terms, total
from truckgym.envs.roads import Road
from truckgym.envs.scenario import (
    ScenarioParams,
    descent_info,
    draw_initial_state,
    road_seed_option,
)
from truckgym.envs.scenario import tire_model as check_tire_model
from truckgym.envs.spec import ACTION_MODES, decode_action, pedal_levels, target_speed
from truckgym.envs.step import Driver, StepSummary, reduce_substeps
from truckgym.envs.validation import rates, scalar_in_range
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig
from truckgym.envs.vehicle.driver import PathFollower, RateLimiter, SpeedController
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ
from truckgym.envs.vehicle.vehicle import Controls, Vehicle
from truckgym.envs.vehicle_draw import VehicleDraw

log = logging.getLogger(__name__)

DEFAULT_CONTROL_HZ = 10.0  # [Hz]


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
    260 C, wheel lock, and a one-off failure penalty), smoothness (pedal and retarder rates),
    and ``emergency_stop`` (with ``emergency_stop_at``, once: the stop's overrun of the JTG truck
    stopping sight distance as a fraction of it, capped at 1, times its weight; 0 otherwise).
    Weights: ``reward_weights``, defaults in ``assets/envs/reward.toml``; every rate term scales
    with the control step, so returns do not depend on ``control_hz``.

    ## Starting State
    Front axle on the travel-lane centre 20 m after the road's start (``Road.pose``), pitched to
    the grade, rolling at a speed drawn uniformly from ``initial_speed_range`` (default 40-60
    km/h), all suspension joints at design height, gear chosen by the driveline, brakes at
    ambient (or drawn from ``brake_temperature_range``); then 0.2 s are coasted to let the
    suspension settle (not part of the episode). All draws come from ``np_random``; the road
    (roughness included) is reused while the scenario does not change.
    ``reset(options={"road_seed": k})`` builds the road's random parts from seed ``k`` instead.

    ## Episode End
    ``terminated`` with ``info["termination"]`` = ``"rollover"`` (a whole side lifted for 0.1 s or
    roll > 30 deg), ``"lane_departure"`` (tandem > half a lane width off the lane centre),
    ``"brake_failure"`` (a drum above 455 C), ``"runaway"`` (> 120 km/h), ``"numerical"`` (a state
    NaN/inf or outside the physics' range; the observation is then the last valid one) or
    ``"end"`` (front axle within 20 m of the road's end), or ``"emergency_stop"``: with
    ``emergency_stop_at``, once the front axle passes that station the step continues with the
    emergency stop (:func:`truckgym.envs.emergency.emergency_stop`: full service brake, clutch
    open, the driver steering, to standstill) and the episode ends there; its result is
    ``info["emergency_stop"]`` (``None`` before; the key only exists with the option), and a
    rollover or lane departure during the stop ends it with that reason instead. ``truncated``
    only by the registered time limit (6000 steps, LongDownhill; 7500, RandomHighway).
    ``info["metrics"]`` carries the
    episode metrics so far on every step, so the last step has them however the episode ended.
    ``emergency_stop_at="bottom"`` brakes one JTG truck stopping sight distance before the end of
    the longest descent; ABS (``anti_lock``) is off by default because without it full-pedal
    stops lock wheels, and on by default it would change the default runs (``docs/envs.md``).

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``slope`` | 0.06; None (RandomHighway) | descent grade in (0, 0.12]; RandomHighway: cap |
    | ``descent_length`` | None (2000 m) | LongDownhill only: the descent [m], in [500, 40000] |
    | ``height_difference`` | None | LongDownhill only: drop [m] in (0, 4800]; length H / slope |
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
    | ``anti_lock`` | False | ABS on the service brakes (``envs/vehicle/abs.py``; opt-in) |
    | ``emergency_stop_at`` | None | station [m] or "bottom": an emergency stop ends the episode |
    | ``emergency_stop_design_speed`` | None | [km/h] 20-120: the stop's JTG class (None: road's) |

    Unknown arguments and out-of-range values raise ``ValueError`` naming the argument.

    ``info["vehicle"]`` (reset and every step): ``name``, ``payload`` [-], ``gross_mass`` [kg],
    ``axle_loads`` [kg], ``endurance_brake`` (kind), ``endurance_brake_max_power`` [W],
    ``power_to_weight`` [kW/t]; the reset's also holds the ``config`` itself.

    ## One step and the physics-rate hook
    :meth:`step` is a template (``docs/architecture.md``): the action is decoded,
    :meth:`_simulate` runs the physics sub-steps with the driver and reduces them to a
    :class:`~truckgym.envs.step.StepSummary`, which the episode's metrics, the observation
    builder, the termination, the reward terms and the info read in turn. ``on_substep`` (an
    attribute, default ``None``; :func:`~truckgym.envs.rollout.rollout` sets it for an episode)
    is called with every physics sub-step's ``VehicleState`` as it is made (``physics_hz /
    control_hz`` calls per step, a non-finite last one of a numerical end included): the
    per-physics-step record of the paper experiments. It must not change the state; an error it
    raises propagates.

    ## Version History
    * v0: initial version. Before the first release: a ``time`` term
      (0.2 per second) joined the reward, so that a fixed-length road's return ranks speeds as
      the per-second rates do; the time limits grew from 4000 / 5000 to 6000 / 7500 steps; the
      observation gained the roughness ahead (feature 35), without which a policy could only
      guess the road's ISO 8608 class from the speed-dependent seat vibration; LongDownhill
      takes ``descent_length`` or ``height_difference``.
    """

    metadata: ClassVar[dict] = {
        "render_modes": ["human", "rgb_array"],
        "render_fps": DEFAULT_CONTROL_HZ,
    }

    def __init__(
        self,
        source,
        scenario: ScenarioParams,
        *,
        tire_model: str = "lugre",
        control_hz: float = DEFAULT_CONTROL_HZ,
        physics_hz: float = DEFAULT_PHYSICS_HZ,
        action_mode: str = "pedal",
        reward_weights: RewardWeights | Mapping[str, float] | None = None,
        render_mode: str | None = None,
        vehicle: str | VehicleConfig = DEFAULT_VEHICLE,
        payload: float | None = None,
        vehicle_choices: tuple[str | VehicleConfig, ...] | None = None,
        payload_range: tuple[float, float] | None = None,
        anti_lock: bool = False,
        emergency_stop_at: float | str | None = None,
        emergency_stop_design_speed: float | None = None,
        **unknown,
    ) -> None:
        if unknown:
            raise ValueError(f"unknown argument(s) {sorted(unknown)} for {type(self).__name__}")
        if not isinstance(anti_lock, bool):
            raise ValueError(f"anti_lock must be True or False, got {anti_lock!r}")
        self._stop_at = _stop_option(emergency_stop_at)
        # [km/h] the JTG class the stop is judged by (None: the road's design speed)
        self._stop_speed = (
            None
            if emergency_stop_design_speed is None
            else scalar_in_range(
                "emergency_stop_design_speed", emergency_stop_design_speed, 20.0, 120.0
            )
        )
        self._anti_lock = anti_lock
        check_tire_model("tire_model", tire_model)
        control_hz, physics_hz, n_sub = rates(control_hz, physics_hz)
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
        EzPickle.__init__(
            self,
            source,
            scenario,
            tire_model=tire_model,
            control_hz=control_hz,
            physics_hz=physics_hz,
            action_mode=action_mode,
            reward_weights=reward_weights,
            render_mode=render_mode,
            vehicle=vehicle,
            payload=payload,
            vehicle_choices=vehicle_choices,
            payload_range=payload_range,
            anti_lock=anti_lock,
            emergency_stop_at=emergency_stop_at,
            emergency_stop_design_speed=emergency_stop_design_speed,
        )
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
            self._cid = None  # __del__ must not disconnect a later client that reuses the id
            raise
        self._limiter = RateLimiter.for_steering()
        # the seat's running 1 s r.m.s. is taken over whole control steps
        window = max(1, round(evaluation_params().mtvv_window * control_hz))
        self._meter = ComfortMeter(physics_hz, running_chunks=window)
        self._brake_limit = safety_params().brake_temperature_limit  # [C]
        self._obs = Observation(self._fleet.n_gears)
        self._observer = ObservationBuilder(self._obs)
        self.observation_space = self._obs.space
        self.action_space = spaces.Box(
            -1.0, 1.0, (2 if action_mode == "pedal" else 1,), dtype=np.float32
        )
        self._states = [None] * n_sub
        # physics steps after which the driver runs: every k-th and the last of the step
        self._ticks = [(i + 1) % self._k == 0 or i + 1 == n_sub for i in range(n_sub)]
        # the terrain mesh is loaded at reset when the physics or the GUI need it, and for
        # rgb_array at the first render of a road: SB3's make_vec_env asks string ids for
        # rgb_array, and a mesh per new road would cost ~1 s and ~120 MB that is never freed
        self._needs_terrain = tire_model == "bullet" or render_mode == "human"
        self._terrain = render.Terrain(self._cid, visual=render_mode is not None)
        self.road = self._road_key = None
        self._stop_station = None  # [m] where the emergency stop starts (emergency_stop_at)
        self._last_obs = self._last = self._episode = None
        self.on_substep = None  # called with each physics sub-step's VehicleState (see above)

    # ------------------------------------------------------------------ vehicle
    def _build_vehicle(self, config: VehicleConfig) -> None:
        """Put ``config``'s truck in the client (replacing the last one) on the current road."""
        if self.vehicle is not None:
            if self.vehicle.config == config:
                return
            pb.removeBody(self.vehicle.truck.body, physicsClientId=self._cid)
            self.vehicle = None
        vehicle = Vehicle(
            self._cid,
            PlaneGround(),
            tire_model=self.tire_model,
            dt=1.0 / self.physics_hz,
            config=config,
            anti_lock=self._anti_lock,
        )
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
            raise ValueError(
                f"the road ({road.length:g} m) is too short for an episode: "
                f"it must exceed {ep.start_station + ep.end_margin + 1.0:g} m"
            )
        self._tables = RoadTables(road, spec.cross_section.lane_centre)
        self._follower = PathFollower(road)
        if self._needs_terrain:
            self._terrain.load(road, (spec, road_seed))
        self.vehicle.set_ground(road)
        self.road = road
        self._descent = descent_info(road)  # what a brake-aware controller plans with (GSRS)
        self._stop_station = self._resolve_stop(road)
        self._lane_width = spec.cross_section.lane_width  # [m]
        self._road_key = (spec, road_seed)

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Start an episode (``seed``: Gymnasium's). ``options={"road_seed": k}`` builds the
        road's random parts (its roughness profile) from the integer ``k`` >= 0 instead of a
        seed drawn from the episode's generator, which draws it all the same (the episode's
        other draws do not change): an experiment can meet one road with several episodes."""
        super().reset(seed=seed)
        fixed = road_seed_option(options)
        rng = self.np_random
        # always drawn, so the stream does not depend on whether the road is rebuilt
        road_seed = int(rng.integers(2**63 - 1))
        if fixed is not None:
            road_seed = fixed
        spec = self._source.draw(rng)
        speed, brake_t = draw_initial_state(self._scenario, rng)
        self._build_vehicle(self._fleet.draw(rng))  # draws only when randomised
        key = self._road_key
        # reuse the road while the spec stays the same; a seeded reset gets the road of its seed
        seeded = seed is not None or fixed is not None
        if key is None or spec != key[0] or (seeded and road_seed != key[1]):
            self._load_road(spec, road_seed)
        road, tables, s0 = self.road, self._tables, self._ep.start_station
        pos, yaw = road.pose(s0)
        pitch = math.atan(-tables.grade_at(s0))  # [rad] nose down positive on a descent
        self.vehicle.reset(pos, yaw, speed, pitch, brake_temperature=brake_t)
        drv = self._driver = Driver(
            self._follower, self._limiter, self._cruise, tables, self._tandem_x, self._dt_drv
        )
        drv.reset()
        steer = drv.steer_from(pos, yaw, math.cos(pitch), speed)
        # The truck is placed level on a cambered road with every joint at design height: its
        # suspension and tires take ~0.1 s to settle (a wheel-load swing of |LTR| 0.5). That
        # placement transient is coasted through before the episode starts.
        coast = Controls(steer=steer)
        for _ in range(max(1, round(self._ep.settle_time * self.physics_hz))):
            s = self.vehicle.step(coast)
        drv.follower.reset()
        self._steer = drv.steer(s)
        self._last = StepSummary.start(s, drv.station, drv.offset)
        config = self.vehicle.config
        self._episode = Episode(
            self._ep,
            road_length=road.length,
            lane_width=self._lane_width,
            downhill=road.downhill_extent,
            brake_limit=self._brake_limit,
            brake_failure=self._brake_fail,
            comfort=self._meter,
            n_wheels=len(config.wheels),
            physics_hz=self.physics_hz,
            n_brakes=len(s.brake_temperature),
        )
        self._observer.start(tables, road.length, self._wheel_groups)
        obs = self._observer.build(self._last, self._episode.a_v, self._episode.a_w_1s)
        if obs is None:
            raise RuntimeError("the initial state is outside the observation's valid range")
        self._last_obs = obs.copy()
        if self.render_mode == "human":
            self.render()
        return obs, {
            "metrics": self._episode.metrics(),
            "termination": None,
            "station": self._last.station,
            "speed": s.speed,
            "descent": _copy(self._descent),
            "vehicle": {**self._vehicle_info, "config": config},
        } | ({} if self._stop_at is None else {"emergency_stop": None})

    # ------------------------------------------------------------------ step
    def step(self, action):
        """The template of a control step: decode the action, :meth:`_simulate` the physics
        sub-steps into a :class:`~truckgym.envs.step.StepSummary`, and let the small consumers
        read it: the episode's metrics, the observation, the termination, the reward, the info."""
        a0, a1 = decode_action(action, self.action_space.shape)
        last, target = self._last, None
        if self.action_mode == "pedal":
            throttle, brake, retarder = pedal_levels(a0, a1)
        else:
            target = target_speed(a0)  # [m/s]
            throttle, brake, retarder = self._driver.pedals(target, last.state.speed, last.station)
        s = self._simulate(throttle, brake, retarder, target)
        if self._stop_station is not None and not s.numerical and (s.station >= self._stop_station):
            s = self._emergency_step(s)
        ep, obs = self._episode, None
        if not s.numerical:
            ep.add(s)
            obs = self._observer.build(s, ep.a_v, ep.a_w_1s)
            if obs is None:  # a value the physics cannot produce: the episode ends numerical
                s = dataclasses.replace(s, numerical=True, state=last.state)
        if obs is None:
            obs = self._last_obs.copy()
        else:
            # a copy: the caller may change the array it gets, the fallback must not change
            self._last_obs = obs.copy()
        reason = termination(ep, s)
        if s.emergency_stop is not None and reason in (None, "end"):
            reason = "emergency_stop"
        ep.reason = reason
        terms = reward_terms(self._weights, s, ep)
        self._last = s
        if self.render_mode == "human":
            self.render()
        return obs, total(terms), reason is not None, False, self._info(s, terms, reason)

    def _simulate(
        self, throttle: float, brake: float, retarder: float, target: float | None
    ) -> StepSummary:
        """Run the control step's physics sub-steps from the pedal levels (with a ``target``
        [m/s], the cruise controller replans them at every driver tick) and reduce them.
        ``on_substep`` sees every sub-step's state as it is made."""
        veh_step, drv, hook = self.vehicle.step, self._driver, self.on_substep
        states, n, ticks = self._states, self._n_sub, self._ticks
        vlim = self._ep.numerical_speed_limit  # [m/s]
        steer, m, numerical, offset, in_hook = self._steer, 0, False, 0.0, False
        controls = Controls(throttle, brake, retarder, steer)
        try:
            for i in range(n):
                s = veh_step(controls)
                states[i] = s
                m = i + 1
                if hook is not None:
                    in_hook = True
                    hook(s)
                    in_hook = False
                v = s.speed
                if not -vlim < v < vlim:  # also catches NaN
                    numerical = True
                    break
                if ticks[i]:
                    steer = drv.steer(s)
                    offset = max(offset, abs(drv.offset))
                    if m < n:
                        if target is not None:
                            throttle, brake, retarder = drv.pedals(target, v, drv.station)
                        controls = Controls(throttle, brake, retarder, steer)
        except ValueError as exc:  # a vehicle layer refused a non-finite or out-of-range state
            if in_hook:
                raise
            log.warning("physics left its valid range: %s", exc)
            numerical = True
        self._steer = steer
        if numerical:
            return self._last.numerical_end(m, m / self.physics_hz)
        return reduce_substeps(
            states[:m],
            self._last,
            self.physics_hz,
            station=drv.station,
            offset=drv.offset,
            offset_max=offset,
            pedal=throttle - brake,
            retarder=retarder,
        )

    def _info(self, s: StepSummary, terms: dict | None, reason: str | None) -> dict:
        """``info`` after step ``s`` (a fresh dict every time: callers keep what they get)."""
        return {
            "reward_terms": terms,
            "termination": reason,
            "metrics": self._episode.metrics(),
            "station": s.station,  # [m] front axle
            "speed": s.state.speed,  # [m/s]
            "descent": _copy(self._descent),  # the longest descent: stations [m], mean grade
            "vehicle": dict(self._vehicle_info),
        } | ({} if self._stop_at is None else {"emergency_stop": s.emergency_stop})

    # ------------------------------------------------------------------ emergency stop
    def _resolve_stop(self, road) -> float | None:
        """[m] the front-axle station where ``emergency_stop_at`` brakes on ``road`` (None:
        never). ``"bottom"``: one JTG truck stopping sight distance (the road's design speed,
        the descent's mean grade) before the end of the longest descent, so that the stop runs
        on the descent's grade with the brakes as hot as the descent made them; a road without
        a descent has no bottom (never)."""
        at = self._stop_at
        if at != "bottom":
            return at
        d = self._descent
        if d is None:
            return None
        from truckgym.envs.emergency import sight_distance

        sd = sight_distance()
        cls = sd.design_class(self._stop_speed or road.spec.design_speed)
        return max(d["start"], d["end"] - min(sd.distance(cls, d["grade"]), d["end"]))

    def _run_emergency_stop(self, *, design_speed=None, params=None):
        """The emergency stop from the current state with the built-in driver steering
        (:func:`~truckgym.envs.emergency.run_stop`): ``(states, StopResult)``."""
        from truckgym.envs.emergency import run_stop

        drv, ep = self._driver, self._ep
        half = ep.lane_departure_fraction * self._lane_width  # [m]
        lift_limit = ep.rollover_lift_time * self.physics_hz  # [physics steps]
        roll_limit = math.radians(ep.rollover_roll_angle)
        lift = [self._last.lift]

        def steer(s):
            return drv.steer(s), drv.offset

        def check(s, offset):
            lift[0] = lift[0] + 1 if abs(s.ltr) >= 1.0 else 0
            if lift[0] >= lift_limit - 1e-9 or abs(s.roll) >= roll_limit:
                return "rollover"
            if abs(offset) > half:
                return "lane_departure"
            return None

        station = drv.station
        if design_speed is None:
            from truckgym.envs.emergency import sight_distance

            design_speed = sight_distance().design_class(
                self._stop_speed or self.road.spec.design_speed
            )
        return run_stop(
            self.vehicle,
            steer=steer,
            tick=self._k,
            check=check,
            hook=self.on_substep,
            steer0=self._steer,
            offset0=drv.offset,
            station=station,
            design_speed=design_speed,
            params=params,
        )

    def _emergency_step(self, s: StepSummary) -> StepSummary:
        """The control step ``s`` continued by the emergency stop: one summary of both."""
        before = list(self._states[: s.n])
        stop, result = self._run_emergency_stop()
        out = result.as_dict()
        if result.outcome == "numerical":
            return dataclasses.replace(
                s.numerical_end(s.n + len(stop), (s.n + len(stop)) / self.physics_hz),
                emergency_stop=out,
            )
        drv = self._driver
        self._steer = drv.steer_from(
            stop[-1].position, stop[-1].yaw, math.cos(stop[-1].pitch), stop[-1].speed
        )
        merged = reduce_substeps(
            before + stop,
            self._last,
            self.physics_hz,
            station=drv.station,
            offset=drv.offset,
            offset_max=max(s.offset_max, result.max_lane_offset),
            pedal=-1.0,
            retarder=0.0,
        )
        # the body sideslip atan2(v_y, v_x) of a truck creeping to standstill is no stability
        # measure: the stop's counts above the R13 lock-report speed, as in its result
        return dataclasses.replace(
            merged, emergency_stop=out, sideslip=max(s.sideslip, result.max_sideslip)
        )

    def _drive_to(self, station: float) -> None:
        """Drive on at the current speed (the cruise controller, physics-rate driver) until
        the front axle passes ``station`` [m] (for :func:`~truckgym.envs.emergency.emergency_stop`
        called on the env; the episode's metrics are not updated)."""
        if not math.isfinite(station):
            raise ValueError(f"at_station must be a finite station [m], got {station!r}")
        target = max(self._last.state.speed, 1.0)
        n = 0
        while self._last.station < station:
            last = self._last
            s = self._simulate(*self._driver.pedals(target, last.state.speed, last.station), target)
            if s.numerical:
                raise RuntimeError("the drive to the emergency stop left the physics' range")
            self._last = s
            n += 1
            if n * self._n_sub > 3600 * self.physics_hz:
                raise RuntimeError(f"station {station:g} m not reached in an hour")

    # ------------------------------------------------------------------ render, close
    def render(self):
        if self.render_mode is None:
            return None
        self.vehicle.truck.sync_visual_wheels()
        if self.render_mode == "rgb_array":
            if self.road is not None and self._terrain.key != self._road_key:
                self._terrain.load(self.road, self._road_key)
            return self._camera.rgb(self._last.state.position, self._last.state.yaw)
        render.follow(self._cid, self._last.state.position, self._last.state.yaw)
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
        return self._episode.metrics()


def _stop_option(value) -> float | str | None:
    """The ``emergency_stop_at`` argument checked: None, ``"bottom"`` or a station [m] >= 0."""
    if value is None or value == "bottom":
        return value
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not (math.isfinite(value) and 0.0 <= value <= 1e5)
    ):
        raise ValueError(
            f"emergency_stop_at must be None, 'bottom' or a station in [0, 1e5] m, got {value!r}"
        )
    return float(value)


__all__ = ["DEFAULT_CONTROL_HZ", "TruckEnv"]
