"""The observation vector of the truckgym environments: layout, units, bounds and road tables.

Every feature is in SI or stated units (the table of :func:`features_of`, also in
``docs/envs.md``). Two sets (:data:`OBSERVATIONS`): ``"standard"`` (36 features) and
``"descent"``, which appends the vehicle's features (gross mass, endurance-brake capacity,
power-to-weight), the remaining descent (:mod:`~truckgym.envs.descent_ahead`) and the brake
fade; the size of each is the same for every vehicle. Nothing is clipped. Each feature is either

* **bounded by construction** (grades, curvatures, adhesion, LTR, gear, the applied pedals):
  the value cannot leave ``[low, high]``; if it ever did, the physics has left its valid range
  and the episode ends with ``"numerical"`` (:meth:`Observation.build` returns ``None``); or
* **soft-limited**: the identity on ``[linear_low, linear_high]`` (the whole range of normal
  driving) and beyond it the monotone, continuous, once-differentiable map
  ``y = a + (b - a) tanh((x - a) / (b - a))`` from the linear end ``a`` towards the bound ``b``
  (same below), so no finite value can leave the Box.

The road ahead comes from :class:`RoadTables`: grade, curvature and the adhesion of the travel
lane tabulated every :data:`TABLE_STEP` metres when the road is built, so a preview costs three
``np.interp`` calls instead of the validated road queries (20-40 us each), and the running
integral of the squared profile slope, so the roughness ahead is two lookups.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from gymnasium import spaces

from truckgym.envs.roads.alignment import MAX_GRADE
from truckgym.envs.roads.spec import MAX_LENGTH
from truckgym.envs.roads.surface import THETA_MAX
from truckgym.envs.scenario import BRAKE_TEMPERATURE_MIN

#: [m] preview stations ahead of the front axle. They define the layout of the observation, so
#: they are code (a change is a new env version), not data.
PREVIEW_DISTANCES = (25.0, 50.0, 100.0, 200.0, 400.0)
#: [m] station step of the road tables
TABLE_STEP = 1.0
#: [m] window ahead of the front axle over which the road's roughness is observed
ROUGHNESS_WINDOW = 100.0
#: [1/m] bound of |curvature|: RoadSpec refuses radii below JTG's smallest limit value (15 m
#: at 20 km/h, assets/roads/jtg_d20.toml); RoadTables checks every road against it.
CURVATURE_BOUND = 0.1
#: the axle groups whose hottest drum is observed, in the order of ``VehicleConfig.wheel_groups``
BRAKE_GROUPS = ("front", "middle", "rear")
#: the env's ``observation`` values: the standard features, or those followed by the ones a
#: long-descent driver or an ADAS preview knows (:func:`_descent_features`). A later set only
#: appends features, so a feature's index is the same in every set.
OBSERVATIONS = ("standard", "descent")


def preview_names(stem: str, *, here: bool = True) -> tuple[str, ...]:
    """Feature names of a road preview: ``stem`` at the front axle (if ``here``), then
    ``stem_<d>m`` for each of :data:`PREVIEW_DISTANCES`."""
    return ((stem,) if here else ()) + tuple(f"{stem}_{d:g}m" for d in PREVIEW_DISTANCES)


def brake_names() -> tuple[str, ...]:
    """Feature names of the hottest drum per axle group (:data:`BRAKE_GROUPS`)."""
    return tuple(f"brake_temperature_{g}" for g in BRAKE_GROUPS)


@dataclass(frozen=True)
class Feature:
    """One entry of the observation vector; ``linear_*`` equal to the bound means hard."""

    name: str
    unit: str
    low: float
    high: float
    linear_low: float
    linear_high: float
    doc: str

    @property
    def soft(self) -> bool:
        return self.linear_low > self.low or self.linear_high < self.high


def _hard(name, unit, low, high, doc):
    return Feature(name, unit, low, high, low, high, doc)


def _features(n_gears: int) -> tuple[Feature, ...]:
    ahead = [f"{d:g}" for d in PREVIEW_DISTANCES]
    grade, curvature = preview_names("grade"), preview_names("curvature")
    adhesion = preview_names("adhesion", here=False)
    # fmt: off
    return (
        Feature("speed", "m/s", -10.0, 60.0, -5.0, 40.0, "forward speed of the chassis CG"),
        Feature("accel_long", "m/s^2", -20.0, 20.0, -10.0, 10.0,
                "mean forward acceleration over the control step (speed change / step)"),
        Feature("accel_lat", "m/s^2", -20.0, 20.0, -10.0, 10.0,
                "mean lateral acceleration of the chassis CG over the step, + left"),
        _hard(grade[0], "-", -MAX_GRADE, MAX_GRADE, "road grade dz/ds at the front axle"),
        *(_hard(n, "-", -MAX_GRADE, MAX_GRADE, f"grade {d} m ahead")
          for n, d in zip(grade[1:], ahead, strict=True)),
        _hard(curvature[0], "1/m", -CURVATURE_BOUND, CURVATURE_BOUND,
              "centreline curvature at the front axle, + left"),
        *(_hard(n, "1/m", -CURVATURE_BOUND, CURVATURE_BOUND, f"curvature {d} m ahead")
          for n, d in zip(curvature[1:], ahead, strict=True)),
        _hard("adhesion", "-", 0.0, THETA_MAX, "mean theta under the tires (road condition)"),
        *(_hard(n, "-", 0.0, THETA_MAX,
                f"theta of the travel-lane centre {d} m ahead (road-condition report)")
          for n, d in zip(adhesion, ahead, strict=True)),
        *(Feature(n, "C", BRAKE_TEMPERATURE_MIN, 1000.0, BRAKE_TEMPERATURE_MIN, 700.0,
                  f"hottest drum of the {a} axle group")
          for n, a in zip(brake_names(), BRAKE_GROUPS, strict=True)),
        Feature("retarder_power", "kW", 0.0, 600.0, 0.0, 500.0,
                "power the endurance brake absorbs"),
        _hard("gear", "-", 1.0, float(n_gears), "engaged (or, while shifting, target) gear"),
        Feature("engine_speed", "rpm", 0.0, 4000.0, 0.0, 3000.0, "engine speed"),
        _hard("ltr", "-", -1.0, 1.0, "whole-vehicle load transfer ratio at the end of the step"),
        _hard("ltr_axle_max", "-", 0.0, 1.0, "largest abs(LTR) of any axle during the step"),
        Feature("lateral_offset", "m", -5.0, 5.0, -3.0, 3.0,
                "tandem reference from the travel-lane centre, + left"),
        Feature("comfort_a_v", "m/s^2", 0.0, 6.0, 0.0, 4.0,
                "ISO 2631-1 seat total value a_v of the episode so far"),
        Feature("comfort_a_w_1s", "m/s^2", 0.0, 6.0, 0.0, 4.0,
                "running 1 s r.m.s. of the weighted seat acceleration (total value)"),
        Feature("distance_to_go", "m", -100.0, MAX_LENGTH + 100.0, 0.0, MAX_LENGTH,
                "front axle to the end of the road"),
        _hard("pedal", "-", -1.0, 1.0, "applied throttle minus service brake"),
        _hard("retarder", "-", 0.0, 1.0, "applied retarder level"),
        Feature("roughness_100m", "mm/m", 0.0, 2000.0, 0.0, 1000.0,
                "r.m.s. slope of the travel lane's two wheel-track profiles over the next "
                "100 m (ISO 8608 roughness preview: about 4, 8, 16 mm/m on classes A, B, C)"),
    )
    # fmt: on


def _descent_features() -> tuple[Feature, ...]:
    """The features the ``"descent"`` observation appends: the vehicle's (constant over an
    episode), the remaining descent (:class:`~truckgym.envs.descent_ahead.DescentAhead`) and the
    brakes' fade."""
    # fmt: off
    return (
        Feature("gross_mass", "t", 0.0, 100.0, 0.0, 80.0,
                "gross vehicle mass of the episode (curb + payload)"),
        Feature("endurance_brake_capacity", "kW", 0.0, 600.0, 0.0, 500.0,
                "largest power of the endurance brake alone (0 without one)"),
        Feature("power_to_weight", "kW/t", 0.0, 50.0, 0.0, 30.0,
                "rated engine power over the gross mass"),
        Feature("descent_distance", "m", 0.0, MAX_LENGTH + 100.0, 0.0, MAX_LENGTH,
                "front axle to the start of the current or next downhill stretch (0 on it)"),
        _hard("descent_grade", "-", -MAX_GRADE, 0.0,
              "mean design grade of what remains of that stretch (< 0; 0 without one)"),
        Feature("descent_length", "m", 0.0, MAX_LENGTH + 100.0, 0.0, MAX_LENGTH,
                "length of what remains of that stretch (0 without one)"),
        _hard("brake_fade", "-", 0.0, 1.0,
              "smallest brake fade factor of the drums (lining friction / cold friction)"),
    )
    # fmt: on


def features_of(observation: str, n_gears: int) -> tuple[Feature, ...]:
    """The features of the ``observation`` set (one of :data:`OBSERVATIONS`) for a gearbox of
    ``n_gears`` gears; ``ValueError`` naming ``observation`` otherwise."""
    if observation not in OBSERVATIONS:
        raise ValueError(f"observation must be one of {OBSERVATIONS}, got {observation!r}")
    base = _features(n_gears)
    return base if observation == "standard" else base + _descent_features()


#: the features' names in the order of the observation vector (the same for every gear count)
FEATURE_NAMES = tuple(f.name for f in _features(1))
#: length of the (standard) observation vector
N_FEATURES = len(FEATURE_NAMES)
#: the names of the features the ``"descent"`` observation appends
DESCENT_FEATURE_NAMES = tuple(f.name for f in _descent_features())
#: length of the observation vector of each set
OBSERVATION_SIZES = {o: len(features_of(o, 1)) for o in OBSERVATIONS}
_ALL_NAMES = FEATURE_NAMES + DESCENT_FEATURE_NAMES


def feature_index(name: str) -> int:
    """Index of feature ``name`` in the observation vector (the same in every set of
    :data:`OBSERVATIONS`); ``ValueError`` naming an unknown one."""
    try:
        return _ALL_NAMES.index(name)
    except ValueError:
        raise ValueError(f"no observation feature {name!r}; features: {_ALL_NAMES}") from None


def feature_slice(names) -> slice:
    """The slice of the observation holding the features ``names``, which must stand in that
    order one after the other (``ValueError`` otherwise)."""
    idx = [feature_index(n) for n in names]
    if not idx or idx != list(range(idx[0], idx[0] + len(idx))):
        raise ValueError(f"features {tuple(names)} are not consecutive in the observation")
    return slice(idx[0], idx[-1] + 1)


class Observation:
    """Observation layout and the map from the raw (float64) values to the returned vector:
    the features of the set ``observation`` (:data:`OBSERVATIONS`) for ``n_gears`` gears."""

    def __init__(self, n_gears: int, observation: str = "standard"):
        self.observation = observation
        self.features = features_of(observation, n_gears)
        self.names = tuple(f.name for f in self.features)
        self.index = {n: i for i, n in enumerate(self.names)}
        f = self.features
        self.low = np.array([x.low for x in f])
        self.high = np.array([x.high for x in f])
        self._lin_lo = np.array([x.linear_low for x in f])
        self._lin_hi = np.array([x.linear_high for x in f])
        self._hard_lo = self._lin_lo == self.low
        self._hard_hi = self._lin_hi == self.high
        self._span_lo = np.where(self._hard_lo, 1.0, self._lin_lo - self.low)
        self._span_hi = np.where(self._hard_hi, 1.0, self.high - self._lin_hi)
        self.space = spaces.Box(
            self.low.astype(np.float32), self.high.astype(np.float32), dtype=np.float32
        )
        self.raw = np.zeros(len(f))  # filled by the env every step, then build()

    def build(self) -> np.ndarray | None:
        """The observation from :attr:`raw` (float32), or ``None`` if a value is NaN/inf or a
        bounded-by-construction value is outside its range (physics out of its valid range)."""
        x = self.raw
        if not np.isfinite(x).all():
            return None
        below = x < self._lin_lo
        above = x > self._lin_hi
        if (below & self._hard_lo).any() or (above & self._hard_hi).any():
            return None
        y = x.copy()
        if above.any():
            a, w = self._lin_hi[above], self._span_hi[above]
            y[above] = a + w * np.tanh((x[above] - a) / w)
        if below.any():
            a, w = self._lin_lo[below], self._span_lo[below]
            y[below] = a - w * np.tanh((a - x[below]) / w)
        return y.astype(np.float32)


class ObservationBuilder:
    """Writes a control step's features into an :class:`Observation`, each by its name in the
    feature table (the indices are looked up once, here; none is written by hand).

    :meth:`start` sets an episode's road (its :class:`RoadTables` and length [m]) and the
    vehicle's axle groups (``VehicleConfig.wheel_groups``, one per :data:`BRAKE_GROUPS`);
    :meth:`build` maps a :class:`~truckgym.envs.step.StepSummary` and the episode's seat values
    to the observation (``None``: the physics left its valid range)."""

    def __init__(self, observation: Observation):
        self.observation = observation
        ix = observation.index
        self._i = {
            n: ix[n]
            for n in (
                "speed",
                "accel_long",
                "accel_lat",
                "adhesion",
                "retarder_power",
                "gear",
                "engine_speed",
                "ltr",
                "ltr_axle_max",
                "lateral_offset",
                "comfort_a_v",
                "comfort_a_w_1s",
                "distance_to_go",
                "pedal",
                "retarder",
                "roughness_100m",
            )
        }
        self._grade = feature_slice(preview_names("grade"))
        self._curvature = feature_slice(preview_names("curvature"))
        self._adhesion_ahead = feature_slice(preview_names("adhesion", here=False))
        self._brakes = tuple(ix[n] for n in brake_names())
        self._tables = self._length = self._groups = self._descent = None
        # the "descent" set's per-step features: the remaining descent's slice and the fade
        self._ahead = self._fade = None
        if observation.observation == "descent":
            self._ahead = feature_slice(("descent_distance", "descent_grade", "descent_length"))
            self._fade = ix["brake_fade"]

    def start(
        self, tables: RoadTables, road_length: float, wheel_groups, *, vehicle=None, descent=None
    ) -> None:
        """An episode on the road of ``tables`` (``road_length`` [m]) with the vehicle's
        ``wheel_groups``; the ``"descent"`` observation also needs the episode's ``vehicle``
        (its :class:`~truckgym.envs.vehicle.config.VehicleConfig`) and the road's ``descent``
        (:class:`~truckgym.envs.descent_ahead.DescentAhead`)."""
        if len(wheel_groups) != len(self._brakes):
            raise ValueError(
                f"wheel_groups must hold {len(self._brakes)} axle groups "
                f"({BRAKE_GROUPS}), got {len(wheel_groups)}"
            )
        self._tables, self._length, self._groups = tables, road_length, tuple(wheel_groups)
        if self._ahead is None:
            return
        if vehicle is None or descent is None:
            raise ValueError("the 'descent' observation needs the episode's vehicle and descent")
        raw, ix = self.observation.raw, self.observation.index
        # constant over the episode: written once, never touched by build()
        raw[ix["gross_mass"]] = vehicle.gross_mass / 1000.0  # [kg] -> [t]
        raw[ix["endurance_brake_capacity"]] = vehicle.endurance_brake_max_power / 1000.0  # [kW]
        raw[ix["power_to_weight"]] = vehicle.power_to_weight  # [kW/t]
        self._descent = descent

    def build(self, s, a_v: float, a_w_1s: float) -> np.ndarray | None:
        """The observation after step ``s`` with the episode's seat total value ``a_v`` and its
        running 1 s value ``a_w_1s`` [m/s^2] (see :meth:`Observation.build`)."""
        raw, i, st, tables = self.observation.raw, self._i, s.state, self._tables
        raw[i["speed"]], raw[i["accel_long"]], raw[i["accel_lat"]] = (
            st.speed,
            s.accel_long,
            s.accel_lat,
        )
        tables.preview(s.station, raw, self._grade, self._curvature, self._adhesion_ahead)
        raw[i["adhesion"]] = float(st.tires.theta.mean())
        t = st.brake_temperature.tolist()
        for k, group in zip(self._brakes, self._groups, strict=True):  # hottest drum per group
            raw[k] = max(t[w] for w in group)
        raw[i["retarder_power"]] = st.retarder_power / 1000.0  # [W] -> [kW]
        raw[i["gear"]] = st.gear
        raw[i["engine_speed"]] = st.engine_speed * 30.0 / math.pi  # [rad/s] -> [rpm]
        raw[i["ltr"]], raw[i["ltr_axle_max"]] = st.ltr, s.ltr_max
        raw[i["lateral_offset"]] = s.offset
        raw[i["comfort_a_v"]], raw[i["comfort_a_w_1s"]] = a_v, a_w_1s
        raw[i["distance_to_go"]] = self._length - s.station
        raw[i["pedal"]], raw[i["retarder"]] = s.pedal, s.retarder
        raw[i["roughness_100m"]] = tables.roughness_ahead(s.station)
        if self._ahead is not None:
            raw[self._ahead] = self._descent.at(s.station)
            raw[self._fade] = float(st.brake_fade.min())
        return self.observation.build()


class RoadTables:
    """Grade, curvature and travel-lane adhesion of a road every :data:`TABLE_STEP` metres.

    Linear interpolation between the samples: exact for the grade between vertical-curve ends
    (dz/ds is piecewise linear there), the curvature of clothoids and arcs, and the adhesion away
    from zone edges (a step is spread over one sample). Stations before 0 or past the end take
    the end values, as :meth:`Road.preview` does.
    """

    def __init__(self, road, lane_offset: float):
        n = max(2, math.ceil(road.length / TABLE_STEP) + 1)
        st = np.linspace(0.0, road.length, n)
        self.stations = st
        self.grade = np.asarray(road.grade(st), dtype=float)
        self.curvature = np.asarray(road.curvature(st), dtype=float)
        self.theta = np.asarray(road.adhesion_sd(st, lane_offset), dtype=float)
        k_max = float(np.max(np.abs(self.curvature)))
        if k_max > CURVATURE_BOUND:
            raise ValueError(
                f"road curvature {k_max:.4g} 1/m exceeds the observation bound "
                f"{CURVATURE_BOUND:g} 1/m (radius {1 / CURVATURE_BOUND:g} m)"
            )
        self._step = float(st[1] - st[0])
        self._inv = 1.0 / self._step
        self._n = n
        self._g = self.grade.tolist()  # plain lists: the scalar lookup below is pure Python
        offsets = np.array([0.0, *PREVIEW_DISTANCES])
        self._offsets = offsets
        self._points = np.empty_like(offsets)
        # integral of the squared profile slope (mean of the two wheel tracks) from station 0,
        # at every profile sample: the r.m.s. slope of any window is two lookups. The slope of
        # an ISO 8608 profile (PSD ~ n^-2) is white, so its r.m.s. doubles from class to class.
        prof = np.asarray(road.profiles, dtype=float)
        dx = float(road.dx)
        sq = 0.5 * (np.diff(prof, axis=1) ** 2).sum(axis=0) / dx  # [m^2/m] per sample step
        self._slope2 = np.concatenate([[0.0], np.cumsum(sq)]).tolist()  # [m] at s = i dx
        self._inv_dx = 1.0 / dx
        self._length = float(road.length)

    def _slope2_at(self, s: float) -> float:
        c = self._slope2
        u = min(max(s * self._inv_dx, 0.0), len(c) - 1.0)
        i = min(int(u), len(c) - 2)
        return c[i] + (u - i) * (c[i + 1] - c[i])

    def roughness_ahead(self, s: float, window: float = ROUGHNESS_WINDOW) -> float:
        """R.m.s. profile slope [mm/m] over ``window`` metres from station ``s`` (the last
        ``window`` metres of the road near its end; the whole road if it is shorter)."""
        a = min(max(s, 0.0), max(self._length - window, 0.0))
        b = min(a + window, self._length)
        if b <= a:
            return 0.0
        mean = (self._slope2_at(b) - self._slope2_at(a)) / (b - a)
        return 1000.0 * math.sqrt(max(mean, 0.0))

    def grade_at(self, s: float) -> float:
        """Grade [-] at station ``s`` [m] (the cruise controller's feed-forward, per call)."""
        u = s * self._inv
        if u <= 0.0:
            return self._g[0]
        if u >= self._n - 1:
            return self._g[-1]
        i = int(u)
        f = u - i
        g = self._g
        return g[i] + f * (g[i + 1] - g[i])

    def preview(
        self, s: float, out: np.ndarray, grade: slice, curvature: slice, adhesion: slice
    ) -> None:
        """Write grade and curvature at ``s`` and ahead, and adhesion ahead, into ``out``."""
        p = np.add(self._offsets, s, out=self._points)
        st = self.stations
        out[grade] = np.interp(p, st, self.grade)
        out[curvature] = np.interp(p, st, self.curvature)
        out[adhesion] = np.interp(p[1:], st, self.theta)


__all__ = [
    "BRAKE_GROUPS",
    "CURVATURE_BOUND",
    "DESCENT_FEATURE_NAMES",
    "FEATURE_NAMES",
    "N_FEATURES",
    "OBSERVATIONS",
    "OBSERVATION_SIZES",
    "PREVIEW_DISTANCES",
    "ROUGHNESS_WINDOW",
    "TABLE_STEP",
    "Feature",
    "Observation",
    "ObservationBuilder",
    "RoadTables",
    "brake_names",
    "feature_index",
    "feature_slice",
    "features_of",
    "preview_names",
]
