"""JTG-conforming multi-segment long downgrades, and their segments for the chained GSRS.

:func:`jtg_downgrade` lays out a straight long descent of a given **average grade** and
**height difference** as steep sections separated by relief sections, every section within
JTG D20's limits for the design speed (``assets/roads/jtg_d20.toml``: maximum grade, minimum
grade-section length, maximum grade-section length by grade; the relief rule of
``assets/roads/jtg_downgrade.toml``):

* every section's grade is at most ``max_grade`` and its length between the minimum
  grade-section length (and what its two vertical curves need) and the maximum length for its
  grade (``DesignLimits.max_grade_length``: grades below the table's first row, 3 %, have none);
* the sections alternate steep (grade above the average) and relief (grade at most 3 % and below
  the average, at least the minimum grade-section length long), starting steep. Every section
  whose grade has a maximum length is therefore followed by a relief section before the next
  one: the JTG relief-section rule (grade <= 3 %, length >= the minimum section length) is an
  *unverified* assumption (not in reference-data.md); JTG's clause for mixed grades without a
  relief section (summing each section's share of its maximum length) is never needed;
* the drop of the sections is exactly ``height_difference`` and their total length exactly
  ``height_difference / average_grade`` (to rounding: lengths are solved, not drawn and rounded).

JTG D20's continuous-long-downgrade limits (average grade by height difference, 2017 edition)
are *unverified* here (not in reference-data.md): no value of them is used or checked.

How a layout is drawn from ``rng`` (project choices, not JTG): pairs of a steep section (grade
uniform in [G + 0.25 (g_max - G), g_max], length uniform from the minimum to the JTG maximum or
5 minimum lengths) and a relief section (grade uniform in [0.5 r, 0.9 r], r = min(3 %, G);
length making the pair average G) until they reach the length; then the lengths closest (L1)
to those that meet the two totals within every section's limits (a linear program). When five
draws do not fit (an average near the steepest possible), the steepest layout (g_max and 3 %
sections) with the fewest sections that fits; when nothing else fits, one section at G. The
same arguments and generator state give the same layout.

The horizontal alignment is a straight tangent, with level ``lead_in`` and ``runout`` sections
(lengthened, if needed, to hold the vertical curves). :func:`downgrade_segments` gives any road's
descent as ``(grade, length_m)`` pairs (grade positive downhill) and :func:`gsrs_segments` the
same in GSRS's ``(grade, length_mi)``, for
:func:`truckgym.eval.gsrs.gsrs_profile_temperature`.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from truckgym.envs.params import check_fields_finite, from_asset, unit
from truckgym.envs.roads.alignment import MAX_GRADE, GradeSection, tangent
from truckgym.envs.roads.design import DesignLimits
from truckgym.envs.roads.spec import MAX_LENGTH, CrossSection, RoadSpec, RoughnessSpec
from truckgym.envs.validation import check_segment_pairs, scalar_in_range

#: [m] height differences accepted: (0, 40 km at the 12 % steepest grade]
HEIGHT_DIFFERENCE_RANGE = (0.0, 4800.0)
#: ``((grade [-, positive downhill], length), ...)``, top first
Segments = tuple[tuple[float, float], ...]
#: [m] one international mile, GSRS's length unit
METRES_PER_MILE = 1609.344

_STEEP_FLOOR = 0.25  # steep grades in [G + 0.25 (g_max - G), g_max]
_RELIEF_FLOOR, _RELIEF_TOP = 0.5, 0.9  # relief grades in [0.5 r, 0.9 r]
_STEEP_SPAN = 5.0  # steep target lengths at most 5 minimum lengths (or the JTG maximum)
_MAX_SECTIONS = 400
_CURVE_MARGIN = 10.0  # [m] of constant grade kept between two vertical curves (as random_highway)
_EPS = 1e-6  # [m] the solved lengths stay this far inside their limits
_MAX_TRIES = 5  # drawn layouts before the steepest one is tried


@dataclass(frozen=True)
class DowngradeRules:
    """What the downgrade family adds to the JTG limits (``assets/roads/jtg_downgrade.toml``)."""

    relief_max_grade: float = field(metadata=unit("-", "steepest relief section"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        if not 0.0 < self.relief_max_grade <= MAX_GRADE:
            raise ValueError(
                f"DowngradeRules.relief_max_grade must be in (0, {MAX_GRADE:g}], "
                f"got {self.relief_max_grade!r}"
            )


@functools.cache
def downgrade_rules() -> DowngradeRules:
    return from_asset(DowngradeRules, "roads/jtg_downgrade.toml")


def _curves(grades: Sequence[float], lim: DesignLimits) -> list[float]:
    """Vertical-curve lengths [m] at the PVIs of level, -grades..., level."""
    z = [0.0, *(-g for g in grades), 0.0]
    return [lim.vertical_curve_length(a, b) for a, b in itertools.pairwise(z)]


def _limits(grades, lim: DesignLimits) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest length [m] of each section."""
    lv = _curves(grades, lim)
    lo = np.array(
        [
            max(lim.min_grade_length, lv[i] / 2 + lv[i + 1] / 2 + _CURVE_MARGIN)
            for i in range(len(grades))
        ]
    )
    hi = np.array([lim.max_grade_length(g) for g in grades])
    return lo, hi


def _solve(
    grades: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    target: np.ndarray,
    length: float,
    drop: float,
) -> np.ndarray | None:
    """Lengths in [lo, hi] with sum = length and sum grade * L = drop, closest (L1) to target;
    None if there are none."""
    from scipy.optimize import linprog

    n = len(grades)
    if lo.sum() > length or hi.sum() < length:
        return None
    eye = np.eye(n)
    res = linprog(
        c=np.r_[np.zeros(n), np.ones(n)],
        A_ub=np.block([[eye, -eye], [-eye, -eye]]),
        b_ub=np.r_[target, -target],
        A_eq=np.vstack([np.r_[np.ones(n), np.zeros(n)], np.r_[grades, np.zeros(n)]]),
        b_eq=[length, drop],
        bounds=[
            (a + _EPS, None if math.isinf(b) else b - _EPS) for a, b in zip(lo, hi, strict=True)
        ]
        + [(0.0, None)] * n,
        method="highs",
    )
    if res.status != 0:
        return None
    x = np.array(res.x[:n], dtype=float)
    # meet both totals to rounding: re-solve the two sections with the most room for it
    room = np.minimum(x - lo, hi - x)
    steep = grades > drop / length
    if not steep.any() or steep.all():
        return None
    a = int(np.flatnonzero(steep)[np.argmax(room[steep])])
    b = int(np.flatnonzero(~steep)[np.argmax(room[~steep])])
    rest = [i for i in range(n) if i not in (a, b)]
    s_rest = length - math.fsum(x[rest])
    h_rest = drop - math.fsum(grades[rest] * x[rest])
    x[a] = (h_rest - grades[b] * s_rest) / (grades[a] - grades[b])
    x[b] = s_rest - x[a]
    if np.any(x < lo) or np.any(x > hi):
        return None
    return x


def _steepest_average(lim: DesignLimits, relief_top: float) -> float:
    """[-] the average of the steepest sustained layout: the maximum grade for its maximum
    length, a relief section of the steepest relief grade and minimum length, repeated."""
    g = lim.max_grade
    a = lim.max_grade_length(g)
    if math.isinf(a):
        return g
    b = lim.min_grade_length
    return (g * a + relief_top * b) / (a + b)


def jtg_downgrade_sections(
    average_grade: float,
    height_difference: float,
    design_speed: float,
    rng: np.random.Generator,
    *,
    max_length: float = MAX_LENGTH,
) -> Segments:
    """The sections of a JTG-conforming long descent, top first, as ``((grade, length), ...)``:
    grade positive downhill [-], length [m] along the station (PVI to PVI). Their total length is
    ``height_difference / average_grade`` and their drop ``height_difference`` (see the module).

    ``average_grade`` in (0, JTG maximum grade for ``design_speed``]; ``height_difference`` [m]
    in (0, 4800]; the descent must be at least the minimum grade-section length and at most
    ``max_length`` [m]. ``ValueError`` naming the argument, or when no JTG layout exists (an
    average above that of the steepest sustained layout, the message says which).
    """
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    lim = DesignLimits.for_speed(design_speed)
    g_avg = scalar_in_range("average_grade", average_grade, 0.0, lim.max_grade, lo_open=True)
    h = scalar_in_range(
        "height_difference", height_difference, *HEIGHT_DIFFERENCE_RANGE, lo_open=True
    )
    length = h / g_avg  # [m]
    if not lim.min_grade_length <= length <= max_length:
        raise ValueError(
            f"height_difference / average_grade = {length:.6g} m must be in "
            f"[{lim.min_grade_length:g}, {max_length:g}] m (the minimum grade-section length at "
            f"{lim.design_speed:g} km/h and the longest descent), got height_difference={h!r}, "
            f"average_grade={g_avg!r}"
        )
    g_max = lim.max_grade
    r_top = min(downgrade_rules().relief_max_grade, g_avg)
    s_lo = g_avg + _STEEP_FLOOR * (g_max - g_avg)

    def solve(grades: np.ndarray, target: np.ndarray) -> tuple | None:
        lo, hi = _limits(grades, lim)
        if np.any(lo + 2 * _EPS > hi):
            return None
        x = _solve(grades, lo, hi, np.clip(target, lo, hi), length, h)
        return None if x is None else tuple(zip(grades.tolist(), x.tolist(), strict=True))

    # drawn layouts: pairs of a steep section (grade, length drawn) and a relief section (grade
    # drawn, length making the pair average the average grade), until they reach the length
    l_min = lim.min_grade_length
    for _ in range(_MAX_TRIES):
        grades, target = [], []
        while math.fsum(target) < length and len(grades) < _MAX_SECTIONS:
            s = float(rng.uniform(s_lo, g_max))
            hi = min(lim.max_grade_length(s), _STEEP_SPAN * l_min)
            t_s = float(rng.uniform(l_min, max(l_min, hi)))
            r = float(rng.uniform(_RELIEF_FLOOR * r_top, _RELIEF_TOP * r_top))
            grades += [s, r]
            target += [t_s, max(l_min, t_s * (s - g_avg) / (g_avg - r))]
        if math.fsum(target[:-1]) >= length:  # end on the steep section
            grades, target = grades[:-1], target[:-1]
        if len(grades) >= 2 and (out := solve(np.array(grades), np.array(target))):
            return out
    # the steepest grades, when no draw fitted (an average near the limit): the count that fits
    n_max = min(_MAX_SECTIONS, int(length // l_min))
    a = lim.max_grade_length(g_max)
    share = (g_avg - r_top) / (g_max - r_top) if g_max > r_top else 1.0  # of the length, steep
    n0 = 2 if math.isinf(a) else max(2, 2 * math.ceil(share * length / a) - 1)
    for n in range(n0, n_max + 1):
        grades = np.array([r_top if i % 2 else g_max for i in range(n)])
        out = solve(grades, np.full(n, length / n))
        if out is not None:
            return out
    # one section at the average grade, where its length allows
    lo, hi = _limits([g_avg], lim)
    if lo[0] <= length <= hi[0]:
        return ((g_avg, length),)
    sup = _steepest_average(lim, downgrade_rules().relief_max_grade)
    raise ValueError(
        f"average_grade {g_avg:g} over height_difference {h:g} m ({length:.0f} m) cannot be laid "
        f"out within JTG D20 at design speed {lim.design_speed:g} km/h: the steepest sustained "
        f"layout ({g_max:g} for {lim.max_grade_length(g_max):g} m, then a "
        f"{downgrade_rules().relief_max_grade:g} relief section of {lim.min_grade_length:g} m, "
        f"repeated) averages {sup:.4g}, and one section of {g_avg:g} may be at most "
        f"{hi[0]:g} m long"
    )


def jtg_downgrade(
    average_grade: float = 0.04,
    height_difference: float = 300.0,
    design_speed: float = 80.0,
    rng: np.random.Generator | None = None,
    *,
    road_class: str | None = "C",
    adhesion: str | float = "dry_asphalt",
    lead_in: float = 200.0,
    runout: float = 300.0,
    cross_section: CrossSection | None = None,
) -> RoadSpec:
    """A straight JTG-conforming multi-segment long downgrade (module docstring): level
    ``lead_in`` [m], the sections of :func:`jtg_downgrade_sections` (``average_grade`` [-],
    ``height_difference`` [m], ``design_speed`` [km/h], drawn from ``rng``, required), level
    ``runout`` [m]. The lead-in and run-out are lengthened where their vertical curve needs it.
    ``downgrade_segments(spec)`` gives the sections back."""
    if rng is None:
        raise ValueError("rng must be a numpy.random.Generator, got None")
    lead_in = scalar_in_range("lead_in", lead_in, 0.0, 5000.0, lo_open=True)
    runout = scalar_in_range("runout", runout, 0.0, 5000.0, lo_open=True)
    lim = DesignLimits.for_speed(design_speed)
    # room for the level ends, lengthened for the longest vertical curve they could need
    end = 0.5 * max(lim.crest_radius, lim.sag_radius) * lim.max_grade + _CURVE_MARGIN  # [m]
    sections = jtg_downgrade_sections(
        average_grade,
        height_difference,
        design_speed,
        rng,
        max_length=MAX_LENGTH - max(lead_in, end) - max(runout, end),
    )
    lv = _curves([g for g, _ in sections], lim)
    lead_in = max(lead_in, lv[0] / 2 + _CURVE_MARGIN)
    runout = max(runout, lv[-1] / 2 + _CURVE_MARGIN)
    vertical = (
        GradeSection(lead_in, 0.0),
        *(GradeSection(length, -g) for g, length in sections),
        GradeSection(runout, 0.0),
    )
    total = math.fsum(s.length for s in vertical)
    xs = CrossSection.default() if cross_section is None else cross_section
    g_avg = float(average_grade)
    return RoadSpec(
        horizontal=(tangent(total),),
        vertical=vertical,
        design_speed=design_speed,
        cross_section=xs,
        roughness=RoughnessSpec.default(road_class=road_class),
        surface=adhesion,
        name=(
            f"JTG downgrade {100 * g_avg:g} % average, {float(height_difference):g} m, "
            f"{len(sections)} sections at {lim.design_speed:g} km/h, class {road_class}"
        ),
    )


def downgrade_segments(spec: RoadSpec) -> Segments:
    """The descent of ``spec`` as ``((grade, length), ...)``, top first: grade positive downhill
    [-], length [m] of each grade section along the station (PVI to PVI), from the first
    descending section to the last (any section between them kept: a level or upgrade one
    with grade <= 0). Empty for a road without a descent."""
    if not isinstance(spec, RoadSpec):
        raise ValueError(f"spec must be a RoadSpec, got {type(spec).__name__}")
    down = [i for i, s in enumerate(spec.vertical) if s.grade < 0.0]
    if not down:
        return ()
    return tuple((-s.grade, s.length) for s in spec.vertical[down[0] : down[-1] + 1])


def _grade(value, name: str) -> float:
    return scalar_in_range(name, value, -MAX_GRADE, MAX_GRADE)  # [-]


def _length_m(value, name: str) -> float:
    return scalar_in_range(name, value, 0.0, MAX_LENGTH, lo_open=True)  # [m]


def gsrs_segments(road) -> Segments:
    """GSRS's ``((grade, length_mi), ...)`` of a road, top first, for
    :func:`truckgym.eval.gsrs.gsrs_profile_temperature` (which chains them): ``road`` a
    :class:`RoadSpec` (its :func:`downgrade_segments`) or ``(grade, length_m)`` pairs (grade
    positive downhill); lengths / 1609.344 m. The lengths are station (horizontal) lengths,
    as the road library measures them; GSRS's along-the-road length is longer by
    sqrt(1 + grade^2), 0.1 % at 4.5 %."""
    segs = downgrade_segments(road) if isinstance(road, RoadSpec) else road
    out = [
        (g, x / METRES_PER_MILE)
        for g, x in check_segment_pairs(segs, "length_m", _grade, _length_m)
    ]
    if not out:
        raise ValueError("road has no descent: no GSRS segments")
    return tuple(out)


__all__ = [
    "HEIGHT_DIFFERENCE_RANGE",
    "METRES_PER_MILE",
    "DowngradeRules",
    "check_segment_pairs",
    "downgrade_rules",
    "downgrade_segments",
    "gsrs_segments",
    "jtg_downgrade",
    "jtg_downgrade_sections",
]
