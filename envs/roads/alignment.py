"""Horizontal and vertical alignment along the station ``s`` (horizontal distance, metres).

Horizontal: a chain of elements whose curvature is linear in ``s`` inside each element: tangents
(k = 0), circular arcs (k = 1/R) and clothoids (k linear from ``k_start`` to ``k_end``). Heading
is the integral of curvature, so it is continuous everywhere; curvature is continuous wherever a
clothoid joins the elements at both of its ends. Positions come from the Fresnel integrals
(scipy.special.fresnel) for clothoids and closed forms for arcs and tangents.

Vertical: piecewise constant grades joined at their intersection points (PVIs) by symmetric
parabolic vertical curves, the standard highway form (grade linear in ``s`` across the curve,
``dg/ds = 1/R_v``), so elevation is C1 and grade is continuous.

Sign conventions: x east, y north, z up; the road starts at the origin heading +x; positive
curvature turns left (counter-clockwise seen from above); grade is dz/ds (negative downhill).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import fresnel

from truckgym.envs.params import check_fields_finite, unit
from truckgym.envs.validation import finite_array, scalar_in_range

#: Smallest radius any element may have, whatever the design speed [m]. The design-speed minimum
#: (JTG D20) is checked by :class:`~truckgym.envs.roads.spec.RoadSpec`.
ABSOLUTE_MIN_RADIUS = 10.0
#: Steepest grade the project models (long downhills of 2-10 %, up to 12 %) [-].
MAX_GRADE = 0.12

# Beyond this |t| at the start of a clothoid, the difference of Fresnel integrals cancels badly
# (nearly-circular compound spirals); Gauss-Legendre quadrature of exp(i*theta) takes over.
_FRESNEL_T_MAX = 4.0
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)


@dataclass(frozen=True)
class Element:
    """One horizontal element: curvature goes linearly from ``k_start`` to ``k_end``."""

    length: float = field(metadata=unit("m", "element length along the centreline"))
    k_start: float = field(default=0.0, metadata=unit("1/m", "curvature at the start, + left"))
    k_end: float = field(default=0.0, metadata=unit("1/m", "curvature at the end, + left"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        if not self.length > 0.0:
            raise ValueError(f"Element.length must be > 0 m, got {self.length!r}")
        k_max = 1.0 / ABSOLUTE_MIN_RADIUS
        for name in ("k_start", "k_end"):
            k = getattr(self, name)
            if abs(k) > k_max:
                raise ValueError(
                    f"Element.{name} must be in [{-k_max:g}, {k_max:g}] 1/m (radius >= "
                    f"{ABSOLUTE_MIN_RADIUS:g} m), got {k!r}"
                )

    @property
    def kind(self) -> str:
        if self.k_start == self.k_end:
            return "tangent" if self.k_start == 0.0 else "arc"
        return "clothoid"

    @property
    def deflection(self) -> float:
        """Heading change over the element [rad]."""
        return 0.5 * (self.k_start + self.k_end) * self.length

    @property
    def min_radius(self) -> float:
        """Smallest radius on the element [m] (inf for a tangent)."""
        k = max(abs(self.k_start), abs(self.k_end))
        return math.inf if k == 0.0 else 1.0 / k


def _turn_sign(turn: str) -> float:
    if turn not in ("left", "right"):
        raise ValueError(f"turn must be 'left' or 'right', got {turn!r}")
    return 1.0 if turn == "left" else -1.0


def tangent(length: float) -> Element:
    """A straight of ``length`` [m]."""
    return Element(length=scalar_in_range("length", length, 0.0, lo_open=True))


def arc(
    radius: float,
    *,
    length: float | None = None,
    deflection_deg: float | None = None,
    turn: str = "left",
) -> Element:
    """A circular arc of ``radius`` [m], given its ``length`` [m] or ``deflection_deg`` [deg]."""
    r = scalar_in_range("radius", radius, ABSOLUTE_MIN_RADIUS)
    if (length is None) == (deflection_deg is None):
        raise ValueError("arc needs exactly one of length or deflection_deg")
    if length is None:
        length = r * math.radians(scalar_in_range("deflection_deg", deflection_deg, 0.0, 360.0))
    k = _turn_sign(turn) / r
    return Element(length=scalar_in_range("length", length, 0.0, lo_open=True), k_start=k, k_end=k)


def clothoid(length: float, k_start: float, k_end: float) -> Element:
    """A clothoid (Euler spiral) of ``length`` [m] from ``k_start`` to ``k_end`` [1/m]."""
    return Element(
        length=scalar_in_range("length", length, 0.0, lo_open=True),
        k_start=float(k_start),
        k_end=float(k_end),
    )


def curve(
    radius: float, deflection_deg: float, spiral_length: float = 0.0, turn: str = "left"
) -> tuple[Element, ...]:
    """A symmetric curve: clothoid in, circular arc, clothoid out, turning ``deflection_deg``.

    Each clothoid turns ``spiral_length / (2 R)``; the arc takes the rest of the deflection, so
    the curve's length is ``R * deflection + spiral_length`` (the spirals add half their length
    each compared with a plain arc of the same deflection). ``spiral_length = 0`` gives a plain
    arc (curvature then jumps at both ends).
    """
    r = scalar_in_range("radius", radius, ABSOLUTE_MIN_RADIUS)
    delta = math.radians(
        scalar_in_range("deflection_deg", deflection_deg, 0.0, 360.0, lo_open=True)
    )
    ls = scalar_in_range("spiral_length", spiral_length, 0.0)
    arc_angle = delta - ls / r
    if arc_angle <= 0.0:
        raise ValueError(
            f"spiral_length must be < radius * deflection = {r * delta:.3f} m so that a circular "
            f"arc remains, got {ls!r}"
        )
    k = _turn_sign(turn) / r
    core = Element(length=r * arc_angle, k_start=k, k_end=k)
    if ls == 0.0:
        return (core,)
    return (Element(ls, 0.0, k), core, Element(ls, k, 0.0))


def _local_xy(k0: np.ndarray, c: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Displacement after ``u`` [m] along an element with curvature ``k0 + c u``, in the frame of
    the element's start (heading 0): the integral of (cos, sin) of theta = k0 u + c u^2 / 2."""
    k0, c, u = np.broadcast_arrays(k0, c, u)
    dx = np.empty(u.shape)
    dy = np.empty(u.shape)
    straight = (c == 0.0) & (k0 == 0.0)
    circ = (c == 0.0) & (k0 != 0.0)
    spiral = c != 0.0
    dx[straight] = u[straight]
    dy[straight] = 0.0
    if np.any(circ):
        kk, uu = k0[circ], u[circ]
        dx[circ] = np.sin(kk * uu) / kk
        # 2 sin^2(x/2) instead of 1 - cos(x): no cancellation for small k*u
        dy[circ] = 2.0 * np.sin(0.5 * kk * uu) ** 2 / kk
    if np.any(spiral):
        kk, cc, uu = k0[spiral], c[spiral], u[spiral]
        # theta = sigma*(pi/2) t^2 - phi0 with t = a (u + k0/c), a = sqrt(|c|/pi)
        a = np.sqrt(np.abs(cc) / np.pi)
        sigma = np.sign(cc)
        t0 = a * kk / cc
        t1 = a * (uu + kk / cc)
        ok = np.maximum(np.abs(t0), np.abs(t1)) <= _FRESNEL_T_MAX
        rx = np.empty(uu.shape)
        ry = np.empty(uu.shape)
        if np.any(ok):
            s1, c1 = fresnel(t1[ok])
            s0, c0 = fresnel(t0[ok])
            dc = c1 - c0
            ds = sigma[ok] * (s1 - s0)
            phi0 = kk[ok] ** 2 / (2.0 * cc[ok])
            cp, sp = np.cos(phi0), np.sin(phi0)
            # (dc + i ds) * exp(-i phi0) / a
            rx[ok] = (dc * cp + ds * sp) / a[ok]
            ry[ok] = (ds * cp - dc * sp) / a[ok]
        bad = ~ok
        if np.any(bad):
            ub = uu[bad][:, None] * 0.5 * (_GL_X[None, :] + 1.0)
            th = kk[bad][:, None] * ub + 0.5 * cc[bad][:, None] * ub**2
            half = 0.5 * uu[bad]
            rx[bad] = half * (np.cos(th) @ _GL_W)
            ry[bad] = half * (np.sin(th) @ _GL_W)
        dx[spiral] = rx
        dy[spiral] = ry
    return dx, dy


class HorizontalAlignment:
    """The centreline in plan: a chain of :class:`Element` starting at the origin heading +x."""

    def __init__(self, elements: tuple[Element, ...]):
        if len(elements) == 0:
            raise ValueError("horizontal alignment needs at least one element")
        self.elements = tuple(elements)
        lengths = np.array([e.length for e in elements])
        self.starts = np.concatenate(([0.0], np.cumsum(lengths)[:-1]))  # [m]
        self.length = float(lengths.sum())  # [m]
        self._k0 = np.array([e.k_start for e in elements])  # [1/m]
        self._c = np.array([(e.k_end - e.k_start) / e.length for e in elements])  # [1/m^2]
        n = len(elements)
        self._x0 = np.zeros(n)
        self._y0 = np.zeros(n)
        self._h0 = np.zeros(n)
        x = y = h = 0.0
        for i, e in enumerate(elements):
            self._x0[i], self._y0[i], self._h0[i] = x, y, h
            dx, dy = _local_xy(
                np.array([self._k0[i]]), np.array([self._c[i]]), np.array([e.length])
            )
            ch, sh = math.cos(h), math.sin(h)
            x += ch * dx[0] - sh * dy[0]
            y += sh * dx[0] + ch * dy[0]
            h += e.deflection
        self.end_xy = (x, y)
        self.end_heading = h  # [rad]

    def element_index(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.starts, s, side="right") - 1, 0, len(self.elements) - 1)

    def evaluate(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, heading, curvature) at stations ``s`` [m]; beyond the ends the first and last
        element are continued (a tangent stays straight, an arc keeps turning)."""
        s = finite_array("s", s)
        i = self.element_index(s)
        u = s - self.starts[i]
        k0, c = self._k0[i], self._c[i]
        h0 = self._h0[i]
        dx, dy = _local_xy(k0, c, u)
        ch, sh = np.cos(h0), np.sin(h0)
        x = self._x0[i] + ch * dx - sh * dy
        y = self._y0[i] + sh * dx + ch * dy
        heading = h0 + k0 * u + 0.5 * c * u * u
        return x, y, heading, k0 + c * u

    def curvature(self, s) -> np.ndarray:
        s = finite_array("s", s)
        i = self.element_index(s)
        return self._k0[i] + self._c[i] * (s - self.starts[i])

    def heading(self, s) -> np.ndarray:
        s = finite_array("s", s)
        i = self.element_index(s)
        u = s - self.starts[i]
        return self._h0[i] + self._k0[i] * u + 0.5 * self._c[i] * u * u


@dataclass(frozen=True)
class GradeSection:
    """A section of constant grade between two PVIs."""

    length: float = field(metadata=unit("m", "horizontal length, PVI to PVI"))
    grade: float = field(metadata=unit("-", "dz/ds, negative downhill"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        if not self.length > 0.0:
            raise ValueError(f"GradeSection.length must be > 0 m, got {self.length!r}")
        if not abs(self.grade) <= MAX_GRADE:
            raise ValueError(
                f"GradeSection.grade must be in [{-MAX_GRADE:g}, {MAX_GRADE:g}], got {self.grade!r}"
            )


class VerticalAlignment:
    """Elevation profile: grade sections joined at PVIs by parabolic vertical curves.

    ``curve_lengths[k]`` is the length of the vertical curve centred on the PVI between section
    ``k`` and ``k + 1`` [m] (0 where the grade does not change). Elevation at s = 0 is ``z0``.
    """

    def __init__(self, sections: tuple[GradeSection, ...], curve_lengths, z0: float = 0.0):
        if len(sections) == 0:
            raise ValueError("vertical alignment needs at least one grade section")
        self.sections = tuple(sections)
        lv = np.asarray(curve_lengths, dtype=float)
        if lv.shape != (len(sections) - 1,):
            raise ValueError(
                f"curve_lengths needs {len(sections) - 1} entries, got shape {lv.shape}"
            )
        lengths = np.array([sec.length for sec in sections])
        grades = np.array([sec.grade for sec in sections])
        self.pvi = np.concatenate(([0.0], np.cumsum(lengths)))  # section boundaries [m]
        self.length = float(self.pvi[-1])
        self.curve_lengths = lv
        for k in range(len(sections)):
            need = (lv[k - 1] / 2 if k > 0 else 0.0) + (lv[k] / 2 if k < len(lv) else 0.0)
            if need > lengths[k] * (1.0 + 1e-12):
                raise ValueError(
                    f"vertical curves overlap on grade section {k}: they need {need:.2f} m, the "
                    f"section is {lengths[k]:.2f} m long (shorten the curves or lengthen it)"
                )
        # grade is piecewise linear through these breakpoints (constant on tangents)
        bs = [0.0]
        bg = [grades[0]]
        for k in range(len(lv)):
            if grades[k + 1] == grades[k]:
                continue
            if not lv[k] > 0.0:
                raise ValueError(f"curve_lengths[{k}] must be > 0 m where the grade changes")
            bs += [self.pvi[k + 1] - lv[k] / 2, self.pvi[k + 1] + lv[k] / 2]
            bg += [grades[k], grades[k + 1]]
        bs.append(self.length)
        bg.append(grades[-1])
        self._bs = np.array(bs)  # [m]
        self._bg = np.array(bg)  # [-]
        seg = np.diff(self._bs)
        self._slope = np.divide(np.diff(self._bg), seg, out=np.zeros_like(seg), where=seg > 0)
        rise = 0.5 * (self._bg[:-1] + self._bg[1:]) * seg  # [m] per breakpoint segment
        self._bz = z0 + np.concatenate(([0.0], np.cumsum(rise)))
        self.grades = grades

    def _locate(self, s: np.ndarray):
        j = np.clip(np.searchsorted(self._bs, s, side="right") - 1, 0, len(self._slope) - 1)
        u = s - self._bs[j]
        # beyond the ends: continue the end grade in a straight line
        rate = np.where((s < 0.0) | (s > self.length), 0.0, self._slope[j])
        return j, u, rate

    def elevation(self, s) -> np.ndarray:
        s = finite_array("s", s)
        j, u, rate = self._locate(s)
        below = s < 0.0
        return np.where(
            below, self._bz[0] + self._bg[0] * s, self._bz[j] + self._bg[j] * u + 0.5 * rate * u * u
        )

    def grade(self, s) -> np.ndarray:
        s = finite_array("s", s)
        j, u, rate = self._locate(s)
        return np.where(s < 0.0, self._bg[0], self._bg[j] + rate * u)

    def vertical_curvature(self, s) -> np.ndarray:
        """d(grade)/ds [1/m]: 1/R_v on vertical curves (negative on crests), 0 elsewhere."""
        s = finite_array("s", s)
        return self._locate(s)[2]


__all__ = [
    "ABSOLUTE_MIN_RADIUS",
    "MAX_GRADE",
    "Element",
    "GradeSection",
    "HorizontalAlignment",
    "VerticalAlignment",
    "arc",
    "clothoid",
    "curve",
    "tangent",
]
