"""ASAM OpenDRIVE 1.6 export of a road (written with lxml): :func:`write_opendrive`.

One road: its elements as line/arc/spiral, one elevation record per vertical-alignment segment
(quadratic), one superelevation record per cross-slope segment (the cubic Hermite of ``atan``
of the linear cross slope), and the cross-section as lanes: the carriageway's driving lanes on
the right of a ``laneOffset`` line at the carriageway's left edge, a shoulder and a verge (type
``border``) each side. The header's extent and the poses are in the road's placement
(``RoadSpec.placement``), so an imported road goes back to its file's frame.
"""

from __future__ import annotations

import datetime
import math
from pathlib import Path

import numpy as np
from lxml import etree

from truckgym.envs.roads.spec import Placement


def _f(v: float) -> str:
    """A float attribute, exactly (repr)."""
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


__all__ = ["write_opendrive"]
