"""The benchmark's scenario suites: :class:`Scenario` (one seeded episode setting), the suites of
``assets/agents/suites.yaml`` or of a YAML file of the same shape (:func:`load_suite`), the
vehicle override (:func:`with_vehicle`) and the subsets a quick look or a test drives
(:func:`select`).
"""

from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass, field
from pathlib import Path

import yaml

SUITES_ASSET = "agents/suites.yaml"
#: short names of suites (the held-out suite is the one a long-descent agent is judged on)
SUITE_ALIASES = {"long_downgrade": "long_downgrade_heldout"}


@dataclass(frozen=True)
class Scenario:
    """One seeded episode setting of a suite (``group``: the index of its suite group)."""

    index: int
    env: str  # registered id
    kwargs: dict = field(default_factory=dict)  # env arguments (and max_episode_steps)
    seed: int = 0
    group: int = 0

    @property
    def label(self) -> str:
        short = {"roughness_class": "class", "adhesion": "", "slope": "slope"}
        parts = []
        for k, v in self.kwargs.items():
            if k == "max_episode_steps":
                continue
            if k == "slope":
                v = f"{100 * float(v):g}%"
            name = short.get(k, k)
            parts.append(f"{name} {v}" if name else str(v).replace("_asphalt", ""))
        return f"{self.env.split('/')[-1]} " + ", ".join(parts)

    def with_kwargs(self, **kwargs) -> Scenario:
        """The same scenario with ``kwargs`` added to (or replacing) its env arguments."""
        return Scenario(self.index, self.env, {**self.kwargs, **kwargs}, self.seed, self.group)


def with_vehicle(
    sc: Scenario, vehicle: str | None = None, payload: float | None = None
) -> Scenario:
    """``sc`` driving ``vehicle`` at ``payload`` (None: the scenario's own); a given vehicle
    replaces the scenario's ``vehicle_choices``, a given payload its ``payload_range``."""
    kw = dict(sc.kwargs)
    if vehicle is not None:
        kw.pop("vehicle_choices", None)
        kw["vehicle"] = vehicle
    if payload is not None:
        kw.pop("payload_range", None)
        kw["payload"] = payload
    return Scenario(sc.index, sc.env, kw, sc.seed, sc.group)


def load_suite(suite: str) -> list[Scenario]:
    """The scenarios of a named suite of ``assets/agents/suites.yaml`` (or of its alias in
    :data:`SUITE_ALIASES`) or of a YAML file; ``ValueError`` naming an unknown suite or a
    missing file."""
    from truckgym.assets import asset

    doc = yaml.safe_load(asset(SUITES_ASSET).read_text())
    suite = SUITE_ALIASES.get(suite, suite)
    if suite in doc:
        spec, source = doc[suite], f"{SUITES_ASSET}:{suite}"
    elif suite.endswith((".yaml", ".yml")):
        path = Path(suite)
        if not path.is_file():
            raise ValueError(f"suite file {suite!r} does not exist")
        spec, source = yaml.safe_load(path.read_text()), suite
    else:
        raise ValueError(f"unknown suite {suite!r}: choose one of {sorted(doc)} or a YAML file")
    if not isinstance(spec, dict) or not isinstance(spec.get("groups"), list):
        raise ValueError(f"suite {source!r} must be a mapping with a 'groups' list")
    seed = int(spec.get("seed", 0))
    out: list[Scenario] = []
    for gi, g in enumerate(spec["groups"]):
        unknown = sorted(set(g) - {"env", "kwargs", "grid"})
        if unknown or "env" not in g:
            raise ValueError(
                f"suite {source!r}: each group needs 'env' (and may have 'kwargs', "
                f"'grid'), got keys {sorted(g)}"
            )
        grid = g.get("grid") or {}
        keys = list(grid)
        for values in itertools.product(*(grid[k] for k in keys)):
            kw = dict(zip(keys, values, strict=True))
            kw.update(copy.deepcopy(g.get("kwargs") or {}))
            out.append(Scenario(len(out), g["env"], kw, seed + len(out), gi))
    if not out:
        raise ValueError(f"suite {source!r} has no scenario")
    return out


def _indices(text, name: str) -> list[int]:
    """``"0,3,5-7"`` (or a list of ints) as ``[0, 3, 5, 6, 7]``."""
    if isinstance(text, (list, tuple)):
        return [int(x) for x in text]
    out = []
    try:
        for part in str(text).split(","):
            a, sep, b = part.strip().partition("-")
            out += list(range(int(a), int(b) + 1)) if sep else [int(a)]
    except ValueError as exc:
        raise ValueError(f"{name} must be indices such as '0,3,5-7', got {text!r}") from exc
    return out


def select(
    scenarios: list[Scenario],
    *,
    count: int | None = None,
    ids=None,
    groups=None,
) -> list[Scenario]:
    """A subset of a suite: the scenarios of ``groups`` (group indices, ``"0,2"``), then those
    with the suite indices ``ids`` (``"0,5,10-12"``), then ``count`` of them spread evenly
    (every (n / count)-th, the first included). Each keeps its index and seed, so it is the
    same episode as in the whole suite. ``ValueError`` naming an index out of range or an
    empty result."""
    out = list(scenarios)
    if groups is not None:
        gs = _indices(groups, "groups")
        known = sorted({s.group for s in scenarios})
        bad = [g for g in gs if g not in known]
        if bad:
            raise ValueError(f"groups {bad} are not in the suite (its groups: {known})")
        out = [s for s in out if s.group in gs]
    if ids is not None:
        want = _indices(ids, "scenario ids")
        have = {s.index: s for s in out}
        bad = [i for i in want if i not in have]
        if bad:
            raise ValueError(f"scenario ids {bad} are not in the (selected) suite")
        out = [have[i] for i in sorted(set(want))]
    if count is not None:
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ValueError(f"scenarios must be an integer >= 1, got {count!r}")
        n = len(out)
        out = [out[(k * n) // count] for k in range(min(count, n))]
    if not out:
        raise ValueError("the selection leaves no scenario")
    return out


__all__ = ["SUITES_ASSET", "SUITE_ALIASES", "Scenario", "load_suite", "select", "with_vehicle"]
