"""The environments: :class:`TruckEnv` on the seed paper's road, on random highways, on any road.

``truckgym/LongDownhill-v0`` and ``-v1`` are :class:`LongDownhillEnv`,
``truckgym/RandomHighway-v0`` and ``-v1`` are :class:`RandomHighwayEnv` (``-v1``: other
defaults, :mod:`truckgym.envs.registration`); :class:`CustomRoadEnv` takes a
:class:`~truckgym.envs.roads.spec.RoadSpec` and :class:`JtgDowngradeEnv` lays out a
JTG-conforming multi-segment long downgrade (neither registered). Spaces, rewards, episode end and
the arguments: :class:`~truckgym.envs.truck_env.TruckEnv` and ``docs/envs.md``.
"""

from __future__ import annotations

from gymnasium.utils import EzPickle

from truckgym.envs.scenario import (
    FixedRoad,
    JtgDowngrade,
    LongDownhill,
    RandomHighway,
    ScenarioParams,
)
from truckgym.envs.truck_env import TruckEnv

#: scenario arguments (:class:`ScenarioParams` fields) of the road's surface, drawn or fixed
_SURFACE = ("roughness_class", "adhesion", "roughness_classes", "adhesion_choices")
#: scenario arguments of the initial state: [km/h], [C]
_START = ("initial_speed_range", "brake_temperature_range")


#: the road sources' arguments: an environment given one that another environment's road takes
#: ignores it (:class:`JtgDowngradeEnv` refuses them)
def _scenario(kwargs: dict, names: tuple[str, ...], **fixed) -> tuple[ScenarioParams, dict]:
    """The :class:`ScenarioParams` of ``fixed`` and of the keywords of ``kwargs`` named in
    ``names`` (its own defaults for the others), and the keywords left for :class:`TruckEnv`."""
    taken = {k: kwargs[k] for k in names if k in kwargs}
    return ScenarioParams(**fixed, **taken), {k: v for k, v in kwargs.items() if k not in taken}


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
    ``descent_length`` is a ``ValueError``; both None is the paper road.

    ``height_difference_range`` [m]: (low, high) in (0, 4800], a drop drawn uniformly every
    episode (from ``np_random``, after the slope and the surface); every descent it can give,
    low / steepest slope to high / shallowest, must be in [500, 40000] m (``ValueError`` naming
    it otherwise). Not with ``descent_length`` or ``height_difference``. For a training
    distribution of drops and grades; the time limit must then cover the longest descent.

    Keyword arguments: ``slope`` [-], ``descent_length``, ``height_difference``,
    ``height_difference_range``, the other
    fields of :class:`~truckgym.envs.scenario.ScenarioParams` (``roughness_class``,
    ``adhesion``, ``slope_range``, ``roughness_classes``, ``adhesion_choices``,
    ``initial_speed_range``, ``brake_temperature_range``) and those of
    :class:`~truckgym.envs.options.EnvOptions`."""

    def __init__(
        self,
        *,
        slope: float = 0.06,
        descent_length: float | None = None,
        height_difference: float | None = None,
        height_difference_range: tuple[float, float] | None = None,
        **kwargs,
    ) -> None:
        scen, options = _scenario(kwargs, (*_SURFACE, "slope_range", *_START), slope=slope)
        source = LongDownhill(scen, descent_length, height_difference, height_difference_range)
        super().__init__(source, scen, **options)
        EzPickle.__init__(
            self,
            slope=slope,
            descent_length=descent_length,
            height_difference=height_difference,
            height_difference_range=height_difference_range,
            **kwargs,
        )


class RandomHighwayEnv(TruckEnv):
    """``truckgym/RandomHighway-v0``: a new JTG-conforming random highway every episode
    (5 km, design speed 80 km/h, curves, grades up to 5 %, 70 % of them downhill); ``slope``
    caps abs(grade). See :class:`TruckEnv` for the rest.

    Keyword arguments: ``slope`` [-] (None: no cap), the other fields of
    :class:`~truckgym.envs.scenario.ScenarioParams` and those of
    :class:`~truckgym.envs.options.EnvOptions`."""

    def __init__(self, *, slope: float | None = None, **kwargs) -> None:
        scen, options = _scenario(kwargs, (*_SURFACE, "slope_range", *_START), slope=slope)
        super().__init__(RandomHighway(scen), scen, **options)
        EzPickle.__init__(self, slope=slope, **kwargs)


class JtgDowngradeEnv(TruckEnv):
    """A JTG-conforming multi-segment long downgrade (not registered): a straight road, 200 m
    level, the descent of ``average_grade`` [-] and ``height_difference`` [m] laid out by
    :func:`~truckgym.envs.roads.downgrade.jtg_downgrade` within the JTG D20 limits for
    ``design_speed`` [km/h] (steep sections, relief sections of at most 3 % between them),
    300 m level. ``layout_seed`` None draws a new layout every episode from ``np_random``; an
    integer fixes it (``downgrade_segments(env.road.spec)`` and ``gsrs_segments`` give its
    sections, for the chained GSRS). No time limit (not registered): the defaults make an 8 km
    road, about 13000 steps at the 22 km/h mean of LongDownhill's limit. See :class:`TruckEnv`
    for the rest.

    Keyword arguments: ``average_grade``, ``height_difference``, ``design_speed``,
    ``layout_seed``, the fields of :class:`~truckgym.envs.scenario.ScenarioParams` but ``slope``
    and ``slope_range`` (refused: the layout sets the grades), and those of
    :class:`~truckgym.envs.options.EnvOptions`."""

    def __init__(
        self,
        *,
        average_grade: float = 0.04,
        height_difference: float = 300.0,
        design_speed: float = 80.0,
        layout_seed: int | None = None,
        **kwargs,
    ) -> None:
        scen, options = _scenario(kwargs, (*_SURFACE, *_START), slope=None)
        source = JtgDowngrade(scen, average_grade, height_difference, design_speed, layout_seed)
        super().__init__(source, scen, **options)
        EzPickle.__init__(
            self,
            average_grade=average_grade,
            height_difference=height_difference,
            design_speed=design_speed,
            layout_seed=layout_seed,
            **kwargs,
        )


class CustomRoadEnv(TruckEnv):
    """The environment on a road the caller specifies in full (``road_spec``: alignment,
    grades, roughness class, adhesion and zones); not registered. See :class:`TruckEnv`.

    Keyword arguments: ``initial_speed_range``, ``brake_temperature_range`` (of
    :class:`~truckgym.envs.scenario.ScenarioParams`) and those of
    :class:`~truckgym.envs.options.EnvOptions`."""

    def __init__(self, road_spec, **kwargs) -> None:
        scen, options = _scenario(kwargs, _START, slope=None, roughness_class=None)
        super().__init__(FixedRoad(road_spec), scen, **options)
        EzPickle.__init__(self, road_spec=road_spec, **kwargs)


__all__ = ["CustomRoadEnv", "JtgDowngradeEnv", "LongDownhillEnv", "RandomHighwayEnv"]
