"""The verification: a truck obeying the signs drives the road, with emergency stops where the
modelled stop margin is smallest; what it violates lowers the signs concerned by one step, and
the road is driven again (bounded)."""

from __future__ import annotations

import logging
from dataclasses import replace
from typing import NamedTuple

import numpy as np

from truckgym.eval.speed_profile.drives import drive
from truckgym.eval.speed_profile.limits import ahead_mean
from truckgym.eval.speed_profile.model import Model, stop_distance
from truckgym.eval.speed_profile.signs import Segment, allowed_speed, per_station, signs_at

log = logging.getLogger(__package__)  # the package's logger: truckgym.eval.speed_profile


def violations(model: Model, prof: dict, segments, result: dict, stops: list[dict]) -> list:
    """What the sign-obeying drive violated: ``(criterion, station [m], text)``."""
    from truckgym.eval.criteria import default_limits

    lim = default_limits()
    out = []
    st, v, t = result["station"], result["speed"], result["brake_temperature"]
    hot = np.flatnonzero(t >= model.brake_limit)
    if hot.size or result["reason"] == "brake_failure":
        x = float(st[hot[0]]) if hot.size else result["end_station"]
        out.append(
            (
                "brake",
                x,
                f"hottest drum {result['max_brake_temperature']:.0f} C "
                f">= {model.brake_limit:g} C from {x:.0f} m",
            )
        )
    over = 3.6 * v - allowed_speed(segments, st, model.params.sign_deceleration)
    if over.size and (over.max() > lim.speed_hold or result["reason"] == "runaway"):
        k = int(np.argmax(over))
        out.append(("runaway", float(st[k]), f"{over[k]:.1f} km/h over the sign at {st[k]:.0f} m"))
    bad_ltr = np.flatnonzero(np.abs(result["ltr"]) >= model.ltr_limit)
    if bad_ltr.size or result["reason"] in ("rollover", "lane_departure"):
        x = float(st[bad_ltr[0]]) if bad_ltr.size else result["end_station"]
        out.append(
            ("stability", x, f"{result['reason']} / |LTR| {result['max_ltr']:.2f} at {x:.0f} m")
        )
    if not result["completed"] and result["reason"] not in (
        "brake_failure",
        "runaway",
        "rollover",
        "lane_departure",
    ):
        out.append(("invalid", result["end_station"], f"the drive ended {result['reason']}"))
    for r in stops:
        s = r.get("stop")
        if not s:
            out.append(("stop", float(r["stop_at"]), f"no stop ran ({r['reason']})"))
            continue
        if s["outcome"] != "stopped" or s["margin"] < 0.0:
            out.append(
                (
                    "stop",
                    float(r["stop_at"]),
                    f"stop {s['outcome']}, overran JTG's {s['sight_distance']:.0f} m by "
                    f"{-s['margin']:.1f} m",
                )
            )
    return out


def lower(model: Model, prof: dict, segments, found) -> tuple[list[Segment], list[str]]:
    """One sign step off the segments each violation concerns: a brake violation the segments
    from the top of its descent (the highest point before it) to it; the others their own."""
    p = model.params
    segs = list(segments)
    notes = []
    hit: set[int] = set()
    for crit, x, _ in found:
        if crit == "invalid":
            continue
        if crit == "brake":
            s, z = prof["station"], prof["z"]
            up = s <= x
            top = float(s[up][np.argmax(z[up])]) if up.any() else 0.0
            idx = [i for i, g in enumerate(segs) if g.end > top and g.start <= x]
        else:
            idx = [next((i for i, g in enumerate(segs) if x < g.end), len(segs) - 1)]
        hit.update(idx)
    for i in sorted(hit):
        g = segs[i]
        new = g.sign - p.sign_step
        if new < p.min_sign_speed:
            notes.append(
                f"{g.start:.0f}-{g.end:.0f} m is at the slowest sign "
                f"{p.min_sign_speed:g} km/h already: not lowered"
            )
            continue
        segs[i] = Segment(g.start, g.end, new, g.binding)
        notes.append(f"{g.start:.0f}-{g.end:.0f} m lowered {g.sign:g} -> {new:g} km/h")
    return segs, notes


def stop_stations(model: Model, prof: dict, segments, temperature, n: int) -> list[float]:
    """[m] up to ``n`` stations for the simulated emergency stops: the smallest modelled stop
    margins at the signed speeds with the drums at ``temperature`` [C], one per segment, the
    road's first and last 100 m left out."""
    if n <= 0:
        return []
    s = prof["station"]
    v, _ = per_station(segments, s)
    g = ahead_mean(s, prof["grade"], 100.0)
    cls = model.design_class(v)
    sight = np.array([model.sight.distance(c, float(gi)) for c, gi in zip(cls, g, strict=True)])
    margin = sight - stop_distance(model, v, temperature, g)
    # prefer hot drums on a descent: rank by margin, ties to the hotter drum
    order = np.lexsort((-np.asarray(temperature, dtype=float), margin))
    out: list[float] = []
    used: set[int] = set()
    for k in order:
        if s[k] < 100.0 or s[k] > s[-1] - max(100.0, sight[k] + 50.0):
            continue
        seg = next(i for i, x in enumerate(segments) if s[k] < x.end or x is segments[-1])
        if seg in used:
            continue
        used.add(seg)
        out.append(float(s[k]))
        if len(out) >= n:
            break
    return out


class Verification(NamedTuple):
    """What :func:`verify_signs` found."""

    segments: list[Segment]  # the signs after the last lowering
    lowered: dict  # segment index -> sign steps it was lowered by
    history: list[dict]  # per drive: its signs, violations, stops and lowering notes
    verified: bool | None  # None: not driven
    drive: dict | None  # the last sign-obeying drive
    stops: list[dict]  # its emergency stops
    cpu_time: float  # [s] of the drives' workers


def verify_signs(
    model: Model, prof: dict, segments, temperature, base, *, iterations: int, jobs=None
) -> Verification:
    """Drive the road obeying ``segments`` (tasks like ``base``, a :class:`DriveTask`), with
    emergency stops at :func:`stop_stations` from the drum ``temperature`` [C] per station;
    lower the signs each violation concerns and drive again, ``iterations`` times at most."""
    from truckgym.eval.backend import run_tasks

    p = model.params
    lowered = dict.fromkeys(range(len(segments)), 0)
    history, verified, stops, vres = [], None, [], None
    cpu = 0.0
    for it in range(iterations):
        sign_tuple = tuple((g.start, g.end, g.sign) for g in segments)
        at = stop_stations(model, prof, segments, temperature, p.stop_checks)
        vtask = replace(
            base,
            controller="signs",
            signs=sign_tuple,
            initial_speed=min(segments[0].sign, p.initial_speed * 2),
            label=f"verification {it + 1}",
        )
        stasks = [
            replace(
                vtask,
                stop_at=x,
                label=f"stop at {x:.0f} m",
                stop_design_speed=float(model.design_class(signs_at(segments, x))),
            )
            for x in at
        ]
        res = run_tasks(
            drive,
            [vtask, *stasks],
            jobs=jobs,
            desc=f"verification {it + 1} (drive + {len(stasks)} stops)",
        )
        cpu += sum(r["cpu_time"] for r in res)
        vres, stops = res[0], res[1:]
        found = violations(model, prof, segments, vres, stops)
        history.append(
            {
                "iteration": it + 1,
                "signs": [g.sign for g in segments],
                "violations": found,
                "stops": [(r["stop_at"], r["stop"]) for r in stops],
            }
        )
        log.info(
            "verification %d: %s", it + 1, "; ".join(f[2] for f in found) or "no criterion violated"
        )
        if not found:
            verified = True
            break
        if any(f[0] == "invalid" for f in found):
            verified = False
            break
        new, notes = lower(model, prof, segments, found)
        history[-1]["notes"] = notes
        if [g.sign for g in new] == [g.sign for g in segments]:
            verified = False
            break
        for i, (a, b) in enumerate(zip(segments, new, strict=True)):
            if b.sign < a.sign:
                lowered[i] += 1
        segments = new
        verified = False
    # signs lowered after the last drive go unverified
    if vres is not None and not verified and history and history[-1].get("notes"):
        log.warning(
            "the signs were lowered after the last verification drive and are not "
            "verified again (max_iterations %d)",
            p.max_iterations,
        )
    return Verification(segments, lowered, history, verified, vres, stops, cpu)
