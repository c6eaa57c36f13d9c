"""The speed-limit profile of a road: truck speed-limit signs from a drive, checked by a drive.

``truckgym speed-profile --road FILE --vehicle PRESET --payload P --controller NAME`` reads a
road (OpenDRIVE ``.xodr``, optionally a ``--route`` of road ids, or a design-profile ``.csv``),
drives the controller along it (``CustomRoadEnv``) and derives, on a station grid, the fastest
speed each criterion allows there; the lowest, rounded *down* to the sign step, is the advised
truck limit. The stations are merged into signed segments, and the road is driven again by a
truck that obeys the signs (:class:`SignController`) with emergency stops where they are most
critical: a violated criterion lowers the signs concerned by one step, and the road is driven
again (bounded). Parameters: ``assets/eval/speed_profile.toml`` (:class:`SignParams`).

**The limit at a station** ``s`` for a candidate speed ``V`` (a grid of ``speed_resolution``):

======== =====================================================================================
brake    the reduced brake model (:mod:`truckgym.envs.vehicle.descent`: the driveline's
         long-downgrade engine braking and the endurance brake full on, the service brakes
         absorbing the rest, our drum heat balance) marched at constant ``V`` from ``s`` to the
         road's end over the actual grades, from the drum temperature the drive had at ``s``:
         the hottest drum must stay below 260 C (``criteria.toml``). The planner's safe speed
         from the remaining descent and the current drum state, on the real profile.
stop     an emergency stop from ``V`` with the drums as hot as at ``s``: JTG's reaction
         distance, the brakes' pneumatic lag, then the deceleration of the service brakes
         (cold torque times the lining fade at that temperature, at most the ABS's share of the
         adhesion) less the grade, within JTG D20's truck stopping sight distance for the
         design class of ``V`` on the grade (:func:`~truckgym.envs.emergency.sight_distance`).
curve    the lateral acceleration ``V^2 |k| - g e`` (``e`` the superelevation towards the
         inside) within JTG D20's side-friction factor of the design class of ``V``,
         ``mu = V^2 / (127 R_lim) - e_max`` from the limit radius (``jtg_d20.toml``).
stability the steady load-transfer ratio, the drive's measured |LTR| per m/s^2 of lateral
         acceleration times ``V^2 |k| - g e``, at most ``ltr_design``.
comfort  the drive's seat a_w (1 s r.m.s., averaged over ``comfort_window``) scaled by
         ``(V / v_drive)^0.5`` below the slope rule's comfort limit (2 m/s^2).
cap      none binds: the legal truck maximum and the road's design speed.
======== =====================================================================================

A criterion's limit is the largest grid speed below which every grid speed passes. The advised
speed is their minimum, floored to the sign step, within [``min_sign_speed``, cap]; its binding
criterion is the one with the lowest limit. A lower limit is signed ``(v1^2 - v2^2) / (2 a)``
ahead of where it is needed (the truck slows only after the sign); segments shorter than
``min_segment_length`` take the lower of their neighbours' values or grow into them (no station
ever gets a faster sign than its own limit). Before any verification, the drum temperatures of
a truck at the signed speeds (the reduced model) replace the drive's where hotter, and the
limits are derived again until the signs no longer change.

**Which drive.** The default is the reference PPO policy (``ppo``), if it loads and completes
the road; the model-based planner (``model``: :class:`~truckgym.agents.baselines.ModelRule`,
our brake model's safe descent speed) drives too, as a cross-check: its advised speed per
segment is in the segment table. If the policy cannot drive the road, the planner's drive is
used and the report says why. The drive matters through the drum temperature it leaves (where
the trucks arrive with hot brakes), its seat vibration and its load transfer in the curves.

Outputs in ``--out``: ``speed_profile.csv`` (per station), ``speed_signs.csv`` (per segment),
``speed_profile.png``, ``speed_profile.geojson`` (when the file has a geo-reference that can be
mapped to WGS 84) and ``report.md``.
"""

# The package's modules, in the order the command uses them:
#   params   the criteria, the CSV columns and SignParams
#   road     the road file read and sampled on the station grid
#   drives   the env drives (DriveTask, SignController), their traces on the grid
#   model    the reduced vehicle models: drum heat, stop distance, lateral acceleration, LTR
#   limits   every criterion's limit per station, the advised speed, the settled signs
#   signs    sign rounding, leading, segment merging, the sign at a station
#   verify   the sign-obeying verification drives with emergency stops; lowering the signs
#   report   the tables, the figure and report.md;  geo  the GeoJSON
#   command  the options and run()

from truckgym.eval.speed_profile.command import add_arguments, run
from truckgym.eval.speed_profile.drives import (
    ALIASES,
    DriveTask,
    SignController,
    drive,
    make_drive_controller,
    on_grid,
)
from truckgym.eval.speed_profile.geo import geo_transform, write_geojson
from truckgym.eval.speed_profile.limits import brake_limit, station_limits, stop_limit
from truckgym.eval.speed_profile.model import Model, lateral, ltr_gain, stop_distance
from truckgym.eval.speed_profile.params import (
    ASSET,
    BINDING,
    CRITERIA,
    SEGMENT_COLUMNS,
    STATION_COLUMNS,
    SignParams,
)
from truckgym.eval.speed_profile.report import plot, segment_rows, write_report
from truckgym.eval.speed_profile.road import load_road, road_profile
from truckgym.eval.speed_profile.signs import (
    Segment,
    advise,
    allowed_speed,
    binding_criterion,
    lead_signs,
    merge_segments,
    min_segments,
    per_station,
    sign_floor,
    signs_at,
)
from truckgym.eval.speed_profile.verify import lower, stop_stations, violations

__all__ = [
    "ALIASES",
    "ASSET",
    "BINDING",
    "CRITERIA",
    "SEGMENT_COLUMNS",
    "STATION_COLUMNS",
    "DriveTask",
    "Model",
    "Segment",
    "SignController",
    "SignParams",
    "add_arguments",
    "advise",
    "allowed_speed",
    "binding_criterion",
    "brake_limit",
    "drive",
    "geo_transform",
    "lateral",
    "lead_signs",
    "load_road",
    "lower",
    "ltr_gain",
    "make_drive_controller",
    "merge_segments",
    "min_segments",
    "on_grid",
    "per_station",
    "plot",
    "road_profile",
    "run",
    "segment_rows",
    "sign_floor",
    "signs_at",
    "station_limits",
    "stop_distance",
    "stop_limit",
    "stop_stations",
    "violations",
    "write_geojson",
    "write_report",
]
