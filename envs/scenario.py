"""Scenarios of the truckgym environments: the road and the initial state, drawn per episode.

:class:`ScenarioParams` holds an environment's scenario arguments, validated (every error names
the argument and its allowed range). A *road source* turns them into a
:class:`~truckgym.envs.roads.spec.RoadSpec` with the environment's generator ``np_random``:

* :class:`LongDownhill` - the seed paper's road (lead-in, S-curve, exit, long downhill, run-out,
  :func:`~truckgym.envs.roads.presets.paper_road`) with the descent's ``slope``, the ISO 8608
  ``roughness_class`` and the surface ``adhesion``;
* :class:`RandomHighway` - :func:`~truckgym.envs.roads.presets.random_highway` alignments within
  the JTG limits, a new one every episode; ``slope`` (optional) caps |grade|;
* :class:`FixedRoad` - a road the caller specifies in full.

With a ``*_range`` / ``*_choices`` argument the quantity is drawn every episode (uniform over
the interval / the choices, in the order slope, roughness class, adhesion); otherwise the fixed
value is used. :func:`draw_initial_state` draws the initial speed and brake temperature. Nothing
here touches numpy's global random state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from truckgym.envs.roads.alignment import MAX_GRADE, GradeSection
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


def _pair(name: str, value, lo: float, hi: float, *, lo_open: bool = False,
          hi_open: bool = False) -> tuple[float, float]:  # fmt: skip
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
    """One of the vehicle's tire models; ``ValueError`` naming ``name``."""
    from truckgym.envs.vehicle.truck import ALL_TIRE_MODELS

    if value not in ALL_TIRE_MODELS:
        raise ValueError(f"{name} must be one of {ALL_TIRE_MODELS}, got {value!r}")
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
            put("slope_range", _pair("slope_range", self.slope_range, 0.0, MAX_GRADE,
                                     lo_open=True))  # fmt: skip
        put("roughness_class", roughness_class("roughness_class", self.roughness_class))
        put("adhesion", adhesion("adhesion", self.adhesion))
        put("roughness_classes", _choices("roughness_classes", self.roughness_classes,
                                          roughness_class))  # fmt: skip
        put("adhesion_choices", _choices("adhesion_choices", self.adhesion_choices, adhesion))
        put("initial_speed_range",
            _pair("initial_speed_range", self.initial_speed_range, 0.0, INITIAL_SPEED_MAX))
        if self.brake_temperature_range is not None:
            from truckgym.envs.vehicle.brakes import BrakeParams

            fail = BrakeParams.from_asset().failure_temperature
            put("brake_temperature_range",
                _pair("brake_temperature_range", self.brake_temperature_range,
                      BRAKE_TEMPERATURE_MIN, fail, hi_open=True))  # fmt: skip

    @property
    def randomised(self) -> bool:
        """True if the road specification is drawn anew every episode."""
        return any(v is not None for v in (self.slope_range, self.roughness_classes,
                                           self.adhesion_choices))  # fmt: skip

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


class LongDownhill:
    """The seed paper's road with the scenario's slope, roughness class and adhesion."""

    name = "paper road"

    def __init__(self, params: ScenarioParams, descent_length: float | None = None):
        if params.slope is None and params.slope_range is None:
            raise ValueError("slope must be a grade in (0, 0.12] for LongDownhill, got None")
        self.params = params
        # [m] None: the paper road's own (2000 m, assets/roads/paper_road.toml)
        self.descent_length = None if descent_length is None else scalar_in_range(
            "descent_length", descent_length, *DESCENT_LENGTH_RANGE)  # fmt: skip
        self._fixed = None if params.randomised else self._spec(
            params.slope, params.roughness_class, params.adhesion)  # fmt: skip

    def _spec(self, slope, road_class, adhesion) -> RoadSpec:
        return paper_road(slope=slope, road_class=road_class, adhesion=adhesion,
                          downhill_length=self.descent_length)  # fmt: skip

    def draw(self, rng: np.random.Generator) -> RoadSpec:
        if self._fixed is not None:
            return self._fixed
        return self._spec(*self.params.draw_surface(rng))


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
        capped = tuple(GradeSection(g.length, math.copysign(min(abs(g.grade), slope), g.grade))
                       for g in spec.vertical)  # fmt: skip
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
