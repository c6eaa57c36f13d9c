"""Ready-made road specifications: the seed paper's road, a straight grade, a random highway.

Each returns a :class:`~truckgym.envs.roads.spec.RoadSpec`; ``Road.build(spec, rng)`` makes the
road, e.g. ``Road.build(paper_road(slope=0.06, road_class="B"), np.random.default_rng(0))``.
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass, field, replace

import numpy as np

from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit
from truckgym.envs.roads.alignment import MAX_GRADE, Element, GradeSection, curve, tangent
from truckgym.envs.roads.design import DesignLimits
from truckgym.envs.roads.spec import CrossSection, RoadSpec, RoughnessSpec
from truckgym.envs.roads.surface import AdhesionZone
from truckgym.envs.validation import scalar_in_range


@dataclass(frozen=True)
class PaperRoadParams:
    """Geometry of the seed paper's road (``assets/roads/paper_road.toml``)."""

    intro_length: float = field(metadata=unit("m"))
    s_curve_length: float = field(metadata=unit("m"))
    exit_length: float = field(metadata=unit("m"))
    radius_1: float = field(metadata=unit("m"))
    radius_2: float = field(metadata=unit("m"))
    deflection_1: float = field(metadata=unit("deg"))
    deflection_2: float = field(metadata=unit("deg"))
    spiral_length: float = field(metadata=unit("m"))
    downhill_length: float = field(metadata=unit("m"))
    runout_length: float = field(metadata=unit("m"))
    design_speed: float = field(metadata=unit("km/h"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(
            self,
            "intro_length",
            "s_curve_length",
            "exit_length",
            "radius_1",
            "radius_2",
            "deflection_1",
            "deflection_2",
            "downhill_length",
            "runout_length",
        )
        if not self.spiral_length >= 0.0:
            raise ValueError(
                f"PaperRoadParams.spiral_length must be >= 0 m, got {self.spiral_length!r}"
            )
        if self.middle_tangent < 0.0:
            raise ValueError(
                "PaperRoadParams: the two curves (R * deflection + spiral_length each, "
                f"{self.s_curve_length - self.middle_tangent:.2f} m) do not fit in "
                f"s_curve_length = {self.s_curve_length:g} m"
            )

    @property
    def curve_lengths(self) -> tuple[float, float]:
        """Length of each curve, clothoids included: R * deflection + spiral_length [m]."""
        return (
            self.radius_1 * math.radians(self.deflection_1) + self.spiral_length,
            self.radius_2 * math.radians(self.deflection_2) + self.spiral_length,
        )

    @property
    def middle_tangent(self) -> float:
        """Tangent between the reverse curves that fills the S-curve section [m]."""
        return self.s_curve_length - sum(self.curve_lengths)


@functools.cache
def paper_road_params() -> PaperRoadParams:
    return from_asset(PaperRoadParams, "roads/paper_road.toml")


def paper_road(
    slope: float = 0.04,
    road_class: str | None = "B",
    adhesion: str | float = "dry_asphalt",
    *,
    downhill_length: float | None = None,
    first_turn: str = "left",
    zones: tuple[AdhesionZone, ...] = (),
    **overrides,
) -> RoadSpec:
    """The seed paper's road (section 3): introduced section 160 m, S-shaped curve 1100 m
    (radii 500 m and 528 m, deflections 43.855 and 45.626 deg), exit section 160 m, then the
    downhill section of ``slope`` (positive number, the road descends) and a level run-out.

    The 1100 m S-curve is filled as: clothoid (L_s) - arc R1 - clothoid (L_s) - tangent -
    clothoid (L_s) - arc R2 - clothoid (L_s); each curve is ``R * deflection + L_s`` long
    (482.71 m and 520.46 m with the default ``L_s = 100 m``), the middle tangent takes the
    remaining 96.83 m. Level up to the end of the exit section; vertical curves of the JTG
    radius for the design speed round the two grade changes.

    ``overrides`` replace fields of :class:`PaperRoadParams` (e.g. ``spiral_length=80``).
    """
    slope = scalar_in_range("slope", slope, 0.0, MAX_GRADE)
    params = paper_road_params()
    if downhill_length is not None:
        overrides["downhill_length"] = downhill_length
    if overrides:
        params = replace(params, **overrides)
    second = "right" if first_turn == "left" else "left"
    if first_turn not in ("left", "right"):
        raise ValueError(f"first_turn must be 'left' or 'right', got {first_turn!r}")
    p = params
    horizontal = (
        tangent(p.intro_length),
        *curve(p.radius_1, p.deflection_1, p.spiral_length, first_turn),
        *((tangent(p.middle_tangent),) if p.middle_tangent > 1e-9 else ()),
        *curve(p.radius_2, p.deflection_2, p.spiral_length, second),
        tangent(p.exit_length),
        tangent(p.downhill_length),
        tangent(p.runout_length),
    )
    level = p.intro_length + p.s_curve_length + p.exit_length
    total = sum(e.length for e in horizontal)
    if slope == 0.0:
        vertical = (GradeSection(total, 0.0),)
    else:
        vertical = (
            GradeSection(level, 0.0),
            GradeSection(p.downhill_length, -slope),
            GradeSection(total - level - p.downhill_length, 0.0),
        )
    return RoadSpec(
        horizontal=horizontal,
        vertical=vertical,
        design_speed=p.design_speed,
        roughness=RoughnessSpec.default(road_class=road_class),
        surface=adhesion,
        zones=tuple(zones),
        name=f"paper road, {100 * slope:g} % downhill, class {road_class}",
    )


def straight_grade(
    length: float = 2000.0,
    slope: float = 0.06,
    road_class: str | None = "C",
    adhesion: str | float = "dry_asphalt",
    *,
    lead_in: float = 200.0,
    runout: float = 200.0,
    design_speed: float = 80.0,
) -> RoadSpec:
    """A straight road: ``lead_in`` level, ``length`` at constant grade ``-slope`` (positive
    ``slope`` descends), ``runout`` level; vertical curves round both grade changes."""
    length = scalar_in_range("length", length, 0.0, lo_open=True)
    slope = scalar_in_range("slope", slope, -MAX_GRADE, MAX_GRADE)
    lead_in = scalar_in_range("lead_in", lead_in, 0.0)
    runout = scalar_in_range("runout", runout, 0.0)
    secs = [GradeSection(lead_in, 0.0)] if lead_in > 0 else []
    secs.append(GradeSection(length, -slope))
    if runout > 0:
        secs.append(GradeSection(runout, 0.0))
    total = lead_in + length + runout
    return RoadSpec(
        horizontal=(tangent(total),),
        vertical=tuple(secs),
        design_speed=design_speed,
        roughness=RoughnessSpec.default(road_class=road_class),
        surface=adhesion,
        name=f"straight {100 * slope:g} % grade, {length:g} m, class {road_class}",
    )


def random_highway(
    rng: np.random.Generator,
    length: float = 5000.0,
    design_speed: float = 80.0,
    road_class: str | None = "C",
    adhesion: str | float = "dry_asphalt",
    *,
    p_downhill: float = 0.7,
    cross_section: CrossSection | None = None,
) -> RoadSpec:
    """A random highway-like alignment within the JTG limits for ``design_speed``.

    Horizontal: tangents of 2V..8V metres (V in km/h; JTG's 2V minimum between reverse curves)
    alternating with clothoid-arc-clothoid curves of radius log-uniform between the general
    minimum and 6 times it, deflection 10-60 deg, clothoids between the JTG minimum and twice
    it; turns flip so the heading stays within +-70 deg of +x (the road never doubles back).
    Vertical: a level first section (at least the minimum grade length), then grades of
    0.5 %..max grade, downhill with probability ``p_downhill``, each section between the JTG
    minimum length and its maximum for the grade. The roughness is drawn later, in
    ``Road.build``, from the generator the caller passes there.
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    length = scalar_in_range("length", length, 500.0, 50_000.0)
    p_downhill = scalar_in_range("p_downhill", p_downhill, 0.0, 1.0)
    lim = DesignLimits.for_speed(design_speed)
    v = lim.design_speed
    xs = CrossSection.default() if cross_section is None else cross_section

    # ---- horizontal
    elems: list[Element] = []
    total, heading = 0.0, 0.0
    max_heading = math.radians(70.0)
    while True:
        t_len = float(rng.uniform(2.0 * v, 8.0 * v))
        r = float(lim.min_radius_general * math.exp(rng.uniform(0.0, math.log(6.0))))
        delta = math.radians(float(rng.uniform(10.0, 60.0)))
        ls = float(rng.uniform(lim.min_spiral_length, 2.0 * lim.min_spiral_length))
        ls = min(ls, 0.5 * r * delta)  # keep a circular arc of at least half the deflection
        turn = 1.0 if rng.uniform() < 0.5 else -1.0
        if abs(heading + turn * delta) > max_heading:
            turn = -turn
        c_len = r * delta + ls
        if total + t_len + c_len + 2.0 * v > length:
            break
        elems.append(tangent(t_len))
        elems.extend(curve(r, math.degrees(delta), ls, "left" if turn > 0 else "right"))
        total += t_len + c_len
        heading += turn * delta
    elems.append(tangent(length - total))

    # ---- vertical: draw grades, then lengths that leave room for the vertical curves
    grades = [0.0]
    while len(grades) < 200:
        g = float(rng.uniform(0.005, lim.max_grade))
        grades.append(-g if rng.uniform() < p_downhill else g)
    lv = [lim.vertical_curve_length(a, b) for a, b in itertools.pairwise(grades)]
    secs: list[GradeSection] = []
    s = 0.0
    for k, g in enumerate(grades):
        need = (lv[k - 1] / 2 if k > 0 else 0.0) + lv[k] / 2 + 10.0
        lo = max(lim.min_grade_length, need)
        hi = max(lo, min(lim.max_grade_length(g), 3.0 * lim.min_grade_length + need))
        sec_len = float(rng.uniform(lo, hi))
        remaining = length - s
        # the last section must hold the previous curve's second half plus a short tangent
        if remaining - sec_len < lim.min_grade_length + lv[k] / 2 + 10.0:
            secs.append(GradeSection(remaining, g))
            break
        secs.append(GradeSection(sec_len, g))
        s += sec_len
    # a last section too short for its incoming vertical curve is merged into its predecessor
    if len(secs) > 1 and secs[-1].length < lv[len(secs) - 2] / 2 + 1.0:
        last = secs.pop()
        secs[-1] = GradeSection(secs[-1].length + last.length, secs[-1].grade)
    return RoadSpec(
        horizontal=tuple(elems),
        vertical=tuple(secs),
        design_speed=design_speed,
        cross_section=xs,
        roughness=RoughnessSpec.default(road_class=road_class),
        surface=adhesion,
        name=f"random highway {length:g} m at {v:g} km/h, class {road_class}",
    )


__all__ = ["PaperRoadParams", "paper_road", "paper_road_params", "random_highway", "straight_grade"]
