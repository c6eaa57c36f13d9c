"""Design-profile tables (CSV) as roads: ``Road.from_profile_csv`` / :func:`profile_csv_spec`.

Columns (a header row names them; ``#`` lines are comments; order free):

- ``station`` [m]: increasing from the first row (the road starts there, station 0); a station
  may repeat once where the curvature or superelevation jumps (the two rows hold the values
  before and after; their elevations must agree);
- ``elevation`` [m]: the design elevation of the centreline;
- ``curvature`` [1/m]: horizontal curvature, positive for left turns, linear between rows (so a
  row at each tangent/spiral/arc point gives the clothoids exactly);
- ``superelevation`` [-]: the cross slope dz/dd, positive when the road falls to the right
  (left edge higher; the 2 % normal crossfall is +0.02), linear between rows;
- ``lane_width`` [m], optional: the travel lane's width (one value is kept: the mean, with a
  warning if it varies by more than 5 cm).

The grade at each row is the median of the slopes at that row of the parabolas through three
consecutive rows (left-sided, centred, right-sided), linear in between, so the profile is C1
and exact for tangents and parabolic vertical curves that begin and end on rows (each piece at
least two rows long); the largest miss at a row is warned about above 5 mm. The travel lane is
the one of ``cross_section`` (the package's default section: the right lane of two).
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np

from truckgym.envs.roads.alignment import Element, VerticalAlignment
from truckgym.envs.roads.sampled import (
    ImportOptions,
    assemble_spec,
    check_curvature,
    constant_value,
    parse_number,
    vertical_from_grade_nodes,
    warn,
)
from truckgym.envs.roads.spec import CrossSection, RoadSpec

COLUMNS = ("station", "elevation", "curvature", "superelevation")
OPTIONAL = ("lane_width",)
_MISS_TOL = 0.005  # [m] elevation miss at a row before a warning


def read_profile_csv(path) -> dict[str, np.ndarray]:
    """The table's columns as arrays; ``ValueError`` naming the file, row and column."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"profile CSV {str(path)!r} does not exist")
    with path.open(newline="") as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.reader(lines))
    if not rows:
        raise ValueError(f"profile CSV {str(path)!r} is empty")
    head = [h.strip() for h in rows[0]]
    missing = [c for c in COLUMNS if c not in head]
    if missing:
        raise ValueError(
            f"profile CSV {str(path)!r}: columns {missing} are missing (needs "
            f"{', '.join(COLUMNS)}, optional {', '.join(OPTIONAL)}; got {head})"
        )
    unknown = [c for c in head if c not in COLUMNS + OPTIONAL]
    if unknown:
        raise ValueError(
            f"profile CSV {str(path)!r}: unknown columns {unknown} (allowed: "
            f"{', '.join(COLUMNS + OPTIONAL)})"
        )
    if len(rows) < 3:
        raise ValueError(f"profile CSV {str(path)!r}: needs at least 2 data rows")
    out = {c: np.empty(len(rows) - 1) for c in head}
    for r, row in enumerate(rows[1:], start=2):
        if len(row) != len(head):
            raise ValueError(
                f"profile CSV {str(path)!r} row {r}: {len(row)} fields, the header has {len(head)}"
            )
        for c, v in zip(head, row, strict=True):
            out[c][r - 2] = parse_number(v, f"profile CSV {str(path)!r} row {r} column {c}:")
    return out


def _grades(s: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Three-point derivatives dz/ds at the rows (one-sided second order at the ends)."""
    n = len(s)
    if n == 2:
        return np.full(2, (z[1] - z[0]) / (s[1] - s[0]))

    def d3(i, j, k, at):  # derivative at s[at] of the parabola through rows i, j, k
        x = s[[i, j, k]] - s[at]
        f = z[[i, j, k]]
        a = np.vander(x, 3)  # [x^2, x, 1]
        return np.linalg.solve(a, f)[1]

    g = np.empty(n)
    for i in range(n):
        # the left-sided, centred and right-sided parabolas through three rows; their median is
        # exact wherever two of them lie on one parabola (rows at tangent/curve points)
        est = [d3(j, j + 1, j + 2, i) for j in (i - 2, i - 1, i) if j >= 0 and j + 2 < n]
        g[i] = float(np.median(est)) if len(est) != 2 else est[0 if i < n // 2 else 1]
    return g


def profile_csv_spec(path, **options) -> RoadSpec:
    """The :class:`RoadSpec` of a design-profile table (module docstring). ``options``: the
    keyword arguments of :class:`~truckgym.envs.roads.sampled.ImportOptions`, as for
    :func:`~truckgym.envs.roads.opendrive.opendrive_spec`."""
    opt = ImportOptions(**options)
    t = read_profile_csv(path)
    where = f"profile CSV {str(path)!r}"
    st = t["station"]
    ds = np.diff(st)
    bad = np.flatnonzero(ds < 0.0)
    if bad.size:
        raise ValueError(
            f"{where} row {bad[0] + 3} column station: must not decrease "
            f"({st[bad[0] + 1]!r} after {st[bad[0]]!r})"
        )
    dup = np.flatnonzero(ds == 0.0)
    if np.any(np.diff(dup) == 1):
        raise ValueError(
            f"{where} row {dup[np.diff(dup) == 1][0] + 3} column station: a "
            "station may repeat only once"
        )
    for i in dup:
        if t["elevation"][i] != t["elevation"][i + 1]:
            raise ValueError(
                f"{where} row {i + 3} column elevation: rows at the same station "
                f"{st[i]!r} must have the same elevation"
            )
    s = st - st[0]
    for i, k in enumerate(t["curvature"]):
        check_curvature(float(k), f"{where} row {i + 2} column curvature")
    # ---- plan view: one clothoid per interval
    keep = np.flatnonzero(ds > 0.0)
    k = t["curvature"]
    elements = [Element(float(ds[i]), float(k[i]), float(k[i + 1])) for i in keep]
    # ---- grades through the distinct rows
    u = np.concatenate(([0], keep + 1))  # the last row of each station
    su, zu = s[u], t["elevation"][u] - t["elevation"][0]
    g = _grades(su, zu)
    sections, lv = vertical_from_grade_nodes(su, g)
    va = VerticalAlignment(sections, lv)
    miss = np.abs(va.elevation(su) - zu)
    if miss.max() > _MISS_TOL:
        j = int(np.argmax(miss))
        warn(
            f"{where}: the C1 profile misses the elevation at station {st[u[j]]:g} m by "
            f"{miss[j]:.4f} m (add rows where vertical curves begin and end)"
        )
    # ---- cross slope: a repeated station is a jump, spread over 1 m
    e = t["superelevation"]
    jumps = set(dup.tolist())
    pts, i, n = [], 0, len(s)
    while i < n:
        if i not in jumps:
            pts.append((s[i], e[i]))
            i += 1
            continue
        if i == 0 or i + 2 >= n:  # a jump at an end: keep the inner value
            pts.append((s[i], e[i + 1] if i == 0 else e[i]))
            i += 2
            continue
        if abs(e[i + 1] - e[i]) > 1e-3:
            warn(
                f"{where} row {i + 3}: the superelevation jumps by {e[i + 1] - e[i]:.4f} at "
                f"station {st[i]:g} m; spread over 1 m"
            )
        r = min(0.5, 0.45 * (s[i] - s[i - 1]), 0.45 * (s[i + 2] - s[i + 1]))
        pts.append((s[i] - r, e[i - 1] + (e[i] - e[i - 1]) * (1.0 - r / (s[i] - s[i - 1]))))
        pts.append((s[i] + r, e[i + 1] + (e[i + 2] - e[i + 1]) * r / (s[i + 2] - s[i + 1])))
        i += 2
    pts = np.array(pts)
    base = CrossSection.default() if opt.cross_section is None else opt.cross_section
    if "lane_width" in t:
        width = constant_value("lane width", t["lane_width"], where, 0.05)
        base = replace(base, lane_width=width)
    title = opt.name if opt.name is not None else f"{Path(path).name}"
    return assemble_spec(elements, (su, g), pts, base, opt, placement=None, name=title)


__all__ = ["COLUMNS", "OPTIONAL", "profile_csv_spec", "read_profile_csv"]
