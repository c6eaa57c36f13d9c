"""The signs on a map: the road file's geo-reference to WGS 84 (pyproj, else an inverse
transverse Mercator of our own) and the GeoJSON of the signed segments."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

_ELLIPSOIDS = {
    "WGS84": (6378137.0, 1 / 298.257223563),
    "GRS80": (6378137.0, 1 / 298.257222101),
    "CGCS2000": (6378137.0, 1 / 298.257222101),
}


def _proj_terms(text: str) -> dict:
    terms = {}
    for tok in re.findall(r"\+(\w+)(?:=(\S+))?", text):
        terms[tok[0]] = tok[1] if tok[1] else True
    return terms


def geo_transform(geo_reference: str):
    """A function ``(x, y) -> (lon, lat)`` [deg] from the file's projected coordinates to
    WGS 84, or ``(None, reason)``: pyproj if installed (any CRS), else PROJ strings of
    ``+proj=utm`` / ``+proj=tmerc`` / ``+proj=longlat`` on WGS 84, GRS 80 or CGCS2000 (an inverse
    transverse Mercator; CGCS2000 is taken as WGS 84, within a few cm)."""
    text = (geo_reference or "").strip()
    if not text:
        return None, "the road file has no geo-reference (OpenDRIVE <geoReference>)"
    try:
        import pyproj

        t = pyproj.Transformer.from_crs(
            pyproj.CRS.from_user_input(text), "EPSG:4326", always_xy=True
        )
        return (lambda x, y: t.transform(x, y)), ""
    except ImportError:
        pass
    except Exception as exc:  # pyproj could not read it
        return None, f"the geo-reference {text!r} is not a CRS pyproj reads ({exc})"
    t = _proj_terms(text)
    proj = t.get("proj")
    ell = str(t.get("ellps", t.get("datum", "WGS84"))).upper()
    if ell not in _ELLIPSOIDS:
        return None, (
            f"the geo-reference's ellipsoid {ell!r} is not one of "
            f"{tuple(_ELLIPSOIDS)} (install pyproj for any CRS)"
        )
    a, f = _ELLIPSOIDS[ell]
    if proj in ("longlat", "latlong", "lonlat"):
        return (lambda x, y: (np.asarray(x), np.asarray(y))), ""
    if proj == "utm":
        try:
            zone = int(t["zone"])
        except (KeyError, ValueError):
            return None, f"the geo-reference {text!r} names no UTM zone"
        lon0, k0, x0, y0 = 6.0 * zone - 183.0, 0.9996, 500000.0, 10000000.0 if "south" in t else 0.0
        lat0 = 0.0
    elif proj == "tmerc":
        lon0, lat0 = float(t.get("lon_0", 0.0)), float(t.get("lat_0", 0.0))
        k0 = float(t.get("k_0", t.get("k", 1.0)))
        x0, y0 = float(t.get("x_0", 0.0)), float(t.get("y_0", 0.0))
    else:
        return None, (
            f"the geo-reference's projection {proj!r} is not utm, tmerc or longlat "
            "(install pyproj for any CRS)"
        )
    return (
        lambda x, y: _inverse_tmerc(
            np.asarray(x, float), np.asarray(y, float), a, f, lon0, lat0, k0, x0, y0
        )
    ), ""


def _meridian(phi, a, e2):
    """[m] the meridian arc from the equator to latitude ``phi`` [rad] (Snyder 3-21)."""
    e4, e6 = e2 * e2, e2 * e2 * e2
    return a * (
        (1 - e2 / 4 - 3 * e4 / 64 - 5 * e6 / 256) * phi
        - (3 * e2 / 8 + 3 * e4 / 32 + 45 * e6 / 1024) * np.sin(2 * phi)
        + (15 * e4 / 256 + 45 * e6 / 1024) * np.sin(4 * phi)
        - (35 * e6 / 3072) * np.sin(6 * phi)
    )


def _inverse_tmerc(x, y, a, f, lon0, lat0, k0, x0, y0):
    """Inverse transverse Mercator (Snyder, Map Projections - A Working Manual, USGS PP 1395,
    eqs. 8-18 to 8-25): projected (x, y) [m] to (lon, lat) [deg]; mm-level within a zone."""
    e2 = f * (2 - f)
    ep2 = e2 / (1 - e2)
    m = _meridian(math.radians(lat0), a, e2) + (y - y0) / k0
    mu = m / (a * (1 - e2 / 4 - 3 * e2 * e2 / 64 - 5 * e2**3 / 256))
    e1 = (1 - math.sqrt(1 - e2)) / (1 + math.sqrt(1 - e2))
    phi1 = (
        mu
        + (3 * e1 / 2 - 27 * e1**3 / 32) * np.sin(2 * mu)
        + (21 * e1**2 / 16 - 55 * e1**4 / 32) * np.sin(4 * mu)
        + (151 * e1**3 / 96) * np.sin(6 * mu)
        + (1097 * e1**4 / 512) * np.sin(8 * mu)
    )
    c1 = ep2 * np.cos(phi1) ** 2
    t1 = np.tan(phi1) ** 2
    n1 = a / np.sqrt(1 - e2 * np.sin(phi1) ** 2)
    r1 = a * (1 - e2) / (1 - e2 * np.sin(phi1) ** 2) ** 1.5
    d = (x - x0) / (n1 * k0)
    lat = phi1 - (n1 * np.tan(phi1) / r1) * (
        d**2 / 2
        - (5 + 3 * t1 + 10 * c1 - 4 * c1**2 - 9 * ep2) * d**4 / 24
        + (61 + 90 * t1 + 298 * c1 + 45 * t1**2 - 252 * ep2 - 3 * c1**2) * d**6 / 720
    )
    lon = (
        d
        - (1 + 2 * t1 + c1) * d**3 / 6
        + (5 - 2 * c1 + 28 * t1 - 3 * c1**2 + 8 * ep2 + 24 * t1**2) * d**5 / 120
    ) / np.cos(phi1)
    return lon0 + np.degrees(lon), np.degrees(lat)


def write_geojson(path: Path, prof: dict, segments, placement) -> tuple[Path | None, str]:
    """A GeoJSON FeatureCollection (RFC 7946, WGS 84 lon/lat): one LineString per signed
    segment with ``speed_limit_kmh`` and ``binding`` as properties, and a Point per sign.
    ``(None, reason)`` when the road has no usable geo-reference."""
    if placement is None:
        return None, "the road has no placement in a source file (no geo-reference)"
    fn, why = geo_transform(placement.geo_reference)
    if fn is None:
        return None, why
    wx, wy, _ = placement.to_world(prof["x"], prof["y"])
    lon, lat = fn(np.asarray(wx), np.asarray(wy))
    lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
    if not (np.all(np.isfinite(lon)) and np.all(np.abs(lat) <= 90.0)):
        return None, "the geo-reference maps the road outside WGS 84's range"
    s = prof["station"]
    feats = []
    for i, g in enumerate(segments):
        keep = (s >= g.start - 1e-9) & (s <= g.end + 1e-9)
        coords = [
            [round(float(a), 8), round(float(b), 8)]
            for a, b in zip(lon[keep], lat[keep], strict=True)
        ]
        if len(coords) < 2:
            k = int(np.searchsorted(s, g.start))
            coords = [
                [float(lon[max(k - 1, 0)]), float(lat[max(k - 1, 0)])],
                [float(lon[min(k, len(s) - 1)]), float(lat[min(k, len(s) - 1)])],
            ]
        props = {
            "segment": i + 1,
            "speed_limit_kmh": g.sign,
            "binding": g.binding,
            "start_station_m": round(g.start, 2),
            "end_station_m": round(g.end, 2),
        }
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": "LineString", "coordinates": coords},
                "properties": props,
            }
        )
        feats.append(
            {
                "type": "Feature",
                "geometry": {"type": "Point", "coordinates": coords[0]},
                "properties": {"sign": f"truck speed limit {g.sign:.0f} km/h", **props},
            }
        )
    doc = {"type": "FeatureCollection", "features": feats}
    path.write_text(json.dumps(doc, indent=1))
    return path, ""
