"""ASAM OpenDRIVE (.xodr) import and export of roads (parsed and written with lxml).

Import (:func:`opendrive_spec`, ``Road.from_opendrive``) maps one OpenDRIVE road, or a route of
roads joined by their ``<link>`` predecessor/successor, onto a :class:`RoadSpec`:

- plan view: ``line``, ``arc`` and ``spiral`` become tangents, arcs and clothoids exactly;
  ``paramPoly3`` (and the deprecated ``poly3``) become clothoid pieces of at most
  :data:`~truckgym.envs.roads.sampled.PLAN_STEP` that reach the curve's heading exactly at
  every piece end (:mod:`truckgym.envs.roads.sampled`);
- ``elevationProfile``: quadratic records exactly, cubic ones as pieces whose node elevations
  are exact and whose grade is within 1e-6;
- ``lateralProfile`` ``superelevation`` (a roll angle, positive: the road falls to the right):
  the cross slope ``tan(superelevation)``, linear between nodes within 1e-6;
- lanes: the travel lane (``lane``: an id, or the outermost driving lane in the direction of
  travel) gives the lane width and its centre's offset from the reference line (``laneOffset``
  plus the widths of the lanes inside it); the model keeps one value of each (the mean, with a
  warning if they vary by more than 5 cm).

The road's local frame starts at the first geometry's point, heading along it, at z = 0; that
pose in the file's frame is kept as ``RoadSpec.placement`` (with the header's
``geoReference``). Roughness, adhesion and zones come from the arguments.

Export (:func:`write_opendrive`, ``Road.to_opendrive``) writes OpenDRIVE 1.6: one road, its
elements as line/arc/spiral, one elevation record per vertical-alignment segment (quadratic),
one superelevation record per cross-slope segment (the cubic Hermite of ``atan`` of the linear
cross slope), and the cross-section as lanes: the carriageway's driving lanes on the right of a
``laneOffset`` line at the carriageway's left edge, a shoulder and a verge (type ``border``)
each side.
"""

from __future__ import annotations

import datetime
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from truckgym.envs.roads.alignment import Element, HorizontalAlignment
from truckgym.envs.roads.sampled import (
    PLAN_STEP,
    assemble_spec,
    check_curvature,
    constant_value,
    cross_slope_nodes,
    cubic_grade_nodes,
    elements_from_headings,
    join_grade_nodes,
    lane_cross_section,
    merge_cross_slope,
    reverse_elements,
    warn,
)
from truckgym.envs.roads.spec import CrossSection, Placement, RoadSpec

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_JOINT_TOL = 0.01  # [m] stated vs chained geometry start before a warning
_HEADING_TOL = 1e-4  # [rad]
_LANE_TOL = 0.05  # [m] lane width / offset variation before a warning
#: top-level and road content the model does not represent (warned about by name)
_UNSUPPORTED_TOP = ("junction", "junctionGroup", "controller", "station")
_UNSUPPORTED_ROAD = ("objects", "signals", "surface", "railroad")


# ------------------------------------------------------------------ parsing helpers
def _where(el) -> str:
    attrs = " ".join(f"{k}='{el.get(k)}'" for k in ("id", "s") if el.get(k) is not None)
    return f"<{el.tag}{' ' + attrs if attrs else ''}> (line {el.sourceline})"


def _num(el, name: str, default: float | None = None) -> float:
    v = el.get(name)
    if v is None:
        if default is not None:
            return default
        raise ValueError(f"OpenDRIVE {_where(el)}: attribute '{name}' is missing")
    try:
        x = float(v)
    except ValueError:
        raise ValueError(
            f"OpenDRIVE {_where(el)}: attribute '{name}' must be a number, got {v!r}"
        ) from None
    if not math.isfinite(x):
        raise ValueError(f"OpenDRIVE {_where(el)}: attribute '{name}' must be finite, got {v!r}")
    return x


def _poly(el, s_name: str = "s"):
    return (_num(el, s_name), _num(el, "a"), _num(el, "b"), _num(el, "c"), _num(el, "d"))


def _records(els, s_name: str = "s"):
    return sorted(((*_poly(e, s_name), e) for e in els), key=lambda r: r[0])


def _eval_records(recs, s, default: float = 0.0) -> np.ndarray:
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


def _load(path) -> etree._Element:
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
def _polyval(coef, p):
    a, b, c, d = coef
    return a + p * (b + p * (c + p * d))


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


def _geometry_elements(geo, where: str):
    """(elements, local start heading [rad], length [m]) of one <geometry>."""
    length = _num(geo, "length")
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
        k = _num(g, "curvature")
        check_curvature(k, f"OpenDRIVE {where} <arc>")
        return [Element(length, k, k)], 0.0, length
    if g.tag == "spiral":
        k0, k1 = _num(g, "curvStart"), _num(g, "curvEnd")
        for k in (k0, k1):
            check_curvature(k, f"OpenDRIVE {where} <spiral>")
        return [Element(length, k0, k1)], 0.0, length
    if g.tag == "paramPoly3":
        U = tuple(_num(g, n) for n in ("aU", "bU", "cU", "dU"))
        V = tuple(_num(g, n) for n in ("aV", "bV", "cV", "dV"))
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
        V = tuple(_num(g, n) for n in ("a", "b", "c", "d"))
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


# ------------------------------------------------------------------ one road
@dataclass
class _Part:
    """One OpenDRIVE road in the model's terms, in its own direction."""

    id: str
    label: str
    elements: list
    start: tuple  # (x, y, heading) in the file's frame
    end: tuple
    length: float  # [m]
    grade: tuple  # (s, g, z) nodes, z absolute
    cross: tuple  # (s, c) nodes
    lane_offset: np.ndarray  # [m] samples of the travel-lane centre
    lane_width: np.ndarray  # [m]
    shoulder: float | None
    links: dict = field(default_factory=dict)  # "predecessor"/"successor" -> (type, id, contact)

    def reversed(self) -> _Part:
        s, g, z = self.grade
        cs, cc = self.cross
        L = self.length
        ex, ey, eh = self.end
        return _Part(
            self.id,
            self.label + " (driven backwards)",
            reverse_elements(self.elements),
            (ex, ey, eh + math.pi),
            (self.start[0], self.start[1], self.start[2] + math.pi),
            L,
            (L - s[::-1], -g[::-1], z[::-1]),
            (L - cs[::-1], -cc[::-1]),
            -self.lane_offset,
            self.lane_width,
            self.shoulder,
            self.links,
        )


def _lane_samples(road, forward: bool, lane: int | None, label: str):
    """Centre offsets and widths [m] of the travel lane along ``road``, and the shoulder."""
    lanes = road.find("lanes")
    length = _num(road, "length")
    if lanes is None or lanes.find("laneSection") is None:
        raise ValueError(f"OpenDRIVE {label}: <lanes> with a <laneSection> is missing")
    offsets = _records(lanes.findall("laneOffset"))
    sections = sorted(lanes.findall("laneSection"), key=lambda e: _num(e, "s"))
    starts = [_num(e, "s") for e in sections] + [length]
    side_name = "right" if forward else "left"
    sign = -1.0 if forward else 1.0
    t_all, w_all, shoulder = [], [], None
    for m, sec in enumerate(sections):
        side = sec.find(side_name)
        found = {}
        for ln in [] if side is None else side.findall("lane"):
            lid = int(_num(ln, "id"))
            found[lid] = ln
            for bad in ("height",):
                if ln.find(bad) is not None:
                    warn(f"OpenDRIVE {label} {_where(sec)} lane {lid}: <{bad}> is not modelled")
        driving = [i for i, ln in found.items() if ln.get("type") == "driving"]
        if lane is None:
            if not driving:
                raise ValueError(
                    f"OpenDRIVE {label} {_where(sec)}: no lane of type 'driving' on "
                    f"the {side_name} (the direction of travel)"
                )
            k = min(driving) if forward else max(driving)
        else:
            k = -abs(lane) if forward else abs(lane)
            if k not in found:
                raise ValueError(
                    f"OpenDRIVE {label} {_where(sec)}: no lane {k} (lanes {sorted(found)})"
                )
        s0, s1 = starts[m], starts[m + 1]
        s = np.linspace(s0, s1, 21)
        inner = [i for i in found if abs(i) < abs(k)]
        widths = {}
        for i in [*inner, k]:
            ln = found[i]
            if ln.find("width") is None:
                what = "<border>" if ln.find("border") is not None else "no <width>"
                raise ValueError(
                    f"OpenDRIVE {label} {_where(sec)} lane {i}: {what} is not "
                    "supported (lane widths must be <width> records)"
                )
            recs = _records(ln.findall("width"), "sOffset")
            widths[i] = _eval_records(recs, s - s0)
        t = _eval_records(offsets, s) + sign * (sum(widths[i] for i in inner) + 0.5 * widths[k])
        t_all.append(t)
        w_all.append(widths[k])
        out = k - 1 if forward else k + 1
        if (
            m == 0
            and out in found
            and found[out].get("type") == "shoulder"
            and found[out].find("width") is not None
        ):
            shoulder = float(
                _eval_records(_records(found[out].findall("width"), "sOffset"), [0.0])[0]
            )
    return np.concatenate(t_all), np.concatenate(w_all), shoulder


def _road_part(road, lane: int | None, forward: bool = True) -> _Part:
    rid = road.get("id")
    if rid is None:
        raise ValueError(f"OpenDRIVE {_where(road)}: attribute 'id' is missing")
    label = f"road '{rid}'"
    length = _num(road, "length")
    for tag in _UNSUPPORTED_ROAD:
        el = road.find(tag)
        if el is not None and len([c for c in el if isinstance(c.tag, str)]):
            warn(f"OpenDRIVE {label}: <{tag}> ({len(el)} entries) is not modelled and ignored")
    pv = road.find("planView")
    geos = [] if pv is None else sorted(pv.findall("geometry"), key=lambda e: _num(e, "s"))
    if not geos:
        raise ValueError(f"OpenDRIVE {_where(road)}: <planView> with a <geometry> is missing")
    elements, starts, stated = [], [], []
    s_file = _num(geos[0], "s")
    for i, geo in enumerate(geos):
        where = f"{label} {_where(geo)}"
        s = _num(geo, "s")
        if i and abs(s - s_file) > 1e-3:
            raise ValueError(
                f"OpenDRIVE {where}: starts at s = {s:g} m but the previous "
                f"geometry ends at {s_file:g} m"
            )
        els, th0, _ = _geometry_elements(geo, where)
        starts.append(sum(e.length for e in elements))
        stated.append((_num(geo, "x"), _num(geo, "y"), _num(geo, "hdg") + th0, where))
        elements += els
        s_file = s + _num(geo, "length")
    if abs(s_file - length) > 1e-3:
        warn(f"OpenDRIVE {label}: length says {length:g} m, the geometries add up to {s_file:g} m")
    ha = HorizontalAlignment(tuple(elements))
    x0, y0, h0, _ = stated[0]
    ch, sh = math.cos(h0), math.sin(h0)
    x, y, hd, _ = ha.evaluate(np.array(starts))
    for j in range(1, len(stated)):
        wx, wy = x0 + ch * x[j] - sh * y[j], y0 + sh * x[j] + ch * y[j]
        gap = math.hypot(wx - stated[j][0], wy - stated[j][1])
        dh = (hd[j] + h0 - stated[j][2] + math.pi) % (2 * math.pi) - math.pi
        if gap > _JOINT_TOL or abs(dh) > _HEADING_TOL:
            warn(
                f"OpenDRIVE {stated[j][3]}: its start is {gap:.3f} m and {dh:.2e} rad from the "
                "end of the previous geometry; the plan view is chained from the first one"
            )
    ex, ey = ha.end_xy
    end = (x0 + ch * ex - sh * ey, y0 + sh * ex + ch * ey, h0 + ha.end_heading)
    total = ha.length
    # ---- elevation
    ep = road.find("elevationProfile")
    recs = _records([] if ep is None else ep.findall("elevation"))
    if not recs:
        grade = (np.array([0.0, total]), np.zeros(2), np.zeros(2))
    else:
        if recs[0][0] > 1e-9:
            warn(
                f"OpenDRIVE {label}: the first <elevation> starts at s = {recs[0][0]:g} m; its "
                "polynomial is extended back to 0"
            )
        parts = []
        for m, (s0, a, b, c, d, el) in enumerate(recs):
            lo = 0.0 if m == 0 else s0
            hi = recs[m + 1][0] if m + 1 < len(recs) else total
            if not hi > lo:
                continue
            u0 = lo - s0
            # re-expand about lo (only the first record can start before its s)
            b0 = b + u0 * (2 * c + 3 * d * u0)
            c0 = c + 3 * d * u0
            a0 = a + u0 * (b + u0 * (c + u0 * d))
            u, g, dz = cubic_grade_nodes(hi - lo, b0, c0, d)
            parts.append((u, g, a0 + dz, f" {_where(el)}"))
        grade = join_grade_nodes(parts, where=f"OpenDRIVE {label}")
    # ---- superelevation
    lp = road.find("lateralProfile")
    if lp is not None:
        for tag in ("shape", "crossfall"):
            if lp.find(tag) is not None:
                warn(f"OpenDRIVE {label}: <lateralProfile><{tag}> is not modelled and ignored")
    srecs = _records([] if lp is None else lp.findall("superelevation"))
    if not srecs:
        cross = (np.array([0.0, total]), np.zeros(2))
    else:
        cparts = []
        for m, (s0, a, b, c, d, el) in enumerate(srecs):
            lo = 0.0 if m == 0 else s0
            hi = srecs[m + 1][0] if m + 1 < len(srecs) else total
            if not hi > lo:
                continue
            uu = np.linspace(lo - s0, hi - s0, 33)
            phi = a + uu * (b + uu * (c + uu * d))
            d1 = b + uu * (2 * c + 3 * d * uu)
            d2 = 2 * c + 6 * d * uu
            sec2 = 1.0 / np.cos(phi) ** 2
            c2 = np.max(np.abs(2 * np.tan(phi) * sec2 * d1 * d1 + sec2 * d2))
            u = cross_slope_nodes(hi - lo, 1.2 * float(c2))
            w = u + lo - s0
            cparts.append((u, np.tan(a + w * (b + w * (c + w * d))), f" {_where(el)}"))
        cs = merge_cross_slope(cparts, where=f"OpenDRIVE {label}")
        cross = (cs[:, 0], cs[:, 1])
    links = {}
    ln = road.find("link")
    for kind in ("predecessor", "successor"):
        e = None if ln is None else ln.find(kind)
        if e is not None:
            links[kind] = (e.get("elementType", "road"), e.get("elementId"), e.get("contactPoint"))
    t, w, shoulder = _lane_samples(road, forward, lane, label)
    return _Part(
        str(rid), label, elements, (x0, y0, h0), end, total, grade, cross, t, w, shoulder, links
    )


# ------------------------------------------------------------------ routes
def _next_direction(prev: _Part, prev_fwd: bool, nxt_el, route_ids) -> bool:
    """Whether the next road of the route is driven forwards, from the links."""
    a, b = prev.id, nxt_el.get("id")
    exit_kind = "successor" if prev_fwd else "predecessor"
    link = prev.links.get(exit_kind)
    if link is not None and link[0] == "road" and link[1] == b:
        if link[2] not in ("start", "end"):
            raise ValueError(
                f"OpenDRIVE road '{a}' <link><{exit_kind}>: contactPoint must be "
                f"'start' or 'end', got {link[2]!r}"
            )
        return link[2] == "start"
    ln = nxt_el.find("link")
    for kind in ("predecessor", "successor"):
        e = None if ln is None else ln.find(kind)
        if e is not None and e.get("elementType", "road") == "road" and e.get("elementId") == a:
            # the next road names this one: check it names the end we leave from
            cp = e.get("contactPoint")
            if cp is not None and cp != ("end" if prev_fwd else "start"):
                continue
            return kind == "predecessor"
    got = "nothing" if link is None else f"{link[0]} '{link[1]}'"
    raise ValueError(
        f"OpenDRIVE route {route_ids}: road '{a}' does not link to road '{b}' "
        f"(road '{a}' <link><{exit_kind}> is {got}, and road '{b}' <link> does not "
        f"name road '{a}' at that end)"
    )


def opendrive_spec(
    path,
    road_id: str | int | None = None,
    lane: int | None = None,
    route=None,
    *,
    road_class: str | None = "B",
    surface="dry_asphalt",
    zones=(),
    design_speed: float | None = None,
    cross_section: CrossSection | None = None,
    name: str | None = None,
) -> RoadSpec:
    """The :class:`RoadSpec` of road ``road_id`` (or the file's only road), or of ``route`` (a
    list of road ids, driven in that order along their links), of the OpenDRIVE file ``path``.

    ``lane``: the travel lane's id (on roads driven backwards its sign flips), default the
    outermost driving lane in the direction of travel. ``road_class`` (ISO 8608, or None),
    ``surface`` and ``zones`` as for :class:`RoadSpec`; ``design_speed`` [km/h] default the
    highest JTG class whose limit radius the alignment keeps; ``cross_section`` the shoulders,
    verges and verge condition (the lane comes from the file).
    """
    root = _load(path)
    for tag in _UNSUPPORTED_TOP:
        for el in root.findall(tag):
            warn(
                f"OpenDRIVE {_where(el)}: {tag} geometry and connections are not modelled "
                "(a route may name its connecting roads)"
            )
    roads = {r.get("id"): r for r in root.findall("road")}
    if not roads:
        raise ValueError(f"OpenDRIVE file {str(path)!r}: no <road>")
    if lane is not None and (isinstance(lane, bool) or not isinstance(lane, int) or lane == 0):
        raise ValueError(f"lane must be a non-zero lane id or None, got {lane!r}")
    if route is not None and road_id is not None:
        raise ValueError("give road_id or route, not both")
    if route is None:
        if road_id is None:
            if len(roads) != 1:
                raise ValueError(
                    f"OpenDRIVE file {str(path)!r} has {len(roads)} roads "
                    f"({', '.join(map(repr, roads))}): pass road_id or route"
                )
            road_id = next(iter(roads))
        route = [road_id]
    route = [str(r) for r in route]
    if not route:
        raise ValueError("route must name at least one road id")
    for i, rid in enumerate(route):
        if rid not in roads:
            raise ValueError(
                f"OpenDRIVE route[{i}]: no <road id='{rid}'> in {str(path)!r} "
                f"(ids: {', '.join(map(repr, roads))})"
            )
    parts, fwd = [], True
    for i, rid in enumerate(route):
        if i:
            fwd = _next_direction(parts[-1], fwd, roads[rid], route)
        part = _road_part(roads[rid], lane, fwd)
        if not fwd:
            part = part.reversed()
        if parts:
            px, py, ph = parts[-1].end
            gap = math.hypot(part.start[0] - px, part.start[1] - py)
            dh = (part.start[2] - ph + math.pi) % (2 * math.pi) - math.pi
            if gap > _JOINT_TOL or abs(dh) > _HEADING_TOL:
                warn(
                    f"OpenDRIVE route: {part.label} starts {gap:.3f} m and {dh:.2e} rad from the "
                    f"end of {parts[-1].label}; the plan view is chained"
                )
        parts.append(part)
    elements = [e for p in parts for e in p.elements]
    s, g, z = join_grade_nodes([(*p.grade, p.label) for p in parts], where="OpenDRIVE route: ")
    cs = merge_cross_slope([(*p.cross, p.label) for p in parts], where="OpenDRIVE route: ")
    label = f"OpenDRIVE {', '.join(p.label for p in parts)}"
    width = constant_value(
        "lane width", np.concatenate([p.lane_width for p in parts]), label, _LANE_TOL
    )
    offset = constant_value(
        "lane centre offset", np.concatenate([p.lane_offset for p in parts]), label, _LANE_TOL
    )
    xs = lane_cross_section(cross_section, width, offset, parts[0].shoulder)
    header = root.find("header")
    geo = header.find("geoReference") if header is not None else None
    x0, y0, h0 = parts[0].start
    placement = Placement(
        x0, y0, float(z[0]), h0, "" if geo is None or geo.text is None else geo.text.strip()
    )
    title = name if name is not None else f"{Path(path).name}: road {' -> '.join(route)}"
    return assemble_spec(
        elements,
        (s, g),
        np.column_stack([cs[:, 0], cs[:, 1]]),
        xs,
        design_speed=design_speed,
        road_class=road_class,
        surface=surface,
        zones=zones,
        placement=placement,
        name=title,
    )


# ------------------------------------------------------------------ export
def _f(v: float) -> str:
    return repr(float(v))


def write_opendrive(road, path) -> Path:
    """Write ``road`` (a :class:`~truckgym.envs.roads.road.Road`) as OpenDRIVE 1.6 to ``path``."""
    spec = road.spec
    pl = spec.placement or Placement()
    al, va = road.alignment, road.vertical
    root = etree.Element("OpenDRIVE")
    hx, hy, _ = pl.to_world(road._xc, road._yc)
    head = etree.SubElement(
        root,
        "header",
        revMajor="1",
        revMinor="6",
        name=spec.name or "truckgym road",
        version="1.0",
        date=datetime.date.today().isoformat(),
        north=_f(np.max(hy)),
        south=_f(np.min(hy)),
        east=_f(np.max(hx)),
        west=_f(np.min(hx)),
        vendor="truckgym",
    )
    if pl.geo_reference:
        etree.SubElement(head, "geoReference").text = etree.CDATA(pl.geo_reference)
    r = etree.SubElement(
        root,
        "road",
        name=spec.name or "road",
        length=_f(spec.length),
        id="1",
        junction="-1",
        rule="RHT",
    )
    etree.SubElement(r, "link")
    etree.SubElement(r, "type", s="0.0", type="motorway")
    pv = etree.SubElement(r, "planView")
    wx, wy, _ = pl.to_world(al._x0, al._y0)
    for i, e in enumerate(spec.horizontal):
        geo = etree.SubElement(
            pv,
            "geometry",
            s=_f(al.starts[i]),
            x=_f(wx[i]),
            y=_f(wy[i]),
            hdg=_f(pl.heading + al._h0[i]),
            length=_f(e.length),
        )
        if e.kind == "tangent":
            etree.SubElement(geo, "line")
        elif e.kind == "arc":
            etree.SubElement(geo, "arc", curvature=_f(e.k_start))
        else:
            etree.SubElement(geo, "spiral", curvStart=_f(e.k_start), curvEnd=_f(e.k_end))
    ep = etree.SubElement(r, "elevationProfile")
    bs = va._bs
    for j in range(len(bs) - 1):
        if not bs[j + 1] > bs[j]:
            continue
        etree.SubElement(
            ep,
            "elevation",
            s=_f(bs[j]),
            a=_f(pl.z + va._bz[j]),
            b=_f(va._bg[j]),
            c=_f(0.5 * va._slope[j]),
            d="0.0",
        )
    lp = etree.SubElement(r, "lateralProfile")
    cs_s, cs_c = road._cs_s, road._cs_c
    for j in range(len(cs_s) - 1):
        L = cs_s[j + 1] - cs_s[j]
        if not L > 0.0:
            continue
        c0, c1 = cs_c[j], cs_c[j + 1]
        p0, p1 = math.atan(c0), math.atan(c1)
        rate = (c1 - c0) / L
        d0, d1 = rate / (1.0 + c0 * c0), rate / (1.0 + c1 * c1)
        cc = (3.0 * (p1 - p0) / L - 2.0 * d0 - d1) / L
        dd = (d0 + d1 - 2.0 * (p1 - p0) / L) / (L * L)
        etree.SubElement(
            lp, "superelevation", s=_f(cs_s[j]), a=_f(p0), b=_f(d0), c=_f(cc), d=_f(dd)
        )
    xs = spec.cross_section
    n, w, i = xs.n_lanes, xs.lane_width, xs.travel_lane
    lanes = etree.SubElement(r, "lanes")
    etree.SubElement(
        lanes,
        "laneOffset",
        s="0.0",
        a=_f(xs.lane_centre + (n - i - 0.5) * w),
        b="0.0",
        c="0.0",
        d="0.0",
    )
    sec = etree.SubElement(lanes, "laneSection", s="0.0")
    outer = [("shoulder", xs.shoulder_width), ("border", xs.verge_width)]
    left = etree.SubElement(sec, "left")
    lid = 1
    for kind, width in outer:
        if width > 0.0:
            _lane(left, lid, kind, width)
            lid += 1
    _lane(etree.SubElement(sec, "center"), 0, "none", None)
    right = etree.SubElement(sec, "right")
    for k in range(1, n + 1):
        _lane(right, -k, "driving", w)
    lid = -n - 1
    for kind, width in outer:
        if width > 0.0:
            _lane(right, lid, kind, width)
            lid -= 1
    path = Path(path)
    etree.ElementTree(root).write(
        str(path), xml_declaration=True, encoding="UTF-8", pretty_print=True
    )
    return path


def _lane(parent, lid: int, kind: str, width: float | None) -> None:
    ln = etree.SubElement(parent, "lane", id=str(lid), type=kind, level="false")
    if width is not None:
        etree.SubElement(ln, "width", sOffset="0.0", a=_f(width), b="0.0", c="0.0", d="0.0")


__all__ = ["opendrive_spec", "write_opendrive"]
