"""The road: read from an OpenDRIVE (``.xodr``) or design-profile (``.csv``) file, and sampled
on the station grid the limits are derived on."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def load_road(
    road,
    *,
    route=None,
    road_id=None,
    lane=None,
    roughness_class="B",
    adhesion="dry_asphalt",
    design_speed=None,
):
    """The :class:`RoadSpec` of ``road``: an OpenDRIVE file (``.xodr``; ``route`` a list of
    road ids or a comma-separated string, or ``road_id``) or a design-profile table
    (``.csv``). ``ValueError`` naming the argument."""
    from truckgym.envs.roads import opendrive_spec, profile_csv_spec

    if not isinstance(road, (str, Path)) or not str(road).strip():
        raise ValueError(f"road must be the path of an .xodr or .csv file, got {road!r}")
    path = Path(road)
    if not path.is_file():
        raise ValueError(f"road file {str(path)!r} does not exist")
    if isinstance(route, str):
        route = [r.strip() for r in route.split(",") if r.strip()]
    suffix = path.suffix.lower()
    kw = {"road_class": roughness_class, "surface": adhesion, "design_speed": design_speed}
    if suffix == ".xodr":
        if route is not None and road_id is not None:
            raise ValueError("give route or road_id, not both")
        return opendrive_spec(path, road_id=road_id, lane=lane, route=route or None, **kw)
    if suffix == ".csv":
        for name, value in (("route", route), ("road_id", road_id), ("lane", lane)):
            if value:
                raise ValueError(
                    f"{name} only goes with an OpenDRIVE road (.xodr), got "
                    f"{name}={value!r} for {str(path)!r}"
                )
        return profile_csv_spec(path, **kw)
    raise ValueError(
        f"road must be an OpenDRIVE (.xodr) or design-profile (.csv) file, got {str(path)!r}"
    )


def road_profile(spec, step: float) -> dict:
    """The road along a station grid of ``step`` [m]: station, local x, y, elevation, grade,
    curvature, cross slope, heading."""
    from truckgym.envs.roads import Road

    road = Road(spec, np.zeros((2, 2)))  # geometry only: the roughness is not needed here
    n = max(2, math.ceil(spec.length / step) + 1)
    s = np.linspace(0.0, spec.length, n)
    x, y, _ = road.centreline(s)
    return {
        "station": s,
        "x": np.asarray(x),
        "y": np.asarray(y),
        "z": np.asarray(road.elevation(s)),
        "grade": np.asarray(road.grade(s)),
        "curvature": np.asarray(road.curvature(s)),
        "cross_slope": np.asarray(road.cross_slope(s)),
        "heading": np.asarray(road.heading(s)),
    }
