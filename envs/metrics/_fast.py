"""Compiled (numba) kernel of the streaming comfort meter: three weighting filters and the
running statistics of :class:`truckgym.envs.metrics.iso2631.ComfortMeter` in one call.

The environment feeds the meter one control step of seat samples at a time (24 at 240 Hz and
10 Hz control); through ``scipy.signal.sosfilt`` and numpy window bookkeeping that cost about
300 us per call whatever the length, more than the rest of the environment. The recursion is
the same direct-form-II-transposed one as ``sosfilt`` (and :meth:`WeightingFilter.step`), so
the weighted signal equals :func:`~truckgym.envs.metrics.iso2631.weighted` to rounding (tested).
"""

from __future__ import annotations

from numba import njit

#: columns of the per-axis float state
X0, HAVE_X0, SUM2, SUM4, PEAK, WSUM, MAX_WSUM = range(7)
N_STATE = 7


@njit(cache=True)
def meter_chunk(x, sos, z, state, ring, ring_pos, out):
    """Weight and accumulate a chunk of samples.

    ``x`` (3, n) [m/s^2] raw seat samples; ``sos`` (3, n_sections, 6) the filters (axes with
    fewer sections padded with the identity section 1 0 0 1 0 0); ``z`` (3, n_sections, 2)
    filter states; ``state`` (3, N_STATE) the rest value (first sample) and the running sums;
    ``ring`` (3, window) the squared weighted values of the last ``window`` samples, written
    at ``ring_pos[0]`` (shared by the axes). Fills ``out`` (3, n) with the weighted samples.
    Once per window the running window sum is recomputed from the ring, so the rounding of the
    add/subtract update never builds up.
    """
    n = x.shape[1]
    n_sec = sos.shape[1]
    window = ring.shape[1]
    for a in range(3):
        if n > 0 and state[a, HAVE_X0] == 0.0:
            state[a, X0] = x[a, 0]
            state[a, HAVE_X0] = 1.0
    pos0 = ring_pos[0]
    for a in range(3):
        x0 = state[a, X0]
        s2, s4, peak = state[a, SUM2], state[a, SUM4], state[a, PEAK]
        wsum, max_wsum = state[a, WSUM], state[a, MAX_WSUM]
        pos = pos0
        for k in range(n):
            v = x[a, k] - x0
            for j in range(n_sec):
                b0, b1, b2 = sos[a, j, 0], sos[a, j, 1], sos[a, j, 2]
                a1, a2 = sos[a, j, 4], sos[a, j, 5]
                y = b0 * v + z[a, j, 0]
                z[a, j, 0] = b1 * v - a1 * y + z[a, j, 1]
                z[a, j, 1] = b2 * v - a2 * y
                v = y
            out[a, k] = v
            sq = v * v
            s2 += sq
            s4 += sq * sq
            if abs(v) > peak:
                peak = abs(v)
            wsum += sq - ring[a, pos]
            ring[a, pos] = sq
            pos += 1
            if pos == window:
                pos = 0
                wsum = 0.0
                for m in range(window):
                    wsum += ring[a, m]
            if wsum > max_wsum:
                max_wsum = wsum
        state[a, SUM2], state[a, SUM4], state[a, PEAK] = s2, s4, peak
        state[a, WSUM], state[a, MAX_WSUM] = wsum, max_wsum
        if a == 2:
            ring_pos[0] = pos
