"""Roads from sampled or polynomial profiles (OpenDRIVE, design tables) onto :class:`RoadSpec`.

A :class:`~truckgym.envs.roads.spec.RoadSpec` holds a horizontal alignment of elements with
curvature linear in the station (tangents, arcs, clothoids), a vertical alignment whose grade is
piecewise linear (grade sections joined by parabolic vertical curves) and, optionally, an explicit
piecewise-linear cross slope. Imported roads are mapped onto exactly these, so every road
downstream (the env, the terrain, the compiled contact kernel) is the same kind of object:

- **Grade** ``g(s)``: a piecewise-linear grade through nodes is a chain of grade sections and
  vertical curves (each piece whose grade changes is a vertical curve centred on its midpoint,
  the PVI): :func:`vertical_from_grade_nodes`. A quadratic elevation record is one piece, exactly.
  A cubic record ``z = a + b u + c u^2 + d u^3`` is cut into an even number ``n`` of pieces of
  length ``h`` whose node grades follow ``g[i+1] = 2 (z[i+1] - z[i]) / h - g[i]`` from the exact
  ``g[0] = b``: every node elevation is then exact, the grade error alternates with amplitude
  ``|d| h^2`` and vanishes again at the record's end (``n`` even); ``h`` keeps it below
  :data:`GRADE_TOL`. See :func:`cubic_grade_nodes`.
- **Heading** plays the same part for the plan view: a curve that is not a clothoid (an
  OpenDRIVE paramPoly3) is cut into pieces of at most :data:`PLAN_STEP` whose node curvatures
  follow the same recurrence from the exact start curvature, so the heading is exact at every
  node (:func:`elements_from_headings`).
- **Cross slope**: linear between nodes spaced so that the interpolation error stays below
  :data:`CROSS_SLOPE_TOL` (:func:`cross_slope_nodes`).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace

import numpy as np

from truckgym.envs.roads.alignment import ABSOLUTE_MIN_RADIUS, MAX_GRADE, Element, GradeSection
from truckgym.envs.roads.design import DesignLimits
from truckgym.envs.roads.spec import (
    MAX_CROSS_SLOPE,
    CrossSection,
    Placement,
    RoadSpec,
    RoughnessSpec,
)

#: Largest grade error of a cubic elevation record cut into pieces [-].
GRADE_TOL = 1e-6
#: Largest interpolation error of the piecewise-linear cross slope [-].
CROSS_SLOPE_TOL = 1e-6
#: Piece length for plan-view curves that are not clothoids (paramPoly3) [m].
PLAN_STEP = 1.0
#: Grade jumps below this between records are joined as they are; above it they are rounded
#: with a short vertical curve and a warning [-].
GRADE_JUMP_TOL = 1e-6
_MAX_PIECES = 20_000  # per record


class ImportWarning(UserWarning):
    """Content of a road file that is not modelled, or a file inconsistency that was repaired."""


def warn(message: str) -> None:
    warnings.warn(message, ImportWarning, stacklevel=3)


def cubic_grade_nodes(length: float, b: float, c: float, d: float):
    """Stations (from 0), grades and elevation rises of the nodes for the record
    ``z = a + b u + c u^2 + d u^3`` over ``[0, length]`` (see the module docstring)."""
    if d == 0.0:
        n = 1
    else:
        h = math.sqrt(GRADE_TOL / abs(d))
        n = min(_MAX_PIECES, max(2, 2 * math.ceil(0.5 * length / h)))
    u = np.linspace(0.0, length, n + 1)
    dz = b * u + c * u * u + d * u * u * u  # [m] rise from the record start
    g = np.empty(n + 1)
    g[0] = b
    if n == 1:
        g[1] = b + 2.0 * c * length  # exact for a quadratic
    else:
        h = length / n
        for i in range(n):
            g[i + 1] = 2.0 * (dz[i + 1] - dz[i]) / h - g[i]
    return u, g, dz


def vertical_from_grade_nodes(s, g) -> tuple[tuple[GradeSection, ...], tuple[float, ...]]:
    """Grade sections and vertical-curve lengths of the piecewise-linear grade through the
    nodes ``(s, g)`` (``s`` increasing from 0)."""
    s = np.asarray(s, dtype=float)
    g = np.asarray(g, dtype=float)
    pvi, lv, grades = [], [], [float(g[0])]
    for j in range(len(s) - 1):
        if g[j + 1] != g[j]:
            pvi.append(0.5 * (s[j] + s[j + 1]))
            lv.append(float(s[j + 1] - s[j]))
            grades.append(float(g[j + 1]))
    bounds = [0.0, *pvi, float(s[-1])]
    sections = []
    for k, grade in enumerate(grades):
        if abs(grade) > MAX_GRADE:
            raise ValueError(
                f"grade {grade:.4f} near station {bounds[k]:.1f} m exceeds the "
                f"{MAX_GRADE:g} the model allows"
            )
        sections.append(GradeSection(bounds[k + 1] - bounds[k], grade))
    return tuple(sections), tuple(lv)


def join_grade_nodes(parts, design_speed: float = 80.0, where: str = "") -> tuple:
    """Chain node lists ``(s, g, z)`` (each from its own station 0) into one. A grade jump at a
    joint above :data:`GRADE_JUMP_TOL` is rounded by a vertical curve (JTG radius for
    ``design_speed``, at most 0.9 of the shorter neighbouring piece) and warned about; an
    elevation jump above 1 mm is warned about (the profile stays continuous)."""
    lim = DesignLimits.for_speed(design_speed)
    s_all, g_all, z_all = [0.0], [parts[0][1][0]], [parts[0][2][0]]
    offset = 0.0
    for m, (s, g, z, label) in enumerate(parts):
        if m:
            jump_g = g[0] - g_all[-1]
            jump_z = z[0] - z_all[-1]
            if abs(jump_z) > 1e-3:
                warn(
                    f"{where}{label}: elevation jumps by {jump_z:.4f} m at station "
                    f"{offset:.3f} m; the profile is kept continuous"
                )
            if abs(jump_g) > GRADE_JUMP_TOL:
                lv = max(lim.vertical_curve_length(g_all[-1], g[0]), 1.0)
                left = s_all[-1] - s_all[-2]
                lv = min(lv, 0.9 * left, 0.9 * (s[1] - s[0]))
                warn(
                    f"{where}{label}: the grade jumps by {jump_g:.5f} at station {offset:.3f} m "
                    f"(the elevation is not C1); rounded with a {lv:.2f} m vertical curve"
                )
                # the grade at offset - lv/2 on the last piece, at offset + lv/2 on the next one
                gl = g_all[-1] + (g_all[-2] - g_all[-1]) * (0.5 * lv) / left
                gr = g[0] + (g[1] - g[0]) * (0.5 * lv) / (s[1] - s[0])
                s_all[-1] = offset - 0.5 * lv
                g_all[-1] = gl
                s_all.append(offset + 0.5 * lv)
                g_all.append(gr)
                z_all.append(z_all[-1])
            shift = z_all[-1] - z[0]
            s_all += list(offset + s[1:])
            g_all += list(g[1:])
            z_all += list(z[1:] + shift)
        else:
            s_all, g_all, z_all = list(s), list(g), list(z)
        offset += s[-1]
    return np.array(s_all), np.array(g_all), np.array(z_all)


def cross_slope_nodes(length: float, dfn2_max: float) -> np.ndarray:
    """Stations (from 0) at which to sample a cross slope whose second derivative is at most
    ``dfn2_max`` [1/m^2] in magnitude, so the linear interpolation is within
    :data:`CROSS_SLOPE_TOL`."""
    if dfn2_max <= 0.0:
        n = 1
    else:
        h = math.sqrt(8.0 * CROSS_SLOPE_TOL / dfn2_max)
        n = min(_MAX_PIECES, max(1, math.ceil(length / h)))
    return np.linspace(0.0, length, n + 1)


def elements_from_headings(s, theta, k0: float) -> list[Element]:
    """Clothoid pieces between the nodes ``s`` whose headings ``theta`` they reach exactly,
    starting with curvature ``k0`` (the recurrence of the module docstring)."""
    out = []
    k = k0
    for i in range(len(s) - 1):
        h = s[i + 1] - s[i]
        k1 = 2.0 * (theta[i + 1] - theta[i]) / h - k
        out.append(Element(h, k, k1))
        k = k1
    return out


def reverse_elements(elements) -> list[Element]:
    """The same centreline driven the other way."""
    return [Element(e.length, -e.k_end, -e.k_start) for e in reversed(elements)]


def merge_cross_slope(parts, where: str = "") -> np.ndarray:
    """Chain cross-slope node lists ``(s, c, label)`` into ``(n, 2)`` points; a jump at a joint
    is spread over 1 m (warned above 1e-3)."""
    pts = []
    offset = 0.0
    for s, c, label in parts:
        s = offset + np.asarray(s, dtype=float)
        if pts:
            jump = c[0] - pts[-1][1]
            if abs(jump) > 1e-12:
                if abs(jump) > 1e-3:
                    warn(
                        f"{where}{label}: the cross slope jumps by {jump:.4f} at station "
                        f"{offset:.3f} m; spread over 1 m"
                    )
                r = min(0.5, 0.45 * (s[1] - s[0]), 0.45 * (pts[-1][0] - pts[-2][0]))
                sl, cl = pts[-2]
                pts[-1] = (offset - r, cl + (pts[-1][1] - cl) * (offset - r - sl) / (offset - sl))
                c0 = c[0] + (c[1] - c[0]) * r / (s[1] - s[0])
                pts.append((offset + r, c0))
            pts += list(zip(s[1:], c[1:], strict=True))
        else:
            pts = list(zip(s, c, strict=True))
        offset = s[-1]
    return np.array(pts, dtype=float)


def design_speed_for(elements, design_speed: float | None) -> float:
    """The given design speed, or the highest JTG class whose limit radius the alignment keeps
    (20 km/h at the least)."""
    if design_speed is not None:
        return float(design_speed)
    r_min = min(e.min_radius for e in elements)
    for v in (120.0, 100.0, 80.0, 60.0, 40.0, 30.0, 20.0):
        if DesignLimits.for_speed(v).min_radius_limit <= r_min:
            return v
    return 20.0


def check_curvature(k: float, where: str) -> None:
    if not abs(k) <= 1.0 / ABSOLUTE_MIN_RADIUS:
        raise ValueError(
            f"{where}: curvature {k!r} 1/m is beyond the model's range "
            f"[{-1 / ABSOLUTE_MIN_RADIUS:g}, {1 / ABSOLUTE_MIN_RADIUS:g}] "
            f"(radius >= {ABSOLUTE_MIN_RADIUS:g} m)"
        )


def parse_number(text: str, where: str) -> float:
    """The finite number ``text`` of a road file; otherwise ``ValueError`` starting with
    ``where`` (the file and the element's attribute, or the row and column)."""
    try:
        x = float(text)
    except ValueError:
        raise ValueError(f"{where} must be a number, got {text!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{where} must be finite, got {text!r}")
    return x


def constant_value(name: str, values, where: str, tol: float) -> float:
    """The mean of ``values``, warned about when they vary by more than ``tol``."""
    v = np.asarray(values, dtype=float)
    lo, hi = float(v.min()), float(v.max())
    if hi - lo > tol:
        warn(
            f"{where}: the {name} varies from {lo:.3f} to {hi:.3f} m along the road; the model "
            f"keeps one value, the mean {v.mean():.3f} m"
        )
    return float(v.mean())


def lane_cross_section(
    base: CrossSection | None, width: float, offset: float, shoulder: float | None = None
) -> CrossSection:
    """``base`` (default: the package's section) carrying a lane of ``width`` centred at
    ``offset`` from the centreline: as many lanes as the paved width needs to hold it."""
    base = CrossSection.default() if base is None else base
    n = max(1, min(6, math.ceil((2.0 * abs(offset) + width) / width - 1e-9)))
    if n % 2 and abs(offset) > 1e-9:
        n = min(6, n + 1)
    half = 0.5 * n * width
    i = int(np.clip(round((offset + half) / width - 0.5), 0, n - 1))
    kw = {"lane_width": width, "n_lanes": n, "travel_lane": i}
    if shoulder is not None:
        kw["shoulder_width"] = shoulder
    derived = -half + (i + 0.5) * width
    kw["lane_offset"] = None if abs(derived - offset) <= 1e-9 else offset
    return replace(base, **kw)


@dataclass(frozen=True, kw_only=True)
class ImportOptions:
    """What an imported road takes from the caller rather than from its file: the keyword
    arguments of :func:`~truckgym.envs.roads.opendrive.opendrive_spec` and
    :func:`~truckgym.envs.roads.profile_csv.profile_csv_spec`.

    ``road_class`` (ISO 8608, or None: smooth), ``surface`` and ``zones`` as for
    :class:`RoadSpec`; ``design_speed`` [km/h], default the highest JTG class whose limit radius
    the alignment keeps; ``cross_section`` the shoulders, verges and verge condition (default
    the package's section; the lane comes from the file where it has one); ``name`` the spec's
    (default from the file)."""

    road_class: str | None = "B"
    surface: str | float = "dry_asphalt"
    zones: tuple = ()
    design_speed: float | None = None  # [km/h]
    cross_section: CrossSection | None = None
    name: str | None = None


def assemble_spec(
    elements,
    grade_nodes,
    cross_slope_pts,
    cross_section: CrossSection,
    options: ImportOptions,
    *,
    placement: Placement | None,
    name: str,
    roughness: RoughnessSpec | None = None,
) -> RoadSpec:
    """The :class:`RoadSpec` of a horizontal alignment, grade nodes ``(s, g)`` and cross-slope
    points ``(n, 2)`` with the ``options``' road class, surface, zones and design speed."""
    length = float(sum(e.length for e in elements))
    s, g = np.asarray(grade_nodes[0], dtype=float), np.asarray(grade_nodes[1], dtype=float)
    s = s.copy()
    s[-1] = length  # the plan view's length wins (paramPoly3 lengths are integrated)
    sections, lv = vertical_from_grade_nodes(s, g)
    cs = np.asarray(cross_slope_pts, dtype=float).copy()
    cs[-1, 0] = length
    bad = np.flatnonzero(np.abs(cs[:, 1]) > MAX_CROSS_SLOPE)
    if bad.size:
        raise ValueError(
            f"cross slope {cs[bad[0], 1]:.4f} at station {cs[bad[0], 0]:.1f} m "
            f"exceeds the {MAX_CROSS_SLOPE:g} the model allows"
        )
    if roughness is None:
        roughness = RoughnessSpec.default(road_class=options.road_class)
    return RoadSpec(
        horizontal=tuple(elements),
        vertical=sections,
        design_speed=design_speed_for(elements, options.design_speed),
        cross_section=cross_section,
        roughness=roughness,
        surface=options.surface,
        zones=tuple(options.zones),
        vertical_curve_lengths=lv,
        name=name,
        cross_slope=tuple(map(tuple, cs)),
        placement=placement,
    )


__all__ = [
    "CROSS_SLOPE_TOL",
    "GRADE_TOL",
    "PLAN_STEP",
    "ImportOptions",
    "ImportWarning",
    "assemble_spec",
    "cross_slope_nodes",
    "cubic_grade_nodes",
    "elements_from_headings",
    "join_grade_nodes",
    "lane_cross_section",
    "merge_cross_slope",
    "parse_number",
    "reverse_elements",
    "vertical_from_grade_nodes",
]
