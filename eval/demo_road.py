"""The demonstration road of the speed-limit profile: ``assets/roads/demo_long_downgrade.xodr``.

**Synthetic** (no published alignment of a named Chinese long downgrade could be found and
checked, docs/roads.md): a mountain-highway long downgrade laid out by our own generators
within JTG D20 for a 60 km/h design speed, then written with :meth:`Road.to_opendrive`:

- 300 m level approach, then :func:`~truckgym.envs.roads.jtg_downgrade_sections` with a 5.0 %
  average over a 300 m drop (6.0 km: steep sections up to the 6 % JTG maximum, relief
  sections of at most 3 % between them, seed 7), then 300 m level run-out;
- plan view: tangents and seven clothoid-arc-clothoid curves of radius 150-600 m (the JTG limit
  radius at 60 km/h is 125 m, the general 200 m), spirals 60-80 m (JTG minimum 50 m), the design
  rules' superelevation;
- geo-referenced, only so that the GeoJSON can be shown, to an arbitrary point in CGCS2000
  3-degree Gauss-Krueger coordinates (central meridian 102 E, ``+proj=tmerc``): it follows no
  real road there.

``python -m truckgym.eval.demo_road [PATH]`` writes it again (the default is the asset's path).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

#: central meridian 102 E, false easting 500 km: CGCS2000 3-degree Gauss-Krueger (CGCS2000 and
#: WGS 84 differ by a few cm)
GEO_REFERENCE = "+proj=tmerc +lat_0=0 +lon_0=102 +k=1 +x_0=500000 +y_0=0 +ellps=GRS80 +units=m"
ASSET_PATH = "roads/demo_long_downgrade.xodr"
LEAD_IN = 300.0  # [m] level
RUN_OUT = 300.0  # [m] level
AVERAGE_GRADE = 0.05  # [-]
HEIGHT_DIFFERENCE = 300.0  # [m]
DESIGN_SPEED = 60.0  # [km/h]
LAYOUT_SEED = 7
#: (tangent before [m], radius [m], deflection [deg], spiral [m], turn); the rest is tangent
CURVES = (
    (250.0, 600.0, 30.0, 70.0, "left"),
    (300.0, 300.0, 55.0, 70.0, "right"),
    (250.0, 400.0, 40.0, 70.0, "left"),
    (350.0, 200.0, 60.0, 60.0, "right"),
    (300.0, 350.0, 45.0, 70.0, "left"),
    (250.0, 150.0, 70.0, 60.0, "right"),
    (300.0, 250.0, 50.0, 80.0, "left"),
)


def demo_road_spec():
    """The :class:`RoadSpec` of the demonstration road (module notes)."""
    from truckgym.envs.roads import (
        GradeSection,
        Placement,
        RoadSpec,
        RoughnessSpec,
        curve,
        jtg_downgrade_sections,
        tangent,
    )

    sections = jtg_downgrade_sections(
        AVERAGE_GRADE, HEIGHT_DIFFERENCE, DESIGN_SPEED, np.random.default_rng(LAYOUT_SEED)
    )
    vertical = (
        GradeSection(LEAD_IN, 0.0),
        *(GradeSection(length, -g) for g, length in sections),
        GradeSection(RUN_OUT, 0.0),
    )
    total = sum(v.length for v in vertical)
    elements = []
    for before, radius, deflection, spiral, turn in CURVES:
        elements.append(tangent(before))
        elements += list(curve(radius, deflection, spiral, turn))
    used = sum(e.length for e in elements)
    if used >= total - 50.0:
        raise ValueError(f"the curves ({used:.0f} m) do not fit the road ({total:.0f} m)")
    elements.append(tangent(total - used))
    return RoadSpec(
        horizontal=tuple(elements),
        vertical=vertical,
        design_speed=DESIGN_SPEED,
        roughness=RoughnessSpec.default(road_class="B"),
        name=(
            f"synthetic long downgrade: {100 * AVERAGE_GRADE:g} % average over "
            f"{HEIGHT_DIFFERENCE:g} m drop, design speed {DESIGN_SPEED:g} km/h"
        ),
        placement=Placement(
            x=512345.0,
            y=3045678.0,
            z=1450.0,
            heading=np.radians(-30.0),
            geo_reference=GEO_REFERENCE,
        ),
    )


def write_demo_road(path) -> Path:
    """Write the demonstration road as OpenDRIVE to ``path``."""
    from truckgym.envs.roads import Road

    road = Road(demo_road_spec(), np.zeros((2, 2)))
    road.to_opendrive(path)
    return Path(path)


if __name__ == "__main__":  # pragma: no cover
    from truckgym.assets import asset

    target = (
        sys.argv[1] if len(sys.argv) > 1 else str(Path(str(asset("roads"))) / Path(ASSET_PATH).name)
    )
    print(write_demo_road(target))
