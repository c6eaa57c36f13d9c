"""The environments: :class:`TruckEnv` on the seed paper's road, on random highways, on any road.

``truckgym/LongDownhill-v0`` is :class:`LongDownhillEnv`, ``truckgym/RandomHighway-v0`` is
:class:`RandomHighwayEnv` (:mod:`truckgym.envs.registration`); :class:`CustomRoadEnv` takes a
:class:`~truckgym.envs.roads.spec.RoadSpec` (not registered). Spaces, rewards, episode end and
the arguments: :class:`~truckgym.envs.truck_env.TruckEnv` and ``docs/envs.md``.
"""

from __future__ import annotations

from collections.abc import Mapping

from gymnasium.utils import EzPickle

from truckgym.envs.reward import RewardWeights
from truckgym.envs.scenario import FixedRoad, LongDownhill, RandomHighway, ScenarioParams
from truckgym.envs.truck_env import DEFAULT_CONTROL_HZ, TruckEnv
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ


class LongDownhillEnv(TruckEnv):
    """``truckgym/LongDownhill-v0``: the seed paper's road (160 m lead-in, 1100 m S-curve of
    R 500 / 528 m, 160 m exit, a descent of ``slope``, 300 m run-out); see :class:`TruckEnv`
    for spaces, rewards, episode end and the arguments.

    ``descent_length`` [m]: the descent, in [500, 40000]; None is the paper road's 2000 m. The
    registered time limit (6000 steps, 600 s at 10 Hz) is made for the 3.7 km road: for a longer
    descent pass ``max_episode_steps`` to ``gymnasium.make``; the same mean of 22 km/h is about
    1.6 steps per metre of road at 10 Hz (the road is 1720 m plus the descent)."""

    def __init__(self, *, slope: float = 0.06, descent_length: float | None = None,
                 roughness_class: str | None = "B",
                 adhesion: str | float = "dry_asphalt",
                 slope_range: tuple[float, float] | None = None,
                 roughness_classes: tuple[str | None, ...] | None = None,
                 adhesion_choices: tuple[str | float, ...] | None = None,
                 initial_speed_range: tuple[float, float] = (40.0, 60.0),
                 brake_temperature_range: tuple[float, float] | None = None,
                 tire_model: str = "lugre", control_hz: float = DEFAULT_CONTROL_HZ,
                 physics_hz: float = DEFAULT_PHYSICS_HZ, action_mode: str = "pedal",
                 reward_weights: RewardWeights | Mapping[str, float] | None = None,
                 render_mode: str | None = None,
                 vehicle: str | VehicleConfig = DEFAULT_VEHICLE, payload: float | None = None,
                 vehicle_choices: tuple[str | VehicleConfig, ...] | None = None,
                 payload_range: tuple[float, float] | None = None,
                 **unknown) -> None:  # fmt: skip
        kw = _arguments(locals())
        scen = ScenarioParams(slope, roughness_class, adhesion, slope_range, roughness_classes,
                              adhesion_choices, initial_speed_range, brake_temperature_range)
        super().__init__(LongDownhill(scen, descent_length), scen, **_split(kw))
        EzPickle.__init__(self, **kw)


class RandomHighwayEnv(TruckEnv):
    """``truckgym/RandomHighway-v0``: a new JTG-conforming random highway every episode
    (5 km, design speed 80 km/h, curves, grades up to 5 %, 70 % of them downhill); ``slope``
    caps abs(grade). See :class:`TruckEnv` for the rest."""

    def __init__(self, *, slope: float | None = None, roughness_class: str | None = "B",
                 adhesion: str | float = "dry_asphalt",
                 slope_range: tuple[float, float] | None = None,
                 roughness_classes: tuple[str | None, ...] | None = None,
                 adhesion_choices: tuple[str | float, ...] | None = None,
                 initial_speed_range: tuple[float, float] = (40.0, 60.0),
                 brake_temperature_range: tuple[float, float] | None = None,
                 tire_model: str = "lugre", control_hz: float = DEFAULT_CONTROL_HZ,
                 physics_hz: float = DEFAULT_PHYSICS_HZ, action_mode: str = "pedal",
                 reward_weights: RewardWeights | Mapping[str, float] | None = None,
                 render_mode: str | None = None,
                 vehicle: str | VehicleConfig = DEFAULT_VEHICLE, payload: float | None = None,
                 vehicle_choices: tuple[str | VehicleConfig, ...] | None = None,
                 payload_range: tuple[float, float] | None = None,
                 **unknown) -> None:  # fmt: skip
        kw = _arguments(locals())
        scen = ScenarioParams(slope, roughness_class, adhesion, slope_range, roughness_classes,
                              adhesion_choices, initial_speed_range, brake_temperature_range)
        super().__init__(RandomHighway(scen), scen, **_split(kw))
        EzPickle.__init__(self, **kw)


class CustomRoadEnv(TruckEnv):
    """The environment on a road the caller specifies in full (``road_spec``: alignment,
    grades, roughness class, adhesion and zones); not registered. See :class:`TruckEnv`."""

    def __init__(self, road_spec, *, initial_speed_range: tuple[float, float] = (40.0, 60.0),
                 brake_temperature_range: tuple[float, float] | None = None,
                 tire_model: str = "lugre", control_hz: float = DEFAULT_CONTROL_HZ,
                 physics_hz: float = DEFAULT_PHYSICS_HZ, action_mode: str = "pedal",
                 reward_weights: RewardWeights | Mapping[str, float] | None = None,
                 render_mode: str | None = None,
                 vehicle: str | VehicleConfig = DEFAULT_VEHICLE, payload: float | None = None,
                 vehicle_choices: tuple[str | VehicleConfig, ...] | None = None,
                 payload_range: tuple[float, float] | None = None,
                 **unknown) -> None:  # fmt: skip
        kw = _arguments(locals())
        scen = ScenarioParams(None, None, "dry_asphalt", initial_speed_range=initial_speed_range,
                              brake_temperature_range=brake_temperature_range)  # fmt: skip
        super().__init__(FixedRoad(road_spec), scen, **_split(kw))
        EzPickle.__init__(self, **kw)


def _arguments(names: dict) -> dict:
    """The constructor's keyword arguments from its ``locals()`` (for EzPickle)."""
    kw = {k: v for k, v in names.items() if k not in ("self", "__class__", "unknown")}
    kw.update(names.get("unknown", {}))
    return kw


def _split(kw: dict) -> dict:
    """The keyword arguments the base class takes (the common ones and any unknown ones)."""
    scenario = {"slope", "descent_length", "roughness_class", "adhesion", "slope_range",
                "roughness_classes", "adhesion_choices", "initial_speed_range",
                "brake_temperature_range", "road_spec"}  # fmt: skip
    return {k: v for k, v in kw.items() if k not in scenario}


__all__ = ["CustomRoadEnv", "LongDownhillEnv", "RandomHighwayEnv"]
