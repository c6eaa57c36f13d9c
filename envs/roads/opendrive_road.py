"""One OpenDRIVE ``<road>`` in the model's terms: :class:`RoadPart` (:func:`road_part`).

- plan view: the ``<geometry>`` records chained from the first one's pose
  (:func:`~truckgym.envs.roads.opendrive_parse.geometry_elements`; a gap or kink between
  stated and chained starts is warned about);
- ``elevationProfile``: quadratic records exactly, cubic ones as pieces whose node elevations
  are exact and whose grade is within 1e-6 (:func:`~truckgym.envs.roads.sampled.cubic_grade_nodes`);
- ``lateralProfile`` ``superelevation`` (a roll angle, positive: the road falls to the right):
  the cross slope ``tan(superelevation)``, linear between nodes within 1e-6;
- lanes: the travel lane's centre offset from the reference line (``laneOffset`` plus the
  widths of the lanes inside it) and width, sampled along the road, and the shoulder beside it;
- ``<link>``: the predecessor and successor, for routes (:mod:`truckgym.envs.roads.opendrive`).

A road driven against its direction is :meth:`RoadPart.reversed`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from truckgym.envs.roads.alignment import HorizontalAlignment
from truckgym.envs.roads.opendrive_parse import (
    describe,
    eval_records,
    geometry_elements,
    number,
    records,
)
from truckgym.envs.roads.sampled import (
    cross_slope_nodes,
    cubic_grade_nodes,
    join_grade_nodes,
    merge_cross_slope,
    reverse_elements,
    warn,
)

#: [m] stated vs chained geometry start before a warning
JOINT_TOL = 0.01
#: [rad] stated vs chained geometry heading before a warning
HEADING_TOL = 1e-4
#: road content the model does not represent (warned about by name)
_UNSUPPORTED_ROAD = ("objects", "signals", "surface", "railroad")


@dataclass
class RoadPart:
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

    def reversed(self) -> RoadPart:
        """The road driven from its end to its start."""
        s, g, z = self.grade
        cs, cc = self.cross
        L = self.length
        ex, ey, eh = self.end
        return RoadPart(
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


def _spans(recs, total: float):
    """``(lo, hi, record)`` of the records in station order: each record holds from its start
    (the first from 0) to the next one's (the last to ``total``); empty spans are left out."""
    for m, rec in enumerate(recs):
        lo = 0.0 if m == 0 else rec[0]
        hi = recs[m + 1][0] if m + 1 < len(recs) else total
        if hi > lo:
            yield lo, hi, rec


def _plan_view(road, label: str, length: float):
    """(elements, start pose, end pose, length [m]) of the road's ``<planView>``: poses
    ``(x, y, heading)`` in the file's frame, the geometries chained from the first one."""
    pv = road.find("planView")
    geos = [] if pv is None else sorted(pv.findall("geometry"), key=lambda e: number(e, "s"))
    if not geos:
        raise ValueError(f"OpenDRIVE {describe(road)}: <planView> with a <geometry> is missing")
    elements, starts, stated = [], [], []
    s_file = number(geos[0], "s")
    for i, geo in enumerate(geos):
        at = f"{label} {describe(geo)}"
        s = number(geo, "s")
        if i and abs(s - s_file) > 1e-3:
            raise ValueError(
                f"OpenDRIVE {at}: starts at s = {s:g} m but the previous "
                f"geometry ends at {s_file:g} m"
            )
        els, th0, _ = geometry_elements(geo, at)
        starts.append(sum(e.length for e in elements))
        stated.append((number(geo, "x"), number(geo, "y"), number(geo, "hdg") + th0, at))
        elements += els
        s_file = s + number(geo, "length")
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
        if gap > JOINT_TOL or abs(dh) > HEADING_TOL:
            warn(
                f"OpenDRIVE {stated[j][3]}: its start is {gap:.3f} m and {dh:.2e} rad from the "
                "end of the previous geometry; the plan view is chained from the first one"
            )
    ex, ey = ha.end_xy
    end = (x0 + ch * ex - sh * ey, y0 + sh * ex + ch * ey, h0 + ha.end_heading)
    return elements, (x0, y0, h0), end, ha.length


def _elevation(road, label: str, total: float) -> tuple:
    """Grade nodes ``(s, g, z)`` of the road's ``<elevationProfile>`` over ``[0, total]``."""
    ep = road.find("elevationProfile")
    recs = records([] if ep is None else ep.findall("elevation"))
    if not recs:
        return (np.array([0.0, total]), np.zeros(2), np.zeros(2))
    if recs[0][0] > 1e-9:
        warn(
            f"OpenDRIVE {label}: the first <elevation> starts at s = {recs[0][0]:g} m; its "
            "polynomial is extended back to 0"
        )
    parts = []
    for lo, hi, (s0, a, b, c, d, el) in _spans(recs, total):
        u0 = lo - s0
        # re-expand about lo (only the first record can start before its s)
        b0 = b + u0 * (2 * c + 3 * d * u0)
        c0 = c + 3 * d * u0
        a0 = a + u0 * (b + u0 * (c + u0 * d))
        u, g, dz = cubic_grade_nodes(hi - lo, b0, c0, d)
        parts.append((u, g, a0 + dz, f" {describe(el)}"))
    return join_grade_nodes(parts, where=f"OpenDRIVE {label}")


def _superelevation(road, label: str, total: float) -> tuple:
    """Cross-slope nodes ``(s, c)`` of the road's ``<lateralProfile>`` over ``[0, total]``."""
    lp = road.find("lateralProfile")
    if lp is not None:
        for tag in ("shape", "crossfall"):
            if lp.find(tag) is not None:
                warn(f"OpenDRIVE {label}: <lateralProfile><{tag}> is not modelled and ignored")
    srecs = records([] if lp is None else lp.findall("superelevation"))
    if not srecs:
        return (np.array([0.0, total]), np.zeros(2))
    cparts = []
    for lo, hi, (s0, a, b, c, d, el) in _spans(srecs, total):
        uu = np.linspace(lo - s0, hi - s0, 33)
        phi = a + uu * (b + uu * (c + uu * d))
        d1 = b + uu * (2 * c + 3 * d * uu)
        d2 = 2 * c + 6 * d * uu
        sec2 = 1.0 / np.cos(phi) ** 2
        c2 = np.max(np.abs(2 * np.tan(phi) * sec2 * d1 * d1 + sec2 * d2))
        u = cross_slope_nodes(hi - lo, 1.2 * float(c2))
        w = u + lo - s0
        cparts.append((u, np.tan(a + w * (b + w * (c + w * d))), f" {describe(el)}"))
    cs = merge_cross_slope(cparts, where=f"OpenDRIVE {label}")
    return (cs[:, 0], cs[:, 1])


def _links(road) -> dict:
    """The road's ``<link>``: ``"predecessor"`` / ``"successor"`` -> (type, id, contact)."""
    links = {}
    ln = road.find("link")
    for kind in ("predecessor", "successor"):
        e = None if ln is None else ln.find(kind)
        if e is not None:
            links[kind] = (e.get("elementType", "road"), e.get("elementId"), e.get("contactPoint"))
    return links


def _lane_samples(road, forward: bool, lane: int | None, label: str):
    """Centre offsets and widths [m] of the travel lane along ``road``, and the shoulder."""
    lanes = road.find("lanes")
    length = number(road, "length")
    if lanes is None or lanes.find("laneSection") is None:
        raise ValueError(f"OpenDRIVE {label}: <lanes> with a <laneSection> is missing")
    offsets = records(lanes.findall("laneOffset"))
    sections = sorted(lanes.findall("laneSection"), key=lambda e: number(e, "s"))
    starts = [number(e, "s") for e in sections] + [length]
    side_name = "right" if forward else "left"
    sign = -1.0 if forward else 1.0
    t_all, w_all, shoulder = [], [], None
    for m, sec in enumerate(sections):
        side = sec.find(side_name)
        found = {}
        for ln in [] if side is None else side.findall("lane"):
            lid = int(number(ln, "id"))
            found[lid] = ln
            for bad in ("height",):
                if ln.find(bad) is not None:
                    warn(f"OpenDRIVE {label} {describe(sec)} lane {lid}: <{bad}> is not modelled")
        driving = [i for i, ln in found.items() if ln.get("type") == "driving"]
        if lane is None:
            if not driving:
                raise ValueError(
                    f"OpenDRIVE {label} {describe(sec)}: no lane of type 'driving' on "
                    f"the {side_name} (the direction of travel)"
                )
            k = min(driving) if forward else max(driving)
        else:
            k = -abs(lane) if forward else abs(lane)
            if k not in found:
                raise ValueError(
                    f"OpenDRIVE {label} {describe(sec)}: no lane {k} (lanes {sorted(found)})"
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
                    f"OpenDRIVE {label} {describe(sec)} lane {i}: {what} is not "
                    "supported (lane widths must be <width> records)"
                )
            recs = records(ln.findall("width"), "sOffset")
            widths[i] = eval_records(recs, s - s0)
        t = eval_records(offsets, s) + sign * (sum(widths[i] for i in inner) + 0.5 * widths[k])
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
                eval_records(records(found[out].findall("width"), "sOffset"), [0.0])[0]
            )
    return np.concatenate(t_all), np.concatenate(w_all), shoulder


def road_part(road, lane: int | None, forward: bool = True) -> RoadPart:
    """The :class:`RoadPart` of the ``<road>`` element ``road`` in its own direction, with the
    travel lane ``lane`` (an id, None: the outermost driving lane) on the side driven when it is
    travelled ``forward`` (the right) or backwards (the left)."""
    rid = road.get("id")
    if rid is None:
        raise ValueError(f"OpenDRIVE {describe(road)}: attribute 'id' is missing")
    label = f"road '{rid}'"
    length = number(road, "length")
    for tag in _UNSUPPORTED_ROAD:
        el = road.find(tag)
        if el is not None and len([c for c in el if isinstance(c.tag, str)]):
            warn(f"OpenDRIVE {label}: <{tag}> ({len(el)} entries) is not modelled and ignored")
    elements, start, end, total = _plan_view(road, label, length)
    grade = _elevation(road, label, total)
    cross = _superelevation(road, label, total)
    links = _links(road)
    t, w, shoulder = _lane_samples(road, forward, lane, label)
    return RoadPart(
        str(rid), label, elements, start, end, total, grade, cross, t, w, shoulder, links
    )


__all__ = ["HEADING_TOL", "JOINT_TOL", "RoadPart", "road_part"]
