"""Sign rules: limits rounded down to the sign step, lowered signs moved upstream by the slowing
distance, signed segments merged to a minimum length, the binding criterion, the advised speed
and its segments from the limits, and the sign (or the speed a sign-obeying truck may have) at
a station."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from truckgym.eval.speed_profile.params import CRITERIA

if TYPE_CHECKING:
    from truckgym.eval.speed_profile.model import Model


def sign_floor(speed_kmh, step: float = 10.0, lo: float = 20.0, hi: float = 100.0) -> np.ndarray:
    """[km/h] ``speed_kmh`` rounded *down* to the sign ``step``, within [``lo``, ``hi``]."""
    v = np.asarray(speed_kmh, dtype=float)
    if not np.all(np.isfinite(v) | (v == np.inf)):
        raise ValueError(f"speed_kmh must be finite or +inf, got {speed_kmh!r}")
    out = np.floor(np.minimum(v, hi) / step + 1e-9) * step
    return np.clip(out, lo, hi)


def lead_signs(stations, signs, deceleration: float, binding=None):
    """Each drop of ``signs`` [km/h] moved upstream by the distance a truck at the upstream
    sign needs to slow to it at ``deceleration`` [m/s^2], ``(v1^2 - v2^2) / (2 a)``: the
    lower value (and its ``binding`` name) covers the stations before it. Returns
    ``(signs, binding)``; no station gets a faster sign than it had."""
    s = np.asarray(stations, dtype=float)
    v = np.asarray(signs, dtype=float).copy()
    b = np.array(["cap"] * len(v) if binding is None else list(binding), dtype=object)
    v0, b0 = v.copy(), b.copy()
    for j in np.flatnonzero(v0[1:] < v0[:-1]) + 1:  # the drops, on the values as given
        i = j - 1
        while i >= 0 and v0[i] > v0[j]:
            need = ((v0[i] / 3.6) ** 2 - (v0[j] / 3.6) ** 2) / (2.0 * deceleration)  # [m]
            if s[j] - s[i] > need:
                break
            if v0[j] < v[i]:
                v[i], b[i] = v0[j], b0[j]
            i -= 1
    return v, b


@dataclass(frozen=True)
class Segment:
    """One signed segment: stations [start, end) [m], the sign [km/h] and its binding name."""

    start: float  # [m]
    end: float  # [m]
    sign: float  # [km/h]
    binding: str

    @property
    def length(self) -> float:
        return self.end - self.start


def _runs(stations, signs, binding) -> list[list]:
    out = []
    for i, (v, b) in enumerate(zip(signs, binding, strict=True)):
        if out and out[-1][2] == v:
            out[-1][1] = i + 1
        else:
            out.append([i, i + 1, float(v), str(b)])
    return out


def merge_segments(stations, signs, binding, min_length: float) -> list[Segment]:
    """Signed segments from per-station ``signs`` [km/h]: a break wherever the value changes,
    then every segment shorter than ``min_length`` [m] is resolved without raising any
    station: one faster than a neighbour takes the faster of its slower neighbours' values; a
    dip (slower than both) grows into its neighbours, half each way, to ``min_length``. Station
    ``i`` covers ``[s_i, s_{i+1})``; the last one ends at the last station."""
    s = np.asarray(stations, dtype=float)
    v = np.asarray(signs, dtype=float).copy()
    b = np.array(list(binding), dtype=object)
    if len(s) < 2 or len(v) != len(s) or len(b) != len(s):
        raise ValueError("stations, signs and binding must have the same length >= 2")
    if np.any(np.diff(s) <= 0):
        raise ValueError("stations must increase")
    if not math.isfinite(min_length) or min_length < 0:
        raise ValueError(f"min_length must be >= 0 m, got {min_length!r}")
    edges = np.append(s[:-1], s[-1])  # station i's start; the end of the road
    ends = np.append(s[1:], s[-1])

    def length(r):
        return ends[r[1] - 1] - edges[r[0]]

    total = s[-1] - s[0]
    for _ in range(4 * len(s)):
        runs = _runs(s, v, b)
        short = [r for r in runs if length(r) < min_length - 1e-9]
        if len(runs) == 1 or not short:
            break
        r = min(short, key=lambda q: (length(q), -q[2]))
        k = runs.index(r)
        nb = [runs[k + d] for d in (-1, 1) if 0 <= k + d < len(runs)]
        slower = [q for q in nb if q[2] < r[2]]
        if slower:  # r is faster than a neighbour: it takes the faster of the slower ones
            q = max(slower, key=lambda q: q[2])
            v[r[0] : r[1]], b[r[0] : r[1]] = q[2], q[3]
            continue
        # a dip: grow it into its neighbours (half each way; all of it where one side is short)
        want = min(min_length, total) - length(r)
        i0, i1 = r[0], r[1]
        left, right = 0.5 * want, 0.5 * want
        room_l, room_r = edges[i0] - s[0], s[-1] - ends[i1 - 1]
        if room_l < left:
            right += left - room_l
        if room_r < right:
            left += right - room_r
        while i0 > 0 and edges[r[0]] - edges[i0] < left - 1e-9:
            i0 -= 1
        while i1 < len(s) and ends[i1 - 1] - ends[r[1] - 1] < right - 1e-9:
            i1 += 1
        grow = v[i0:i1] > r[2]
        v[i0:i1][grow] = r[2]
        b[i0:i1][grow] = r[3]
    runs = _runs(s, v, b)
    return [Segment(float(edges[r[0]]), float(ends[r[1] - 1]), r[2], r[3]) for r in runs]


def binding_criterion(limits: dict, cap) -> np.ndarray:
    """Per station, the name in :data:`BINDING` of the lowest limit (``limits``: criterion ->
    [km/h] array; ``cap`` [km/h]): ``"cap"`` when the cap is at or below every criterion's
    limit; ties go to the first in :data:`CRITERIA`."""
    unknown = set(limits) - set(CRITERIA)
    if unknown:
        raise ValueError(f"limits must be keyed by {CRITERIA}, got {sorted(unknown)}")
    names = [c for c in CRITERIA if c in limits]
    stack = np.vstack(
        [np.asarray(limits[c], dtype=float) for c in names]
        + [np.broadcast_to(np.asarray(cap, dtype=float), np.shape(limits[names[0]]))]
    )
    low = np.min(stack[:-1], axis=0)
    idx = np.argmin(stack[:-1], axis=0)
    out = np.array([names[i] for i in idx], dtype=object)
    out[stack[-1] <= low] = "cap"
    return out


def signs_at(segments, station) -> float:
    """[km/h] the sign in force at ``station`` [m] (the first segment's before the road)."""
    for seg in segments:
        if station < seg.end:
            return seg.sign
    return segments[-1].sign


def advise(model: Model, prof: dict, limits: dict) -> dict:
    """The advised speed per station: the lowest limit, its binding name, and the sign
    (floored to the step), led and merged into segments."""
    p = model.params
    low = np.min(np.vstack([limits[c] for c in CRITERIA]), axis=0)
    limit = np.minimum(low, model.cap)
    binding = binding_criterion(limits, model.cap)
    unsafe = low < p.min_sign_speed
    sign = sign_floor(limit, p.sign_step, p.min_sign_speed, model.cap)
    led, led_b = lead_signs(prof["station"], sign, p.sign_deceleration, binding)
    segs = merge_segments(prof["station"], led, led_b, p.min_segment_length)
    return {"limit": limit, "binding": binding, "advised": sign, "unsafe": unsafe, "segments": segs}


def per_station(segments, stations) -> tuple[np.ndarray, np.ndarray]:
    """The sign [km/h] and its binding name at each station."""
    v = np.array([signs_at(segments, float(x)) for x in stations])
    b = np.array(
        [next((g.binding for g in segments if x < g.end), segments[-1].binding) for x in stations],
        dtype=object,
    )
    return v, b


def min_segments(a, b) -> list[Segment]:
    """``b``'s segments where each is no faster than ``a`` anywhere along it (a station grid
    of ``a`` and ``b`` break points; the lower value and its binding win)."""
    cuts = sorted({g.start for g in a} | {g.start for g in b} | {a[-1].end})
    out: list[Segment] = []
    for x0, x1 in itertools.pairwise(cuts):
        m = 0.5 * (x0 + x1)
        ga = next(g for g in a if m < g.end or g is a[-1])
        gb = next(g for g in b if m < g.end or g is b[-1])
        g = ga if ga.sign < gb.sign else gb
        if out and out[-1].sign == g.sign and out[-1].binding == g.binding:
            out[-1] = replace(out[-1], end=x1)
        else:
            out.append(Segment(x0, x1, g.sign, g.binding))
    return out


def allowed_speed(segments, stations, deceleration: float) -> np.ndarray:
    """[km/h] the speed a sign-obeying truck may have at ``stations`` [m]: the sign, except
    after a lower sign, where it slows from the previous one at ``deceleration`` [m/s^2]:
    ``max(sign, sqrt(v_prev^2 - 2 a (x - start)))``."""
    out = []
    for x in np.asarray(stations, dtype=float):
        k = next((i for i, g in enumerate(segments) if x < g.end), len(segments) - 1)
        v = segments[k].sign
        if k > 0 and segments[k - 1].sign > v:
            prev = segments[k - 1].sign / 3.6  # [m/s]
            left = prev * prev - 2.0 * deceleration * max(x - segments[k].start, 0.0)
            v = max(v, 3.6 * math.sqrt(max(left, 0.0)))
        out.append(v)
    return np.array(out)
