"""ASAM OpenDRIVE (.xodr) import and export of roads (parsed and written with lxml).

Import (:func:`opendrive_spec`, ``Road.from_opendrive``) maps one OpenDRIVE road, or a route of
roads joined by their ``<link>`` predecessor/successor, onto a :class:`RoadSpec` (reading the
XML and the plan view: :mod:`~truckgym.envs.roads.opendrive_parse`; one road's profiles and
lanes: :mod:`~truckgym.envs.roads.opendrive_road`; the route and the spec: here):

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
plan view, profiles and cross-section as lanes (:mod:`~truckgym.envs.roads.opendrive_export`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from truckgym.envs.roads.opendrive_export import write_opendrive
from truckgym.envs.roads.opendrive_parse import describe, load
from truckgym.envs.roads.opendrive_road import HEADING_TOL, JOINT_TOL, RoadPart, road_part
from truckgym.envs.roads.sampled import (
    ImportOptions,
    assemble_spec,
    constant_value,
    join_grade_nodes,
    lane_cross_section,
    merge_cross_slope,
    warn,
)
from truckgym.envs.roads.spec import Placement, RoadSpec

_LANE_TOL = 0.05  # [m] lane width / offset variation before a warning
#: top-level content the model does not represent (warned about by name)
_UNSUPPORTED_TOP = ("junction", "junctionGroup", "controller", "station")


def _next_direction(prev: RoadPart, prev_fwd: bool, nxt_el, route_ids) -> bool:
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
    path, road_id: str | int | None = None, lane: int | None = None, route=None, **options
) -> RoadSpec:
    """The :class:`RoadSpec` of road ``road_id`` (or the file's only road), or of ``route`` (a
    list of road ids, driven in that order along their links), of the OpenDRIVE file ``path``.

    ``lane``: the travel lane's id (on roads driven backwards its sign flips), default the
    outermost driving lane in the direction of travel. ``options``: the keyword arguments of
    :class:`~truckgym.envs.roads.sampled.ImportOptions` (``road_class="B"``,
    ``surface="dry_asphalt"``, ``zones=()``, ``design_speed=None``, ``cross_section=None``,
    ``name=None``).
    """
    opt = ImportOptions(**options)
    root = load(path)
    for tag in _UNSUPPORTED_TOP:
        for el in root.findall(tag):
            warn(
                f"OpenDRIVE {describe(el)}: {tag} geometry and connections are not modelled "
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
        part = road_part(roads[rid], lane, fwd)
        if not fwd:
            part = part.reversed()
        if parts:
            px, py, ph = parts[-1].end
            gap = math.hypot(part.start[0] - px, part.start[1] - py)
            dh = (part.start[2] - ph + math.pi) % (2 * math.pi) - math.pi
            if gap > JOINT_TOL or abs(dh) > HEADING_TOL:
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
    xs = lane_cross_section(opt.cross_section, width, offset, parts[0].shoulder)
    header = root.find("header")
    geo = header.find("geoReference") if header is not None else None
    x0, y0, h0 = parts[0].start
    placement = Placement(
        x0, y0, float(z[0]), h0, "" if geo is None or geo.text is None else geo.text.strip()
    )
    title = opt.name if opt.name is not None else f"{Path(path).name}: road {' -> '.join(route)}"
    cs = np.column_stack([cs[:, 0], cs[:, 1]])
    return assemble_spec(elements, (s, g), cs, xs, opt, placement=placement, name=title)


__all__ = ["opendrive_spec", "write_opendrive"]
