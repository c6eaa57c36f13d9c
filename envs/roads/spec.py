"""The road specification: a frozen, validated description from which a road is generated.

``Road.build(spec, rng)`` turns a :class:`RoadSpec` and a random generator into the road; the
spec alone fixes the geometry, the generator only the roughness realisation (and, for
:func:`~truckgym.envs.roads.presets.random_highway`, the drawn alignment).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from truckgym.envs.params import check_fields_finite, from_asset, unit
from truckgym.envs.roads.alignment import (
    Element,
    GradeSection,
    HorizontalAlignment,
    VerticalAlignment,
)
from truckgym.envs.roads.design import DesignLimits
from truckgym.envs.roads.roughness import CLASSES, spectrum_constants
from truckgym.envs.roads.surface import AdhesionZone, theta_of

#: Roads longer than this are refused: beyond it the PyBullet corridor would need streaming.
MAX_LENGTH = 50_000.0  # [m]
#: Steepest explicit cross slope (superelevation) a road may carry [-].
MAX_CROSS_SLOPE = 0.15


def _in(obj, name: str, lo: float, hi: float) -> None:
    v = getattr(obj, name)
    if not lo <= v <= hi:
        raise ValueError(f"{type(obj).__name__}.{name} must be in [{lo:g}, {hi:g}], got {v!r}")


@dataclass(frozen=True)
class CrossSection:
    """Carriageway, shoulders and verges; single crossfall draining to the right edge.

    Lateral offset ``d`` is positive to the left of the centreline. The carriageway spans
    ``|d| <= n_lanes * lane_width / 2``, the hard shoulders the next ``shoulder_width``, and the
    verges, which fall away outwards at ``verge_slope``, the next ``verge_width``.
    """

    lane_width: float = field(metadata=unit("m", "width of one lane"))
    n_lanes: int = field(metadata=unit("-", "lanes on the carriageway"))
    travel_lane: int = field(metadata=unit("-", "the truck's lane, 0 = rightmost"))
    shoulder_width: float = field(metadata=unit("m", "paved shoulder each side"))
    verge_width: float = field(metadata=unit("m", "unpaved verge each side"))
    crossfall: float = field(metadata=unit("-", "normal cross slope on tangents"))
    max_superelevation: float = field(metadata=unit("-", "e_max on curves"))
    verge_slope: float = field(metadata=unit("-", "outward fall of the verge"))
    verge_condition: str | float = field(metadata=unit("-", "surface condition of the verge"))
    #: the travel lane's centre, when it is not where ``n_lanes``/``travel_lane`` put it (an
    #: imported road's lane, measured from its reference line); ``None``: the derived centre
    lane_offset: float | None = field(default=None, metadata=unit("m", "travel-lane centre"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        for n in ("n_lanes", "travel_lane"):
            if not isinstance(getattr(self, n), int) or isinstance(getattr(self, n), bool):
                raise ValueError(f"CrossSection.{n} must be an int, got {getattr(self, n)!r}")
        _in(self, "lane_width", 2.5, 5.0)
        _in(self, "n_lanes", 1, 6)
        _in(self, "travel_lane", 0, self.n_lanes - 1)
        _in(self, "shoulder_width", 0.0, 5.0)
        _in(self, "verge_width", 0.0, 30.0)
        _in(self, "crossfall", 0.0, 0.06)
        _in(self, "max_superelevation", self.crossfall, 0.12)
        _in(self, "verge_slope", 0.0, 0.5)
        theta_of(self.verge_condition, "CrossSection.verge_condition")
        if self.lane_offset is not None:
            lo = self.paved_half_width - 0.5 * self.lane_width
            if isinstance(self.lane_offset, bool) or not -lo <= self.lane_offset <= lo:
                raise ValueError(
                    f"CrossSection.lane_offset must be in [{-lo:g}, {lo:g}] m (the lane within "
                    f"the paved width), got {self.lane_offset!r}"
                )

    @classmethod
    def default(cls, **overrides) -> CrossSection:
        """The default section of ``assets/roads/cross_section.toml``."""
        return from_asset(cls, "roads/cross_section.toml", **overrides)

    @property
    def half_width(self) -> float:
        """Half the carriageway width [m]."""
        return 0.5 * self.n_lanes * self.lane_width

    @property
    def paved_half_width(self) -> float:
        """Carriageway plus shoulder, each side [m]."""
        return self.half_width + self.shoulder_width

    @property
    def corridor_half_width(self) -> float:
        """Everything the terrain builds, each side [m]."""
        return self.paved_half_width + self.verge_width

    @property
    def lane_centre(self) -> float:
        """Lateral offset of the travel lane's centre [m]."""
        if self.lane_offset is not None:
            return float(self.lane_offset)
        return -self.half_width + (self.travel_lane + 0.5) * self.lane_width


@dataclass(frozen=True)
class RoughnessSpec:
    """ISO 8608 roughness of the two wheel tracks of the travel lane (``road_class=None``:
    a smooth road). Band limits default to the ISO band of ``assets/roads/iso8608.toml``."""

    road_class: str | None = field(metadata=unit("-", "ISO 8608 class A-H, or None"))
    dx: float = field(metadata=unit("m", "profile sample spacing along the station"))
    track_width: float = field(metadata=unit("m", "distance between the two wheel tracks"))
    n_min: float | None = field(default=None, metadata=unit("1/m", "lowest spatial frequency"))
    n_max: float | None = field(default=None, metadata=unit("1/m", "highest spatial frequency"))

    def __post_init__(self) -> None:
        if self.road_class is not None and (
            not isinstance(self.road_class, str) or self.road_class not in CLASSES
        ):
            raise ValueError(
                f"RoughnessSpec.road_class must be one of {', '.join(CLASSES)} or None, "
                f"got {self.road_class!r}"
            )
        check_fields_finite(self)
        _in(self, "dx", 0.01, 1.0)
        _in(self, "track_width", 0.5, 3.0)
        spec = spectrum_constants()
        lo = spec["n_min"] if self.n_min is None else self.n_min
        hi = spec["n_max"] if self.n_max is None else self.n_max
        nyquist = 0.5 / self.dx
        if not 0.0 < lo < hi <= nyquist:
            raise ValueError(
                f"RoughnessSpec band must satisfy 0 < n_min < n_max <= Nyquist 1/(2 dx) = "
                f"{nyquist:g} 1/m, got n_min={lo!r}, n_max={hi!r}"
            )

    @classmethod
    def default(cls, **overrides) -> RoughnessSpec:
        """Defaults of ``assets/roads/roughness.toml``."""
        return from_asset(cls, "roads/roughness.toml", **overrides)


@dataclass(frozen=True)
class Placement:
    """The pose of a road's local frame in the world of its source file: the local origin
    (station 0 on the centreline, where the road's own z is 0) is at ``(x, y, z)`` and the local
    +x axis points along ``heading``."""

    x: float = field(default=0.0, metadata=unit("m", "world x of the start"))
    y: float = field(default=0.0, metadata=unit("m", "world y of the start"))
    z: float = field(default=0.0, metadata=unit("m", "world elevation of the start"))
    heading: float = field(default=0.0, metadata=unit("rad", "world heading of the start"))
    geo_reference: str = ""  # the file's PROJ string or WKT, "" if it had none

    def __post_init__(self) -> None:
        check_fields_finite(self)

    def to_world(self, x, y, z=0.0):
        """World (x, y, z) of local points [m]."""
        ch, sh = math.cos(self.heading), math.sin(self.heading)
        return self.x + ch * x - sh * y, self.y + sh * x + ch * y, self.z + z


@dataclass(frozen=True)
class RoadSpec:
    """Everything that defines a road except the roughness realisation.

    ``horizontal`` and ``vertical`` must have the same total length. ``vertical_curve_lengths``
    (one per PVI, metres) default to the JTG crest/sag radius for the design speed times the
    grade change. ``surface`` is the condition of the carriageway and shoulders; ``zones``
    override it (in order) on patches; the verges carry ``cross_section.verge_condition``.
    """

    horizontal: tuple[Element, ...]
    vertical: tuple[GradeSection, ...]
    design_speed: float = field(default=80.0, metadata=unit("km/h", "JTG design speed"))
    cross_section: CrossSection = field(default_factory=CrossSection.default)
    roughness: RoughnessSpec = field(default_factory=RoughnessSpec.default)
    surface: str | float = "dry_asphalt"
    zones: tuple[AdhesionZone, ...] = ()
    vertical_curve_lengths: tuple[float, ...] | None = None
    name: str = ""
    #: explicit cross slope dz/dd [-] as ((station [m], slope), ...), linear in between (an
    #: imported road's superelevation); ``None``: crossfall and superelevation from the design
    #: rules (:class:`CrossSection`, AASHTO method 1)
    cross_slope: tuple[tuple[float, float], ...] | None = None
    #: where the road's local frame (start at the origin heading +x, z = 0) sits in the world
    #: of the file it came from (``None``: nowhere else)
    placement: Placement | None = None

    def __post_init__(self) -> None:
        for n in ("horizontal", "vertical", "zones"):
            object.__setattr__(self, n, tuple(getattr(self, n)))
        if self.vertical_curve_lengths is not None:
            object.__setattr__(
                self, "vertical_curve_lengths", tuple(float(v) for v in self.vertical_curve_lengths)
            )
        if not self.horizontal or not all(isinstance(e, Element) for e in self.horizontal):
            raise ValueError("RoadSpec.horizontal must be a non-empty sequence of Element")
        if not self.vertical or not all(isinstance(g, GradeSection) for g in self.vertical):
            raise ValueError("RoadSpec.vertical must be a non-empty sequence of GradeSection")
        if not all(isinstance(z, AdhesionZone) for z in self.zones):
            raise ValueError("RoadSpec.zones must be a sequence of AdhesionZone")
        if not isinstance(self.cross_section, CrossSection):
            raise ValueError("RoadSpec.cross_section must be a CrossSection")
        if not isinstance(self.roughness, RoughnessSpec):
            raise ValueError("RoadSpec.roughness must be a RoughnessSpec")
        v = self.design_speed
        if not (isinstance(v, (int, float)) and math.isfinite(v) and 20.0 <= v <= 120.0):
            raise ValueError(f"RoadSpec.design_speed must be in [20, 120] km/h, got {v!r}")
        limits = self.limits
        length = self.length
        if not 1.0 <= length <= MAX_LENGTH:
            raise ValueError(f"RoadSpec length must be in [1, {MAX_LENGTH:g}] m, got {length!r}")
        r_corridor = self.cross_section.corridor_half_width / 0.9
        for i, e in enumerate(self.horizontal):
            if e.min_radius < limits.min_radius_limit:
                raise ValueError(
                    f"RoadSpec.horizontal[{i}]: radius {e.min_radius:.1f} m is below the "
                    f"minimum {limits.min_radius_limit:g} m for design speed "
                    f"{limits.design_speed:g} km/h (JTG D20 limit value)"
                )
            if e.min_radius < r_corridor:
                raise ValueError(
                    f"RoadSpec.horizontal[{i}]: radius {e.min_radius:.1f} m must exceed the "
                    f"corridor half-width / 0.9 = {r_corridor:.1f} m (narrow the verge)"
                )
        v_length = sum(g.length for g in self.vertical)
        if abs(v_length - length) > 1e-6 * length:
            raise ValueError(
                f"RoadSpec.vertical covers {v_length:.6f} m but the horizontal alignment is "
                f"{length:.6f} m long: they must be equal"
            )
        n_pvi = len(self.vertical) - 1
        if self.vertical_curve_lengths is not None:
            if len(self.vertical_curve_lengths) != n_pvi:
                raise ValueError(
                    f"RoadSpec.vertical_curve_lengths needs {n_pvi} entries (one per PVI), got "
                    f"{len(self.vertical_curve_lengths)}"
                )
            for i, lv in enumerate(self.vertical_curve_lengths):
                if not (math.isfinite(lv) and lv >= 0.0):
                    raise ValueError(
                        f"RoadSpec.vertical_curve_lengths[{i}] must be >= 0 m, got {lv!r}"
                    )
        try:
            VerticalAlignment(self.vertical, self.curve_lengths())
        except ValueError as exc:
            raise ValueError(f"RoadSpec.vertical: {exc}") from exc
        theta_of(self.surface, "RoadSpec.surface")
        if self.cross_slope is not None:
            self._check_cross_slope(length)
        if self.placement is not None and not isinstance(self.placement, Placement):
            raise ValueError("RoadSpec.placement must be a Placement or None")
        for i, z in enumerate(self.zones):
            if z.end > length + 1e-9:
                raise ValueError(
                    f"RoadSpec.zones[{i}].end must be <= the road length {length:g} m, "
                    f"got {z.end!r}"
                )

    def _check_cross_slope(self, length: float) -> None:
        try:
            pts = tuple((float(s), float(c)) for s, c in self.cross_slope)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                "RoadSpec.cross_slope must be a sequence of (station, slope) pairs"
            ) from exc
        object.__setattr__(self, "cross_slope", pts)
        if len(pts) < 2:
            raise ValueError(f"RoadSpec.cross_slope needs at least 2 points, got {len(pts)}")
        st = [s for s, _ in pts]
        if abs(st[0]) > 1e-9 or abs(st[-1] - length) > 1e-6 * length:
            raise ValueError(
                f"RoadSpec.cross_slope must run from station 0 to the road length {length:g} m, "
                f"got {st[0]!r} to {st[-1]!r}"
            )
        for i, (s, c) in enumerate(pts):
            if not (math.isfinite(s) and math.isfinite(c) and abs(c) <= MAX_CROSS_SLOPE):
                raise ValueError(
                    f"RoadSpec.cross_slope[{i}] slope must be in [{-MAX_CROSS_SLOPE:g}, "
                    f"{MAX_CROSS_SLOPE:g}], got {c!r}"
                )
            if i and not s > st[i - 1]:
                raise ValueError(
                    f"RoadSpec.cross_slope[{i}] station must increase, got {s!r} after "
                    f"{st[i - 1]!r}"
                )

    @property
    def length(self) -> float:
        """Total length along the station [m]."""
        return float(sum(e.length for e in self.horizontal))

    @property
    def limits(self) -> DesignLimits:
        return DesignLimits.for_speed(self.design_speed)

    def curve_lengths(self) -> tuple[float, ...]:
        """Vertical-curve length at each PVI [m]."""
        if self.vertical_curve_lengths is not None:
            return self.vertical_curve_lengths
        lim = self.limits
        g = [s.grade for s in self.vertical]
        return tuple(lim.vertical_curve_length(a, b) for a, b in itertools.pairwise(g))

    def horizontal_alignment(self) -> HorizontalAlignment:
        return HorizontalAlignment(self.horizontal)

    def vertical_alignment(self) -> VerticalAlignment:
        return VerticalAlignment(self.vertical, self.curve_lengths())


__all__ = [
    "MAX_CROSS_SLOPE",
    "MAX_LENGTH",
    "CrossSection",
    "Placement",
    "RoadSpec",
    "RoughnessSpec",
]
