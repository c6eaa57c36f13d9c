"""Reading OpenDRIVE XML (lxml): attribute values, polynomial records, the file, the plan view.

The helpers every part of the import uses - :func:`number` (an attribute's finite number, the
error naming the element and its line: :func:`describe`), :func:`records` and
:func:`eval_records` (OpenDRIVE's cubic records ``a + b u + c u^2 + d u^3``), :func:`load` (the
checked file) - and the plan view: :func:`geometry_elements` maps one ``<geometry>`` onto model
elements, ``line``, ``arc`` and ``spiral`` exactly, ``paramPoly3`` and ``poly3`` as clothoid
pieces of at most :data:`~truckgym.envs.roads.sampled.PLAN_STEP` that reach the curve's heading
at every piece end (:func:`~truckgym.envs.roads.sampled.elements_from_headings`). One road in
the model's terms is :mod:`~truckgym.envs.roads.opendrive_road`, the spec
:mod:`~truckgym.envs.roads.opendrive`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from lxml import etree

from truckgym.envs.roads.alignment import Element
from truckgym.envs.roads.sampled import (
    PLAN_STEP,
    check_curvature,
    elements_from_headings,
    parse_number,
    warn,
)

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


# ------------------------------------------------------------------ values and records
def describe(el) -> str:
    """The element for a message: its tag, ``id`` and ``s``, and its line in the file."""
    attrs = " ".join(f"{k}='{el.get(k)}'" for k in ("id", "s") if el.get(k) is not None)
    return f"<{el.tag}{' ' + attrs if attrs else ''}> (line {el.sourceline})"


def number(el, name: str, default: float | None = None) -> float:
    """The finite number of attribute ``name`` of element ``el`` (``default`` when it is
    missing, if given); the error names the element, its line and the attribute."""
    v = el.get(name)
    if v is None:
        if default is not None:
            return default
        raise ValueError(f"OpenDRIVE {describe(el)}: attribute '{name}' is missing")
    return parse_number(v, f"OpenDRIVE {describe(el)}: attribute '{name}'")


def poly(el, s_name: str = "s"):
    """``(s, a, b, c, d)`` of a polynomial record (``s_name``: its station attribute)."""
    return (number(el, s_name), number(el, "a"), number(el, "b"), number(el, "c"), number(el, "d"))


def records(els, s_name: str = "s"):
    """The polynomial records of ``els`` as ``(s, a, b, c, d, element)``, by station."""
    return sorted(((*poly(e, s_name), e) for e in els), key=lambda r: r[0])


def eval_records(recs, s, default: float = 0.0) -> np.ndarray:
    """A piecewise cubic (OpenDRIVE records) at stations ``s``."""
    s = np.asarray(s, dtype=float)
    out = np.full(s.shape, default)
    if not recs:
        return out
    starts = np.array([r[0] for r in recs])
    j = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(recs) - 1)
    for m, (s0, a, b, c, d, _) in enumerate(recs):
        sel = j == m
        u = s[sel] - s0
        out[sel] = a + u * (b + u * (c + u * d))
    return out


def load(path) -> etree._Element:
    """The root of the OpenDRIVE file ``path`` (checked: well-formed, <OpenDRIVE>, <header>)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"OpenDRIVE file {str(path)!r} does not exist")
    try:
        root = etree.parse(str(path), etree.XMLParser(resolve_entities=False)).getroot()
    except etree.XMLSyntaxError as exc:
        raise ValueError(f"OpenDRIVE file {str(path)!r} is not well-formed XML: {exc}") from None
    if root.tag != "OpenDRIVE":
        raise ValueError(
            f"OpenDRIVE file {str(path)!r}: the root element must be <OpenDRIVE>, got <{root.tag}>"
        )
    if root.find("header") is None:
        raise ValueError(f"OpenDRIVE file {str(path)!r}: <header> is missing")
    return root


# ------------------------------------------------------------------ plan view
def _dpoly(coef, p):
    _, b, c, d = coef
    return b + p * (2.0 * c + 3.0 * d * p)


def _ddpoly(coef, p):
    return 2.0 * coef[2] + 6.0 * coef[3] * p


def _speed(U, V, p):
    return np.hypot(_dpoly(U, p), _dpoly(V, p))


def _arclen(U, V, p0, p1, n: int = 1) -> float:
    edges = np.linspace(p0, p1, n + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[:-1] + edges[1:])
    p = mid[:, None] + half[:, None] * _GL_X[None, :]
    return float(np.sum(half[:, None] * _GL_W[None, :] * _speed(U, V, p)))


def _poly_curve_elements(U, V, p_end: float, where: str):
    """Clothoid pieces of the parametric cubic (U(p), V(p)), p in [0, p_end]: elements, the
    local start heading and the integrated length."""
    length = _arclen(U, V, 0.0, p_end, 64)
    if not length > 0.0:
        raise ValueError(f"{where}: the curve has zero length")
    n = max(2, 2 * math.ceil(0.5 * length / PLAN_STEP))
    h = length / n
    p = np.empty(n + 1)
    p[0], p[-1] = 0.0, p_end
    s_prev, q = 0.0, 0.0
    for i in range(1, n):
        target = i * h
        x = q + (target - s_prev) / float(_speed(U, V, q))
        for _ in range(6):
            x += (target - s_prev - _arclen(U, V, q, x)) / float(_speed(U, V, x))
        p[i] = x
        s_prev = s_prev + _arclen(U, V, q, x)
        q = x
    du, dv = _dpoly(U, p), _dpoly(V, p)
    theta = np.unwrap(np.arctan2(dv, du))
    k = (du * _ddpoly(V, p) - dv * _ddpoly(U, p)) / np.hypot(du, dv) ** 3
    for kk in k:
        check_curvature(float(kk), where)
    s = np.linspace(0.0, length, n + 1)
    elems = elements_from_headings(s, theta - theta[0], float(k[0]))
    return elems, float(theta[0]), length


def geometry_elements(geo, where: str):
    """(elements, local start heading [rad], length [m]) of one <geometry>."""
    length = number(geo, "length")
    if not length > 0.0:
        raise ValueError(f"OpenDRIVE {where}: attribute 'length' must be > 0, got {length!r}")
    kids = [c for c in geo if isinstance(c.tag, str)]
    if len(kids) != 1:
        raise ValueError(
            f"OpenDRIVE {where}: needs exactly one of <line>, <arc>, <spiral>, "
            f"<paramPoly3>, <poly3>, got {[c.tag for c in kids]}"
        )
    g = kids[0]
    if g.tag == "line":
        return [Element(length)], 0.0, length
    if g.tag == "arc":
        k = number(g, "curvature")
        check_curvature(k, f"OpenDRIVE {where} <arc>")
        return [Element(length, k, k)], 0.0, length
    if g.tag == "spiral":
        k0, k1 = number(g, "curvStart"), number(g, "curvEnd")
        for k in (k0, k1):
            check_curvature(k, f"OpenDRIVE {where} <spiral>")
        return [Element(length, k0, k1)], 0.0, length
    if g.tag == "paramPoly3":
        U = tuple(number(g, n) for n in ("aU", "bU", "cU", "dU"))
        V = tuple(number(g, n) for n in ("aV", "bV", "cV", "dV"))
        p_range = g.get("pRange", "normalized")
        if p_range not in ("normalized", "arcLength"):
            raise ValueError(
                f"OpenDRIVE {where} <paramPoly3>: pRange must be 'normalized' or "
                f"'arcLength', got {p_range!r}"
            )
        p_end = 1.0 if p_range == "normalized" else length
        if U[0] != 0.0 or V[0] != 0.0:
            warn(
                f"OpenDRIVE {where} <paramPoly3>: aU/aV are not 0; the curve is taken from its "
                "own start point"
            )
    elif g.tag == "poly3":
        V = tuple(number(g, n) for n in ("a", "b", "c", "d"))
        U = (0.0, 1.0, 0.0, 0.0)
        # u where the arc length reaches the length (u <= length)
        lo, hi = 0.0, length
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _arclen(U, V, 0.0, mid, 16) < length else (lo, mid)
        p_end = 0.5 * (lo + hi)
    else:
        raise ValueError(
            f"OpenDRIVE {where}: unknown geometry <{g.tag}> (allowed: line, arc, "
            "spiral, paramPoly3, poly3)"
        )
    elems, th0, got = _poly_curve_elements(U, V, p_end, f"OpenDRIVE {where} <{g.tag}>")
    if abs(got - length) > 1e-3:
        warn(
            f"OpenDRIVE {where} <{g.tag}>: the curve is {got:.4f} m long, the geometry says "
            f"{length:.4f} m; the curve's own length is used"
        )
    return elems, th0, got


__all__ = ["describe", "eval_records", "geometry_elements", "load", "number", "poly", "records"]
