"""What remains of the road's current or next downhill stretch: the ``"descent"`` observation's
preview, as a driver reads it off a "steep descent, 6 %, 5 km" sign or an ADAS map.

A **downhill stretch** is a maximal run of consecutive grade sections of the road's design
profile (``RoadSpec.vertical``) with a grade below 0, from the PVI where the first begins to the
PVI where the last ends: the same runs as ``Road.downhill_extent`` (whose longest one is
``info["descent"]``), relief sections of a multi-segment downgrade included. For the front
axle at station ``s`` [m], :meth:`DescentAhead.at` gives

* ``distance`` [m]: from ``s`` to the start of the stretch ``s`` is on (0) or, if ``s`` is on
  none, of the next one ahead;
* ``grade`` [-]: the mean design grade of that stretch from ``max(s, start)`` to its end,
  ``sum(g_i l_i) / sum(l_i)`` over the (parts of) sections left (dz/ds, < 0 downhill; the
  tangent grades, so the vertical curves at its ends do not blur it);
* ``length`` [m]: from ``max(s, start)`` to the end of the stretch;

and (0, 0, 0) once no stretch is left ahead. The values are exact (no table), so the mean grade
cannot leave [-MAX_GRADE, 0]; it is clamped to that interval against rounding only.
"""

from __future__ import annotations

from bisect import bisect_right

from truckgym.envs.roads.alignment import MAX_GRADE


class DescentAhead:
    """The downhill stretches of a design profile ``vertical`` (a sequence of grade sections
    with ``length`` [m] and ``grade`` [-], from station 0) and the query :meth:`at`."""

    def __init__(self, vertical) -> None:
        starts, ends, grades = [], [], []
        s0 = 0.0
        for sec in vertical:
            starts.append(s0)
            s0 += float(sec.length)
            ends.append(s0)
            grades.append(float(sec.grade))
        n = len(grades)
        #: (start, end) stations [m] of every downhill stretch, in road order
        self.stretches: list[tuple[float, float]] = []
        self._starts, self._ends, self._grades = starts, ends, grades
        # per section: the end of its stretch [m] and the rise [m] (< 0) of the sections after
        # it up to that end (downhill sections only), and the first stretch starting after it
        self._stretch_end = [0.0] * n
        self._rise_after = [0.0] * n
        k = n - 1
        while k >= 0:
            if grades[k] < 0.0:
                end, rise = ends[k], 0.0
                j = k
                while j >= 0 and grades[j] < 0.0:
                    self._stretch_end[j], self._rise_after[j] = end, rise
                    rise += grades[j] * (ends[j] - starts[j])
                    j -= 1
                self.stretches.insert(0, (starts[j + 1], end))
                k = j
            else:
                k -= 1
        #: per stretch: (start [m], end [m], mean grade [-]) of the whole stretch
        self._whole = [(a, b, self._mean(a, b)) for a, b in self.stretches]
        self._next = [0] * n  # index into _whole of the first stretch starting at or after
        i = len(self._whole)
        for k in range(n - 1, -1, -1):
            while i > 0 and self._whole[i - 1][0] >= ends[k]:
                i -= 1
            self._next[k] = i

    def _mean(self, a: float, b: float) -> float:
        """[-] mean design grade between stations ``a`` < ``b`` of one stretch."""
        k = bisect_right(self._starts, a) - 1
        return self._rise(k, a) / (b - a)

    def _rise(self, k: int, s: float) -> float:
        """[m] (< 0) rise from ``s`` on downhill section ``k`` to the end of its stretch."""
        return self._grades[k] * (self._ends[k] - s) + self._rise_after[k]

    def at(self, s: float) -> tuple[float, float, float]:
        """(distance [m], mean grade [-], length [m]) of what remains of the current or next
        downhill stretch for the front axle at station ``s`` (module notes)."""
        starts = self._starts
        if not starts:
            return 0.0, 0.0, 0.0
        k = min(max(bisect_right(starts, s) - 1, 0), len(starts) - 1)
        if self._grades[k] < 0.0 and starts[k] <= s < self._ends[k]:
            end = self._stretch_end[k]
            length = end - s
            grade = min(max(self._rise(k, s) / length, -MAX_GRADE), 0.0)
            return 0.0, grade, length
        i = self._next[k] if s < self._ends[k] else len(self._whole)
        if s < starts[0]:
            i = 0
        if i >= len(self._whole):
            return 0.0, 0.0, 0.0
        a, b, grade = self._whole[i]
        return a - s, min(max(grade, -MAX_GRADE), 0.0), b - a


__all__ = ["DescentAhead"]
