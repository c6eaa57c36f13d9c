"""The environments: :class:`TruckEnv` on the seed paper's road, on random highways, on any road.

``truckgym/LongDownhill-v0`` is :class:`LongDownhillEnv`, ``truckgym/RandomHighway-v0`` is
:class:`RandomHighwayEnv` (:mod:`truckgym.envs.registration`); :class:`CustomRoadEnv` takes a
:class:`~truckgym.envs.roads.spec.RoadSpec` and :class:`JtgDowngradeEnv` lays out a
JTG-conforming multi-segment long downgrade (neither registered). Spaces, rewards, episode end and
the arguments: :class:`~truckgym.envs.truck_env.TruckEnv` and ``docs/envs.md``.
"""

from __future__ import annotations

from collections.abc import Mapping

from gymnasium.utils import EzPickle

from truckgym.envs.reward import RewardWeights
from truckgym.envs.scenario import (
    FixedRoad,
    JtgDowngrade,
    LongDownhill,
    RandomHighway,
    ScenarioParams,
)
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
    1.6 steps per metre of road at 10 Hz (the road is 1720 m plus the descent).

    ``height_difference`` [m]: the descent's drop instead, in (0, 4800]; the descent is then
    ``height_difference / slope`` long (per episode with ``slope_range``), which must be in
    [500, 40000] m for ``slope`` (or both ends of ``slope_range``). A slope table at a fixed
    height difference compares slopes at equal potential energy. Giving both it and
    ``descent_length`` is a ``ValueError``; both None is the paper road."""

    def __init__(
        self,
        *,
        slope: float = 0.06,
        descent_length: float | None = None,
        height_difference: float | None = None,
        roughness_class: str | None = "B",
        adhesion: str | float = "dry_asphalt",
        slope_range: tuple[float, float] | None = None,
        roughness_classes: tuple[str | None, ...] | None = None,
        adhesion_choices: tuple[str | float, ...] | None = None,
        initial_speed_range: tuple[float, float] = (40.0, 60.0),
        brake_temperature_range: tuple[float, float] | None = None,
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
        **unknown,
    ) -> None:
        kw = _arguments(locals())
        scen = ScenarioParams(
            slope,
            roughness_class,
            adhesion,
            slope_range,
            roughness_classes,
            adhesion_choices,
            initial_speed_range,
            brake_temperature_range,
        )
        super().__init__(LongDownhill(scen, descent_length, height_difference), scen, **_split(kw))
        EzPickle.__init__(self, **kw)


class RandomHighwayEnv(TruckEnv):
    """``truckgym/RandomHighway-v0``: a new JTG-conforming random highway every episode
    (5 km, design speed 80 km/h, curves, grades up to 5 %, 70 % of them downhill); ``slope``
    caps abs(grade). See :class:`TruckEnv` for the rest."""

    def __init__(
        self,
        *,
        slope: float | None = None,
        roughness_class: str | None = "B",
        adhesion: str | float = "dry_asphalt",
        slope_range: tuple[float, float] | None = None,
        roughness_classes: tuple[str | None, ...] | None = None,
        adhesion_choices: tuple[str | float, ...] | None = None,
        initial_speed_range: tuple[float, float] = (40.0, 60.0),
        brake_temperature_range: tuple[float, float] | None = None,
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
        **unknown,
    ) -> None:
        kw = _arguments(locals())
        scen = ScenarioParams(
            slope,
            roughness_class,
            adhesion,
            slope_range,
            roughness_classes,
            adhesion_choices,
            initial_speed_range,
            brake_temperature_range,
        )
        super().__init__(RandomHighway(scen), scen, **_split(kw))
        EzPickle.__init__(self, **kw)


class JtgDowngradeEnv(TruckEnv):
    """A JTG-conforming multi-segment long downgrade (not registered): a straight road, 200 m
    level, the descent of ``average_grade`` [-] and ``height_difference`` [m] laid out by
    :func:`~truckgym.envs.roads.downgrade.jtg_downgrade` within the JTG D20 limits for
    ``design_speed`` [km/h] (steep sections, relief sections of at most 3 % between them),
    300 m level. ``layout_seed`` None draws a new layout every episode from ``np_random``; an
    integer fixes it (``downgrade_segments(env.road.spec)`` and ``gsrs_segments`` give its
    sections, for the chained GSRS). No time limit (not registered): the defaults make an 8 km
    road, about 13000 steps at the 22 km/h mean of LongDownhill's limit. See :class:`TruckEnv`
    for the rest."""

    def __init__(
        self,
        *,
        average_grade: float = 0.04,
        height_difference: float = 300.0,
        design_speed: float = 80.0,
        layout_seed: int | None = None,
        roughness_class: str | None = "B",
        adhesion: str | float = "dry_asphalt",
        roughness_classes: tuple[str | None, ...] | None = None,
        adhesion_choices: tuple[str | float, ...] | None = None,
        initial_speed_range: tuple[float, float] = (40.0, 60.0),
        brake_temperature_range: tuple[float, float] | None = None,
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
        **unknown,
    ) -> None:
        kw = _arguments(locals())
        scen = ScenarioParams(
            None,
            roughness_class,
            adhesion,
            None,
            roughness_classes,
            adhesion_choices,
            initial_speed_range,
            brake_temperature_range,
        )
        source = JtgDowngrade(scen, average_grade, height_difference, design_speed, layout_seed)
        super().__init__(source, scen, **_split(kw, keep=unknown))  # e.g. slope: unknown here
        EzPickle.__init__(self, **kw)


class CustomRoadEnv(TruckEnv):
    """The environment on a road the caller specifies in full (``road_spec``: alignment,
    grades, roughness class, adhesion and zones); not registered. See :class:`TruckEnv`."""

    def __init__(
        self,
        road_spec,
        *,
        initial_speed_range: tuple[float, float] = (40.0, 60.0),
        brake_temperature_range: tuple[float, float] | None = None,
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
        **unknown,
    ) -> None:
        kw = _arguments(locals())
        scen = ScenarioParams(
            None,
            None,
            "dry_asphalt",
            initial_speed_range=initial_speed_range,
            brake_temperature_range=brake_temperature_range,
        )
        super().__init__(FixedRoad(road_spec), scen, **_split(kw))
        EzPickle.__init__(self, **kw)


def _arguments(names: dict) -> dict:
    """The constructor's keyword arguments from its ``locals()`` (for EzPickle)."""
    kw = {k: v for k, v in names.items() if k not in ("self", "__class__", "unknown")}
    kw.update(names.get("unknown", {}))
    return kw


def _split(kw: dict, keep=()) -> dict:
    """The keyword arguments the base class takes (the common ones and any unknown ones, and
    those of ``keep`` even if another env's scenario takes them: the base refuses them)."""
    scenario = {
        "slope",
        "descent_length",
        "roughness_class",
        "adhesion",
        "slope_range",
        "roughness_classes",
        "adhesion_choices",
        "initial_speed_range",
        "brake_temperature_range",
        "road_spec",
        "height_difference",
        "average_grade",
        "design_speed",
        "layout_seed",
    }
    return {k: v for k, v in kw.items() if k not in scenario or k in keep}


__all__ = ["CustomRoadEnv", "JtgDowngradeEnv", "LongDownhillEnv", "RandomHighwayEnv"]
