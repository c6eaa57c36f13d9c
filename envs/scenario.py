"""Scenarios of the truckgym environments: the road and the initial state, drawn per episode.

:class:`ScenarioParams` holds an environment's scenario arguments, validated (every error names
the argument and its allowed range). A *road source* turns them into a
:class:`~truckgym.envs.roads.spec.RoadSpec` with the environment's generator ``np_random``:

* :class:`LongDownhill` - the seed paper's road (lead-in, S-curve, exit, long downhill, run-out,
  :func:`~truckgym.envs.roads.presets.paper_road`) with the descent's ``slope``, the ISO 8608
  ``roughness_class`` and the surface ``adhesion``; the descent ``descent_length`` long, or
  ``height_difference / slope`` (a fixed drop, or one drawn per episode from
  ``height_difference_range``);
* :class:`RandomHighway` - :func:`~truckgym.envs.roads.presets.random_highway` alignments within
  the JTG limits, a new one every episode; ``slope`` (optional) caps |grade|;
* :class:`JtgDowngrade` - a JTG-conforming multi-segment long downgrade
  (:func:`~truckgym.envs.roads.downgrade.jtg_downgrade`) of an average grade and a height
  difference, a new layout every episode or the one of ``layout_seed``;
* :class:`FixedRoad` - a road the caller specifies in full.

With a ``*_range`` / ``*_choices`` argument the quantity is drawn every episode (uniform over
the interval / the choices, in the order slope, roughness class, adhesion, then LongDownhill's
height difference); otherwise the fixed value is used. :func:`draw_initial_state` draws the
initial speed and brake temperature. Nothing here touches numpy's global random state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from truckgym.envs.roads.alignment import MAX_GRADE, GradeSection
from truckgym.envs.roads.downgrade import HEIGHT_DIFFERENCE_RANGE, jtg_downgrade
from truckgym.envs.roads.presets import paper_road, random_highway
from truckgym.envs.roads.roughness import CLASSES
from truckgym.envs.roads.spec import RoadSpec
from truckgym.envs.roads.surface import theta_of
from truckgym.envs.spec import TARGET_SPEED_RANGE
from truckgym.envs.validation import scalar_in_range

#: [km/h] initial speeds allowed: the top of the target-speed action range
INITIAL_SPEED_MAX = TARGET_SPEED_RANGE[1]
#: [C] coldest initial brake temperature allowed (the observation's lower bound)
BRAKE_TEMPERATURE_MIN = -40.0


def _pair(
    name: str, value, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False
) -> tuple[float, float]:
    """A (low, high) interval inside [lo, hi] with low <= high."""
    try:
        a, b = value
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}") from exc
    a = scalar_in_range(f"{name}[0]", a, lo, hi, lo_open=lo_open, hi_open=hi_open)
    b = scalar_in_range(f"{name}[1]", b, lo, hi, lo_open=lo_open, hi_open=hi_open)
    if a > b:
        raise ValueError(f"{name} must have low <= high, got {value!r}")
    return a, b


def roughness_class(name: str, value) -> str | None:
    """An ISO 8608 class A-H, or None for a smooth road; ``ValueError`` naming ``name``."""
    if value is None or (isinstance(value, str) and value in CLASSES):
        return value
    raise ValueError(f"{name} must be one of {', '.join(CLASSES)} or None (smooth), got {value!r}")


def adhesion(name: str, value) -> str | float:
    """A surface condition name or theta in (0, 1.2] [-]; ``ValueError`` naming ``name``."""
    theta_of(value, name)  # raises naming the argument
    return value if isinstance(value, str) else float(value)


def tire_model(name: str, value) -> str:
    """One of the vehicle's tire models (the registered ones of
    :func:`~truckgym.envs.tires.register_tire_model`, or ``"bullet"``); ``ValueError`` naming
    ``name``."""
    from truckgym.envs.tires import tire_model_names

    names = (*tire_model_names(), "bullet")
    if not isinstance(value, str) or value not in names:
        raise ValueError(f"{name} must be one of {names}, got {value!r}")
    return value


def _choices(name: str, value, check) -> tuple | None:
    if value is None:
        return None
    if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
        raise ValueError(f"{name} must be a sequence of choices, got {value!r}")
    out = tuple(check(f"{name}[{i}]", v) for i, v in enumerate(value))
    if not out:
        raise ValueError(f"{name} must hold at least one choice, got {value!r}")
    return out


@dataclass(frozen=True)
class ScenarioParams:
    """Scenario arguments of an environment (validated; units in the comments).

    ``slope`` is the descent's grade (positive number, the road goes down) for
    :class:`LongDownhill` and the largest |grade| for :class:`RandomHighway` (``None``: JTG's
    maximum for the design speed)."""

    slope: float | None = 0.06  # [-]
    roughness_class: str | None = "B"  # ISO 8608 class, None = smooth
    adhesion: str | float = "dry_asphalt"  # condition name or theta [-]
    slope_range: tuple[float, float] | None = None  # [-] drawn uniformly per episode
    roughness_classes: tuple[str | None, ...] | None = None  # drawn uniformly per episode
    adhesion_choices: tuple[str | float, ...] | None = None  # drawn uniformly per episode
    initial_speed_range: tuple[float, float] = (40.0, 60.0)  # [km/h]
    brake_temperature_range: tuple[float, float] | None = None  # [C], None = ambient

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        if self.slope is not None:
            put("slope", scalar_in_range("slope", self.slope, 0.0, MAX_GRADE, lo_open=True))
        if self.slope_range is not None:
            put("slope_range", _pair("slope_range", self.slope_range, 0.0, MAX_GRADE, lo_open=True))
        put("roughness_class", roughness_class("roughness_class", self.roughness_class))
        put("adhesion", adhesion("adhesion", self.adhesion))
        put(
            "roughness_classes",
            _choices("roughness_classes", self.roughness_classes, roughness_class),
        )
        put("adhesion_choices", _choices("adhesion_choices", self.adhesion_choices, adhesion))
        put(
            "initial_speed_range",
            _pair("initial_speed_range", self.initial_speed_range, 0.0, INITIAL_SPEED_MAX),
        )
        if self.brake_temperature_range is not None:
            from truckgym.envs.vehicle.brakes import BrakeParams

            fail = BrakeParams.from_asset().failure_temperature
            put(
                "brake_temperature_range",
                _pair(
                    "brake_temperature_range",
                    self.brake_temperature_range,
                    BRAKE_TEMPERATURE_MIN,
                    fail,
                    hi_open=True,
                ),
            )

    @property
    def randomised(self) -> bool:
        """True if the road specification is drawn anew every episode."""
        return any(
            v is not None for v in (self.slope_range, self.roughness_classes, self.adhesion_choices)
        )

    def draw_surface(self, rng: np.random.Generator) -> tuple[float | None, str | None, object]:
        """(slope, roughness class, adhesion) of this episode, drawn where a range is given."""
        slope = self.slope if self.slope_range is None else float(rng.uniform(*self.slope_range))
        rc = self.roughness_class
        if self.roughness_classes is not None:
            rc = self.roughness_classes[int(rng.integers(len(self.roughness_classes)))]
        surface = self.adhesion
        if self.adhesion_choices is not None:
            surface = self.adhesion_choices[int(rng.integers(len(self.adhesion_choices)))]
        return slope, rc, surface


#: [m] allowed descent lengths: from one that still holds the JTG vertical curves of a 12 %
#: grade change (about 360 m at 80 km/h) to 40 km, the longest mountain descents of Chinese
#: highways (the whole road then stays inside the observation's 50 km distance bound)
DESCENT_LENGTH_RANGE = (500.0, 40000.0)


def _height_difference(value, params: ScenarioParams) -> float:
    """``height_difference`` [m] in (0, 4800], checked so that ``height_difference / slope`` is
    in :data:`DESCENT_LENGTH_RANGE` for the fixed slope or both ends of ``slope_range``."""
    h = scalar_in_range("height_difference", value, *HEIGHT_DIFFERENCE_RANGE, lo_open=True)
    lo, hi = DESCENT_LENGTH_RANGE
    if params.slope_range is None:
        checks = [("slope", params.slope)]
    else:
        checks = [(f"slope_range[{i}]", g) for i, g in enumerate(params.slope_range)]
    for name, g in checks:
        length = h / g  # [m]
        if not lo <= length <= hi:
            raise ValueError(
                f"height_difference / {name} = {length:.6g} m must be in [{lo:g}, {hi:g}] m (the "
                f"descent_length range), got height_difference={value!r} with {name}={g!r}"
            )
    return h


def _height_difference_range(value, params: ScenarioParams) -> tuple[float, float]:
    """``height_difference_range`` [m], a (low, high) pair in (0, 4800], checked so that every
    drawn descent ``height_difference / slope`` is in :data:`DESCENT_LENGTH_RANGE` (the lowest
    drop at the steepest slope, the highest at the shallowest)."""
    name = "height_difference_range"
    h_lo, h_hi = _pair(name, value, *HEIGHT_DIFFERENCE_RANGE, lo_open=True)
    g_lo, g_hi = (params.slope,) * 2 if params.slope_range is None else params.slope_range
    lo, hi = DESCENT_LENGTH_RANGE
    shortest, longest = h_lo / g_hi, h_hi / g_lo  # [m]
    if shortest < lo or longest > hi:
        raise ValueError(
            f"{name} / slope must give descents in [{lo:g}, {hi:g}] m (the descent_length "
            f"range), got {name}={value!r} with slopes {g_lo:g}-{g_hi:g}: "
            f"{shortest:.6g}-{longest:.6g} m"
        )
    return h_lo, h_hi


class LongDownhill:
    """The seed paper's road with the scenario's slope, roughness class and adhesion; the
    descent's length is ``descent_length``, or ``height_difference / slope`` (the same drop at
    every slope, so a slope table at fixed height difference compares slopes at equal energy),
    or ``height_difference_range`` [m]: a drop drawn uniformly every episode (after the
    surface), the descent ``drop / slope`` long."""

    name = "paper road"

    def __init__(
        self,
        params: ScenarioParams,
        descent_length: float | None = None,
        height_difference: float | None = None,
        height_difference_range: tuple[float, float] | None = None,
    ):
        if params.slope is None and params.slope_range is None:
            raise ValueError("slope must be a grade in (0, 0.12] for LongDownhill, got None")
        if descent_length is not None and height_difference is not None:
            raise ValueError(
                "give descent_length or height_difference, not both (descent_length = "
                f"height_difference / slope), got descent_length={descent_length!r} and "
                f"height_difference={height_difference!r}"
            )
        fixed = height_difference if descent_length is None else descent_length
        if height_difference_range is not None and fixed is not None:
            raise ValueError(
                "give height_difference_range or a fixed descent_length / height_difference, "
                f"not both, got height_difference_range={height_difference_range!r}, "
                f"descent_length={descent_length!r}, height_difference={height_difference!r}"
            )
        self.params = params
        # [m] None: the paper road's own (2000 m, assets/roads/paper_road.toml)
        self.descent_length = (
            None
            if descent_length is None
            else scalar_in_range("descent_length", descent_length, *DESCENT_LENGTH_RANGE)
        )
        # [m] the descent's drop instead: its length is height_difference / slope
        self.height_difference = (
            None if height_difference is None else _height_difference(height_difference, params)
        )
        # [m] (low, high): the drop drawn per episode instead
        self.height_difference_range = (
            None
            if height_difference_range is None
            else _height_difference_range(height_difference_range, params)
        )
        self._fixed = (
            None
            if params.randomised or self.height_difference_range is not None
            else self._spec(params.slope, params.roughness_class, params.adhesion)
        )

    def length_for(self, slope: float) -> float | None:
        """The descent's length [m] at ``slope``: ``descent_length``, or ``height_difference /
        slope``; None for the paper road's own."""
        if self.height_difference is None:
            return self.descent_length
        return self.height_difference / slope

    def _spec(self, slope, road_class, adhesion, height=None) -> RoadSpec:
        return paper_road(
            slope=slope,
            road_class=road_class,
            adhesion=adhesion,
            downhill_length=self.length_for(slope) if height is None else height / slope,
        )

    def draw(self, rng: np.random.Generator) -> RoadSpec:
        if self._fixed is not None:
            return self._fixed
        surface = self.params.draw_surface(rng)
        h = self.height_difference_range
        return self._spec(*surface, None if h is None else float(rng.uniform(*h)))


class RandomHighway:
    """A new :func:`random_highway` alignment every episode (the JTG design speed, length and
    downhill share are those of the preset); ``slope`` caps |grade| of every section."""

    name = "random highway"

    def __init__(self, params: ScenarioParams):
        self.params = params

    def draw(self, rng: np.random.Generator) -> RoadSpec:
        slope, rc, adh = self.params.draw_surface(rng)
        spec = random_highway(rng, road_class=rc, adhesion=adh)
        if slope is None or all(abs(g.grade) <= slope for g in spec.vertical):
            return spec
        capped = tuple(
            GradeSection(g.length, math.copysign(min(abs(g.grade), slope), g.grade))
            for g in spec.vertical
        )
        # shallower grades only shorten the vertical curves and lengthen the JTG maximum
        # section lengths, so the capped spec stays valid (RoadSpec re-checks it)
        return replace(spec, vertical=capped, name=f"{spec.name}, |grade| <= {100 * slope:g} %")


class FixedRoad:
    """The same road specification every episode."""

    name = "fixed road"

    def __init__(self, spec: RoadSpec):
        if not isinstance(spec, RoadSpec):
            raise ValueError(f"road_spec must be a RoadSpec, got {type(spec).__name__}")
        self.spec = spec

    def draw(self, rng: np.random.Generator) -> RoadSpec:
        return self.spec


class JtgDowngrade:
    """A JTG-conforming multi-segment long downgrade
    (:func:`~truckgym.envs.roads.downgrade.jtg_downgrade`: straight, ``average_grade`` [-],
    ``height_difference`` [m], ``design_speed`` [km/h]) with the scenario's roughness class and
    adhesion. ``layout_seed`` None: a new layout every episode, drawn from the episode's
    generator; an integer >= 0: the layout of that seed every episode (the road is reused when
    nothing else is drawn)."""

    name = "JTG downgrade"

    def __init__(
        self,
        params: ScenarioParams,
        average_grade: float = 0.04,
        height_difference: float = 300.0,
        design_speed: float = 80.0,
        layout_seed: int | None = None,
    ):
        if layout_seed is not None and (
            isinstance(layout_seed, bool)
            or not isinstance(layout_seed, (int, np.integer))
            or layout_seed < 0
        ):
            raise ValueError(f"layout_seed must be None or an integer >= 0, got {layout_seed!r}")
        self.params = params
        self.average_grade, self.height_difference = average_grade, height_difference
        self.design_speed = design_speed
        self.layout_seed = None if layout_seed is None else int(layout_seed)
        # one layout now, so that a bad argument or an impossible average fails at construction
        probe = self._spec(
            np.random.default_rng(0 if layout_seed is None else layout_seed),
            params.roughness_class,
            params.adhesion,
        )
        self._fixed = probe if layout_seed is not None and not params.randomised else None

    def _spec(self, rng, road_class, adhesion) -> RoadSpec:
        return jtg_downgrade(
            self.average_grade,
            self.height_difference,
            self.design_speed,
            rng,
            road_class=road_class,
            adhesion=adhesion,
        )

    def draw(self, rng: np.random.Generator) -> RoadSpec:
        if self._fixed is not None:
            return self._fixed
        _, rc, adh = self.params.draw_surface(rng)
        layout = rng if self.layout_seed is None else np.random.default_rng(self.layout_seed)
        return self._spec(layout, rc, adh)


def road_seed_option(options: dict | None) -> int | None:
    """The ``road_seed`` of a reset's ``options`` (None without one): the seed of the road's
    random parts, instead of one drawn from the episode's generator. ``ValueError`` naming a
    bad value or any other key."""
    if not options:
        return None
    if set(options) != {"road_seed"}:
        raise ValueError(f"options takes only 'road_seed', got {sorted(options)}")
    k = options["road_seed"]
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise ValueError(f"options['road_seed'] must be an integer >= 0, got {k!r}")
    return int(k)


def descent_info(road) -> dict | None:
    """The road's longest descent as ``info["descent"]`` gives it: ``start`` and ``end``
    stations [m] and the mean ``grade`` [-] (< 0) between them; None for a road without one."""
    extent = road.downhill_extent
    if extent is None:
        return None
    s0, s1 = extent
    grade = float(road.elevation(s1) - road.elevation(s0)) / (s1 - s0)
    return {"start": float(s0), "end": float(s1), "grade": grade}


def draw_initial_state(p: ScenarioParams, rng: np.random.Generator) -> tuple[float, float | None]:
    """Initial speed [m/s] and brake temperature [C] (``None``: the brakes' ambient)."""
    speed = float(rng.uniform(*p.initial_speed_range)) / 3.6
    temp = None
    if p.brake_temperature_range is not None:
        temp = float(rng.uniform(*p.brake_temperature_range))
    return speed, temp


__all__ = [
    "BRAKE_TEMPERATURE_MIN",
    "INITIAL_SPEED_MAX",
    "FixedRoad",
    "JtgDowngrade",
    "LongDownhill",
    "RandomHighway",
    "ScenarioParams",
    "adhesion",
    "descent_info",
    "draw_initial_state",
    "road_seed_option",
    "roughness_class",
    "tire_model",
]
