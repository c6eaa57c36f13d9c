"""The oracle baseline of the benchmark: the best constant speed per scenario, found by search.

``oracle`` in ``--controllers`` is no controller that acts: for every scenario the benchmark
drives constant-speed cruises (``cruise:<v>``, each a full episode) on a coarse grid of speeds
``lo``, ``lo + step``, ... ``hi`` [km/h] and then refines ``refine`` times around the best so
far (step halved each time: the best +- step/2, then +- step/4, ...), and reports the episode of
the best return (ties: the lower speed) as the oracle's, with its speed. The search is greedy:
a return that is not unimodal in the speed can hide a better speed between grid points.

``gear=low`` searches the constant speeds of ``cruise_low:<v>`` instead (the ``descent`` action's
gear request "down" held: the lowest gear the overspeed limit admits, the most engine braking a
driver gets at that speed); ``gear=auto`` (the default) those of ``cruise:<v>``, whose AMT picks
the gear. On a long downgrade the lower gear's engine braking keeps the drums cooler at the
same speed, so a policy that may request gears is compared with both (docs/agents.md).

Spec: ``oracle`` or ``oracle:lo=20:hi=100:step=20:refine=1:gear=auto`` (the defaults). Cost:
the grid's ``(hi - lo) / step + 1`` episodes and at most 2 per refinement, per scenario:
5 + 2 = 7 cruise episodes by default (10 km/h resolution), 9 with ``refine=2`` (5 km/h). The
episodes of one round run in parallel over the benchmark's worker processes, the rounds one
after the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from truckgym.envs.spec import TARGET_SPEED_RANGE

NAME = "oracle"
#: gear -> the constant-speed controller of its search (``cruise_spec``)
GEARS = {"auto": "cruise", "low": "cruise_low"}


@dataclass(frozen=True)
class OracleSearch:
    """The speed grid and refinement of the oracle (``oracle:key=value...``)."""

    lo: float = 20.0  # [km/h] slowest speed of the grid
    hi: float = 100.0  # [km/h] fastest
    step: float = 20.0  # [km/h] of the grid
    refine: int = 1  # refinements around the best (step halved each)
    gear: str = "auto"  # "auto" (cruise) or "low" (cruise_low) constant speeds

    def __post_init__(self) -> None:
        t0, t1 = TARGET_SPEED_RANGE
        if not t0 <= self.lo <= self.hi <= t1:
            raise ValueError(
                f"oracle: lo and hi must satisfy {t0:g} <= lo <= hi <= {t1:g} km/h, got "
                f"lo={self.lo!r}, hi={self.hi!r}"
            )
        if not (math.isfinite(self.step) and self.step > 0.0):
            raise ValueError(f"oracle: step must be > 0 km/h, got {self.step!r}")
        if isinstance(self.refine, bool) or not isinstance(self.refine, int) or self.refine < 0:
            raise ValueError(f"oracle: refine must be an integer >= 0, got {self.refine!r}")
        if self.gear not in GEARS:
            raise ValueError(f"oracle: gear must be one of {tuple(GEARS)}, got {self.gear!r}")

    def spec(self, speed: float) -> str:
        """The constant-speed controller spec of this search for ``speed`` [km/h]."""
        return cruise_spec(speed, self.gear)

    def grid(self) -> list[float]:
        """[km/h] the first round's speeds."""
        n = math.floor((self.hi - self.lo) / self.step + 1e-9)
        return [round(self.lo + k * self.step, 6) for k in range(n + 1)]

    def around(self, returns: dict[float, float], level: int) -> list[float]:
        """[km/h] refinement ``level`` (1, 2, ...): the best speed of ``returns`` (speed ->
        return so far) +- step / 2**level, within [lo, hi], not yet driven."""
        v, _ = best(returns)
        d = self.step / 2**level
        out = [round(v + s * d, 6) for s in (-1.0, 1.0)]
        return [x for x in out if self.lo <= x <= self.hi and x not in returns]

    def episodes(self) -> int:
        """Most cruise episodes per scenario."""
        return len(self.grid()) + 2 * self.refine


def best(returns: dict[float, float]) -> tuple[float, float]:
    """(speed, return) of the best return (ties: the lower speed)."""
    return max(sorted(returns.items()), key=lambda kv: kv[1])


def cruise_spec(speed: float, gear: str = "auto") -> str:
    """The constant-speed controller spec for ``speed`` [km/h] in ``gear`` (:data:`GEARS`)."""
    return f"{GEARS[gear]}:{speed:g}"


def parse(spec: str) -> OracleSearch | None:
    """The search of an ``oracle[:key=value...]`` spec, or None for any other spec."""
    from truckgym.agents.config import parse_value

    parts = spec.strip().split(":")
    if parts[0] != NAME:
        return None
    kw = {}
    for part in parts[1:]:
        key, sep, value = part.partition("=")
        if not sep or key not in OracleSearch.__dataclass_fields__:
            raise ValueError(
                f"controller {spec!r}: oracle takes lo=, hi=, step=, refine=, gear= (km/h, "
                f"km/h, km/h, count, {' or '.join(GEARS)}), got {part!r}"
            )
        kw[key] = parse_value(value)
    try:
        return OracleSearch(**kw)
    except TypeError as exc:
        raise ValueError(f"controller {spec!r}: {exc}") from exc


def oracle_rows(spec, search, scenarios, runner) -> tuple[list[dict], list[dict]]:
    """The oracle ``spec``'s episode rows (per scenario the best cruise episode, relabelled,
    with its ``oracle_speed_kmh``) and its search's episodes (scenario, speed, return), once
    ``runner`` (the benchmark's: ``drive(work)`` runs (spec, scenario) episodes, ``done`` maps
    (spec, scenario index) to their rows) has driven the grid: the refinements are driven
    here, one round per level, every scenario's in parallel."""
    for level in range(1, search.refine + 1):
        more = []
        for s in scenarios:
            returns = _returns(runner, search, s)
            more += [(search.spec(v), s) for v in search.around(returns, level)]
        runner.drive(more)
    rows, tried = [], []
    for s in scenarios:
        returns = _returns(runner, search, s)
        v, _ = best(returns)
        row = dict(runner.done[(search.spec(v), s.index)])
        rows.append({**row, "controller": spec, "run_spec": spec, "oracle_speed_kmh": v})
        tried += [
            {"oracle": spec, "scenario": s.index, "speed_kmh": u, "return": r, "best": int(u == v)}
            for u, r in sorted(returns.items())
        ]
    return rows, tried


def _returns(runner, search, s) -> dict[float, float]:
    return {
        float(c.split(":")[1]): runner.done[(c, s.index)]["return"]
        for c in {search.spec(v) for v in _speeds(search)}
        if (c, s.index) in runner.done
    }


def _speeds(search) -> list[float]:
    """Every speed the search can try (its grid refined ``refine`` times)."""
    d = search.step / 2**search.refine
    n = math.floor((search.hi - search.lo) / d + 1e-9)
    return [round(search.lo + k * d, 6) for k in range(n + 1)]


__all__ = ["GEARS", "NAME", "OracleSearch", "best", "cruise_spec", "oracle_rows", "parse"]
