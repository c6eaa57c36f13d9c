"""The evaluator's criteria: each run judged by comfort, brake heat, speed hold, the emergency
stop and stability, each with its margin, and the criterion that binds a slope limit.

A library (no Gymnasium, no PyBullet): :func:`judge` takes one run's measured values (a dict,
the slope table's run row) and returns a :class:`Verdict` per criterion; :func:`binding`
names, for one speed, the criteria whose maximum slope is the lowest. The limits are data
(``assets/eval/criteria.toml``, :class:`CriteriaLimits`); the comfort limit is the slope rule's
(:class:`truckgym.eval.tables.SlopeRule`, default the onset of "extremely uncomfortable",
2 m/s^2).

========== ============================================================ ====================
criterion  fails when                                                     margin (limit - value)
========== ============================================================ ====================
comfort    seat a_v (ISO 2631-1 total value) >= the comfort limit         [m/s^2]
brake      hottest drum >= 260 C (GSRS's 500 F, fade onset) or the        [C]
           brakes failed (the env's ``brake_failure``)
runaway    speed above the cell speed by more than 10 km/h, or the env's  [km/h]
           ``runaway``
stop       the emergency stop at the bottom overruns JTG's truck          [m]
           stopping sight distance (only with the stop on)
stability  a wheel lifted (|LTR| = 1), or the env's ``rollover`` or       [-] 1 - max |LTR|
           ``lane_departure``
========== ============================================================ ====================

A run that ends for a reason no criterion owns (``numerical``, ``timeout``) fails every
criterion's verdict with ``valid = False``: it says nothing physical, and the report lists it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

from truckgym.envs.params import check_positive, from_asset, unit

CRITERIA = ("comfort", "brake", "runaway", "stop", "stability")
#: criteria on by default in the evaluator (the stop needs an emergency stop per run)
DEFAULT_CRITERIA = CRITERIA
#: the env's end reasons each criterion owns
OWNED = {
    "brake": ("brake_failure",),
    "runaway": ("runaway",),
    "stability": ("rollover", "lane_departure"),
}
#: end reasons of a run that completed its road (the stop ends the episode on purpose)
COMPLETED = ("end", "emergency_stop")


@dataclass(frozen=True)
class CriteriaLimits:
    """The limits of the criteria (``assets/eval/criteria.toml``)."""

    comfort_secondary: float = field(metadata=unit("m/s^2", "reported a_v limit"))
    brake_temperature: float = field(metadata=unit("degC", "hottest-drum limit"))
    speed_hold: float = field(metadata=unit("km/h", "allowed overspeed"))
    ltr: float = field(metadata=unit("-", "wheel lift"))
    lane_offset: float = field(metadata=unit("lane widths", "lane departure"))

    def __post_init__(self) -> None:
        check_positive(
            self, "comfort_secondary", "brake_temperature", "speed_hold", "ltr", "lane_offset"
        )

    @classmethod
    def from_asset(cls) -> CriteriaLimits:
        return from_asset(cls, "eval/criteria.toml")


@functools.cache
def default_limits() -> CriteriaLimits:
    return CriteriaLimits.from_asset()


@dataclass(frozen=True)
class Verdict:
    """One criterion on one run: passed or not, its measured value, limit and margin."""

    criterion: str
    ok: bool
    value: float  # the measured quantity (unit of the limit)
    limit: float
    margin: float  # limit - value (> 0: to spare); for stability 1 - max |LTR|
    unit: str
    why: str = ""  # the end reason that failed it, if one did
    valid: bool = True  # False: the run ended for a reason that says nothing physical

    @property
    def relative_margin(self) -> float:
        """margin / limit: how close to binding, comparable across criteria."""
        return self.margin / self.limit if self.limit else math.nan


def check_criteria(criteria) -> tuple[str, ...]:
    """A list of criterion names (or a comma-separated string) in :data:`CRITERIA`."""
    if isinstance(criteria, str):
        criteria = [c.strip() for c in criteria.split(",") if c.strip()]
    try:
        names = tuple(criteria)
    except TypeError:
        raise ValueError(f"criteria must be a list of {CRITERIA}, got {criteria!r}") from None
    if not names:
        raise ValueError(f"criteria must name at least one of {CRITERIA}, got {criteria!r}")
    bad = [c for c in names if c not in CRITERIA]
    if bad:
        raise ValueError(f"criteria must be among {CRITERIA}, got {bad}")
    if len(set(names)) != len(names):
        raise ValueError(f"criteria must not repeat a name, got {list(names)}")
    return tuple(c for c in CRITERIA if c in names)  # the table's order


def _num(run: dict, key: str) -> float:
    v = run.get(key)
    if v is None:
        raise ValueError(f"run row has no {key!r}")
    return float(v)


def judge(
    run: dict,
    criteria=DEFAULT_CRITERIA,
    comfort_limit: float = 2.0,
    limits: CriteriaLimits | None = None,
) -> dict[str, Verdict]:
    """The verdict of each criterion on one run.

    ``run`` holds: ``reason`` (the env's end reason), ``speed_kmh`` (the cell's), ``a_v``
    [m/s^2], ``max_brake_temperature_c``, ``max_speed_kmh``, ``max_ltr``, and for ``stop``
    ``stop_overrun_m`` (stopping distance minus sight distance [m]; NaN when no stop ran) and
    ``sight_distance_m``."""
    lim = limits or default_limits()
    names = check_criteria(criteria)
    reason = str(run["reason"])
    owned = {r: c for c, rs in OWNED.items() for r in rs}
    valid = reason in COMPLETED or reason in owned
    out: dict[str, Verdict] = {}
    for c in names:
        why = reason if owned.get(reason) == c else ""
        if c == "comfort":
            a_v = _num(run, "a_v")
            v = Verdict(c, a_v < comfort_limit, a_v, comfort_limit, comfort_limit - a_v, "m/s^2")
        elif c == "brake":
            t = _num(run, "max_brake_temperature_c")
            lim_t = lim.brake_temperature
            v = Verdict(c, t < lim_t and not why, t, lim_t, lim_t - t, "C", why)
        elif c == "runaway":
            over = _num(run, "max_speed_kmh") - _num(run, "speed_kmh")
            v = Verdict(
                c,
                over <= lim.speed_hold and not why,
                over,
                lim.speed_hold,
                lim.speed_hold - over,
                "km/h",
                why,
            )
        elif c == "stop":
            overrun = float(run.get("stop_overrun_m", math.nan))
            sight = float(run.get("sight_distance_m", math.nan))
            ran = math.isfinite(overrun) and math.isfinite(sight)
            if not ran and reason in COMPLETED:
                raise ValueError(
                    "criterion 'stop' needs an emergency stop in the run "
                    "(stop_overrun_m, sight_distance_m)"
                )
            # the margin is the distance to spare; the value the stop's total distance
            dist = sight + overrun if ran else math.nan
            v = Verdict(
                c,
                ran and overrun <= 0.0,
                dist,
                sight,
                -overrun if ran else math.nan,
                "m",
                "" if ran else reason,
            )
        else:  # stability
            ltr = _num(run, "max_ltr")
            v = Verdict(c, ltr < lim.ltr and not why, ltr, lim.ltr, lim.ltr - ltr, "-", why)
        if not valid:
            v = Verdict(c, False, v.value, v.limit, v.margin, v.unit, reason, valid=False)
        out[c] = v
    return out


def worst(verdicts: list[Verdict]) -> Verdict:
    """Several seeds' verdicts of one criterion as one: failed if any failed, the smallest
    margin (the failing seed's, when one failed)."""
    if not verdicts:
        raise ValueError("worst needs at least one verdict")
    failed = [v for v in verdicts if not v.ok]
    pool = failed or verdicts

    def key(v):
        return math.inf if math.isnan(v.margin) else v.margin

    return min(pool, key=key)


def binding(max_slopes: dict[str, object]) -> tuple[str, ...]:
    """The criteria whose maximum slope (a :class:`~truckgym.eval.tables.MaxSlope` per
    criterion, at one speed) is the lowest: the ones that bind. Empty when none binds (every
    criterion allowed the grid's steepest slope, ``bound`` ``">="``)."""
    bound = {c: m for c, m in max_slopes.items() if m.bound != ">="}
    if not bound:
        return ()

    # "< v" (not even the gentlest slope) binds tighter than "= v"
    def rank(m):
        return (m.value, 0 if m.bound == "<" else 1)

    low = min(rank(m) for m in bound.values())
    return tuple(c for c, m in bound.items() if rank(m) == low)


__all__ = [
    "COMPLETED",
    "CRITERIA",
    "DEFAULT_CRITERIA",
    "OWNED",
    "CriteriaLimits",
    "Verdict",
    "binding",
    "check_criteria",
    "default_limits",
    "judge",
    "worst",
]
