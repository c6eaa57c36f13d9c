"""Gymnasium environments: downhill speed policy for the loaded 6x4 truck.

:class:`TruckEnv` orchestrates; the pieces live next to it: :mod:`~truckgym.envs.options` (the
keyword arguments, validated), :mod:`~truckgym.envs.env_world` (the PyBullet client, the vehicle
and the road), :mod:`~truckgym.envs.env_emergency` (the emergency stop in an episode),
:mod:`~truckgym.envs.spec` (what an action means), :mod:`~truckgym.envs.scenario` (roads and
initial states), :mod:`~truckgym.envs.step` (a control step's summary, the driver),
:mod:`~truckgym.envs.observation`, :mod:`~truckgym.envs.reward`, :mod:`~truckgym.envs.episode`
(termination, episode metrics), :mod:`~truckgym.envs.rollout` (one episode) and
:mod:`~truckgym.envs.render`. The concrete environments are in :mod:`~truckgym.envs.downhill`,
the registered ids in :mod:`~truckgym.envs.registration`.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from typing import ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from truckgym.envs import render
from truckgym.envs.env_emergency import EnvEmergencyStop
from truckgym.envs.env_world import EnvWorld
from truckgym.envs.episode import Episode, episode_params, termination
from truckgym.envs.metrics.iso2631 import ComfortMeter, evaluation_params
from truckgym.envs.metrics.safety import safety_params
from truckgym.envs.observation import Observation, ObservationBuilder
from truckgym.envs.options import DEFAULT_CONTROL_HZ, RENDER_MODES, EnvOptions
from truckgym.envs.reward import reward_terms, total
from truckgym.envs.scenario import ScenarioParams, draw_initial_state, road_seed_option
from truckgym.envs.spec import (
    ACTION_SHAPES,
    decode_action,
    descent_action,
    downshift,
    hold_gear,
    pedal_levels,
    target_speed,
)
from truckgym.envs.step import Driver, StepSummary, reduce_substeps
from truckgym.envs.vehicle.driver import RateLimiter
from truckgym.envs.vehicle.vehicle import Controls

log = logging.getLogger(__name__)


def _copy(d: dict | None) -> dict | None:
    """A fresh dict for every info: callers keep (and may change) what they are given."""
    return None if d is None else dict(d)


class TruckEnv(EnvWorld, EnvEmergencyStop, gym.Env, EzPickle):
    """Throttle, service brake and endurance brake of a heavy truck on long downhill roads.

    ## Description
    A PyBullet truck with LuGre dynamic-friction tires (``truckgym.envs.vehicle``) drives a
    procedurally built road (``truckgym.envs.roads``). The built-in pure-pursuit path follower
    steers along the travel lane; the agent chooses the longitudinal control and is rewarded
    for progress without discomfort (ISO 2631-1 seat vibration) or danger (load transfer,
    sideslip, lane offset, brake heat, wheel lock). Use the subclasses of
    :mod:`truckgym.envs.downhill`: ``LongDownhillEnv`` (``truckgym/LongDownhill-v0``, ``-v1``),
    ``RandomHighwayEnv`` (``truckgym/RandomHighway-v0``, ``-v1``) or ``CustomRoadEnv`` (any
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
    feed-forward, retarder before service brake) tracks it.
    ``action_mode="descent"`` (the ``-v1`` default): ``Box(-1, 1, (3,), float32)``. ``a[0]`` the
    target speed as above; ``a[1]`` the endurance-brake lever, level ``(a[1] + 1) / 2``: a floor
    on the level the cruise controller applies (it blends retarder first on its own; the lever
    keeps the endurance brake at least that far on, and the controller's integrator takes up
    the extra braking); ``a[2]`` the gear request in three bands: [-1, -1/3) one gear down,
    [-1/3, 1/3) hold, [1/3, 1] automatic. Hold engages the driveline's hold-gear mode (no
    upshift below 2500 rpm; a downshift whenever the engine falls below 1600 rpm, to the
    lowest gear keeping it at or below 2100 rpm). Down adds one gear down to it, a level
    request: while held, one more gear every 2 s (the shift interval) as long as the lower gear
    keeps the engine at or below 2500 rpm, else the gear stays (``spec.downshift``).
    Actions are held for the control step. A wrong shape, NaN, inf or a value outside [-1, 1]
    raises ``ValueError``.

    ## Observation Space
    ``Box(float32, (36,))`` (``observation="standard"``, the ``-v0`` default) or
    ``Box(float32, (43,))`` (``"descent"``: features 36-42 appended; the ``-v1`` default and
    the default with ``action_mode="descent"``); the size is the same for every vehicle. SI
    units, never clipped: values are inside their bounds by construction or pass a documented
    monotone soft limit (identity over normal driving, ``tanh`` towards the bound beyond;
    :mod:`truckgym.envs.observation`, ``docs/envs.md``).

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
    | 36 | gross mass (``"descent"`` only, 36-42) | t | [0, 80] / 100 |
    | 37 | endurance-brake capacity (largest power, 0 without one) | kW | [0, 500] / 600 |
    | 38 | power-to-weight (rated engine power / gross mass) | kW/t | [0, 30] / 50 |
    | 39 | distance to the current or next downhill stretch (0 on it) | m | [0, 50000] / 50100 |
    | 40, 41 | mean design grade, length of what remains of it | -, m | [-0.12, 0], as 39 |
    | 42 | smallest brake fade factor of the drums | - | [0, 1] |

    ## Rewards
    The sum of the named terms in ``info["reward_terms"]`` (:mod:`truckgym.envs.reward`): progress
    (distance / reference speed), time (a cost per second of travel), comfort (1 s seat a_w
    above 0.315 m/s^2, squared), safety (LTR, sideslip, lane offset, brake temperature above
    260 C (1 /s at failure in -v0, 20 /s in -v1), the one-off ``safety_brake_limit`` when the
    drums first pass 260 C (0 in -v0, 50 in -v1), wheel lock, and a one-off failure penalty),
    smoothness (pedal and retarder rates),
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
    the longest descent; with ``emergency_stop_probability`` only that share of the episodes
    has it (drawn at reset, the key is always there). ABS (``anti_lock``) is off by default
    because without it full-pedal stops lock wheels, and on by default it would change the
    default runs (``docs/envs.md``).

    ## Arguments
    | argument | default | meaning |
    |---|---|---|
    | ``slope`` | 0.06; None (RandomHighway) | descent grade in (0, 0.12]; RandomHighway: cap |
    | ``descent_length`` | None (2000 m) | LongDownhill only: the descent [m], in [500, 40000] |
    | ``height_difference`` | None | LongDownhill only: drop [m] in (0, 4800]; length H / slope |
    | ``height_difference_range`` | None | LongDownhill only: (lo, hi) drop [m] drawn per episode |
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
    | ``action_mode`` | "pedal" | "pedal", "target_speed" or "descent" |
    | ``observation`` | None | "standard", "descent"; None: "descent" with that action mode |
    | ``reward_weights`` | None | RewardWeights, or a dict of its fields to override |
    | ``render_mode`` | None | None, "rgb_array" (chase camera, headless), "human" (GUI) |
    | ``anti_lock`` | False | ABS on the service brakes (``envs/vehicle/abs.py``; opt-in) |
    | ``emergency_stop_at`` | None | station [m] or "bottom": an emergency stop ends the episode |
    | ``emergency_stop_design_speed`` | None | [km/h] 20-120: the stop's JTG class (None: road's) |
    | ``emergency_stop_probability`` | None | [0, 1] share of episodes with it ("bottom" if unset) |

    Unknown arguments and out-of-range values raise ``ValueError`` naming the argument. The
    scenario's arguments (road and initial state) are the fields of
    :class:`~truckgym.envs.scenario.ScenarioParams`, the rest those of
    :class:`~truckgym.envs.options.EnvOptions` (the one home of their defaults).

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
    * v1: the same classes and time limits, new defaults: ``action_mode="descent"`` (target
      speed, endurance-brake lever, gear request), ``observation="descent"`` (43 features: the
      vehicle's mass, endurance-brake capacity and power-to-weight, the remaining descent, the
      brake fade) and ``vehicle="rigid_6x4_exhaust"``; the gear request's "down" band shifts
      one gear down where the engine allows it ("hold" only holds); and
      ``reward_weights={"brake_limit": 50, "brake": 20}``: the ``safety_brake_limit`` term,
      paid once when the hottest drum first passes the GSRS 260 C limit outside the emergency
      stop's step, and the quadratic ``safety_brake`` twenty times heavier above it (set
      before any -v1 policy shipped; a policy trained under -v0's weights held one speed
      on every grade, docs/envs.md "Rewards"). v0 keeps its behaviour bit for bit (the new
      term is 0 there; ``info["reward_terms"]`` lists it and ``info["metrics"]`` gains
      ``max_brake_temperature_drive``).
    """

    metadata: ClassVar[dict] = {
        "render_modes": list(RENDER_MODES),
        "render_fps": DEFAULT_CONTROL_HZ,
    }

    def __init__(self, source, scenario: ScenarioParams, **options) -> None:
        """``source`` a road source of :mod:`~truckgym.envs.scenario` (its ``draw(rng)`` gives an
        episode's :class:`~truckgym.envs.roads.spec.RoadSpec`), ``scenario`` the validated
        :class:`~truckgym.envs.scenario.ScenarioParams`, ``options`` the keyword arguments of
        :class:`~truckgym.envs.options.EnvOptions` (the table above; any other is refused)."""
        opt = EnvOptions.of(type(self).__name__, options)
        self._stop_at, self._stop_speed, self._anti_lock = (
            opt.stop_at,
            opt.stop_speed,
            opt.anti_lock,
        )
        self._stop_share = opt.stop_probability  # [-] None: the stop in every episode
        self._weights, self._fleet = opt.weights, opt.vehicles
        # the subclasses record their own arguments instead (they are what pickling rebuilds)
        EzPickle.__init__(self, source, scenario, **options)
        self._source, self._scenario = source, scenario
        render_mode, action_mode, tire_model = opt.render_mode, opt.action_mode, opt.tire_model
        self.render_mode, self.action_mode, self.tire_model = render_mode, action_mode, tire_model
        control_hz, physics_hz, n_sub = opt.control_hz, opt.physics_hz, opt.n_sub
        self.control_hz, self.physics_hz = control_hz, physics_hz
        self.metadata = {**type(self).metadata, "render_fps": control_hz}
        ep = self._ep = episode_params()
        self._n_sub = n_sub
        self._k = min(n_sub, max(1, round(physics_hz / ep.driver_rate)))  # physics steps/tick
        self._dt_drv = self._k / physics_hz  # [s]
        self._connect(render_mode, self._fleet.default)
        self._limiter = RateLimiter.for_steering()
        # the seat's running 1 s r.m.s. is taken over whole control steps
        window = max(1, round(evaluation_params().mtvv_window * control_hz))
        self._meter = ComfortMeter(physics_hz, running_chunks=window)
        self._brake_limit = safety_params().brake_temperature_limit  # [C]
        self.observation_set = opt.observation
        self._obs = Observation(self._fleet.n_gears, opt.observation)
        self._observer = ObservationBuilder(self._obs)
        self.observation_space = self._obs.space
        self.action_space = spaces.Box(-1.0, 1.0, ACTION_SHAPES[action_mode], dtype=np.float32)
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
        else:
            self._ensure_terrain()  # a new vehicle empties the client
        self._draw_stop(rng)  # draws only with emergency_stop_probability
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
        self._observer.start(
            tables, road.length, self._wheel_groups, vehicle=config, descent=self._descent_ahead
        )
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
        last, target, lever, hold, down = self._last, None, 0.0, False, False
        if self.action_mode == "descent":
            target, lever, gear = descent_action(action)  # [m/s], [-], request
            hold, down = hold_gear(gear), downshift(gear)
        else:
            a0, a1 = decode_action(action, self.action_space.shape)
            if self.action_mode == "target_speed":
                target = target_speed(a0)  # [m/s]
        if target is None:
            throttle, brake, retarder = pedal_levels(a0, a1)
        else:
            throttle, brake, retarder = self._driver.pedals(
                target, last.state.speed, last.station, lever
            )
        s = self._simulate(throttle, brake, retarder, target, lever=lever, hold=hold, down=down)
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
        self,
        throttle: float,
        brake: float,
        retarder: float,
        target: float | None,
        *,
        lever: float = 0.0,
        hold: bool = False,
        down: bool = False,
    ) -> StepSummary:
        """Run the control step's physics sub-steps from the pedal levels (with a ``target``
        [m/s], the cruise controller replans them at every driver tick, its endurance-brake
        level never below ``lever``) with the driveline's ``hold`` gear and ``down`` (one gear
        down) flags, and reduce them.
        ``on_substep`` sees every sub-step's state as it is made."""
        veh_step, drv, hook = self.vehicle.step, self._driver, self.on_substep
        states, n, ticks = self._states, self._n_sub, self._ticks
        vlim = self._ep.numerical_speed_limit  # [m/s]
        steer, m, numerical, offset, in_hook = self._steer, 0, False, 0.0, False
        controls = Controls(throttle, brake, retarder, steer, hold_gear=hold, downshift=down)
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
                            throttle, brake, retarder = drv.pedals(target, v, drv.station, lever)
                        controls = Controls(
                            throttle, brake, retarder, steer, hold_gear=hold, downshift=down
                        )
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

    # ------------------------------------------------------------------ render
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

    def episode_metrics(self) -> dict:
        """The episode metrics so far (as in ``info["metrics"]``)."""
        return self._episode.metrics()


__all__ = ["DEFAULT_CONTROL_HZ", "TruckEnv"]
