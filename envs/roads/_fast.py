"""Compiled (numba) form of :meth:`Road.contact <truckgym.envs.roads.road.Road.contact>`.

The vehicle asks the road for height, normal and adhesion under its six wheels every physics step
(240 Hz); the numpy path (``Road._locate``, ``_height_sd``, ``_height_normal_at``, ``_theta_sd``,
which stays the readable reference) spends almost all of its ~70 us in numpy's per-call overhead.
This module is the same computation as scalar loops over the points, on the arrays the
:class:`~truckgym.envs.roads.road.Road` precomputes (packed once per road by :func:`tables` and
cached on it):

* station lookup: the 2 m cell hash gives a centreline sample (points off the corridor go back to
  Python once for the road's k-d tree), a first-order projection picks the nearest 0.25 m sample,
  the projection on its osculating circle gives (s, d), and samples next to a curvature jump get
  the three Newton iterations on the exact centreline (the horizontal alignment evaluated here:
  closed forms, the cephes Fresnel integrals of ``scipy.special.fresnel`` and the 24-point
  Gauss-Legendre rule, as in ``alignment._local_xy``);
* the height and its gradient on the merged vertical/cross-slope segment table, verge, roughness
  between the tracks, the normal by the chain rule, theta of the carriageway, verge and zones.

The operations are those of the numpy path in the same order (the Fresnel integrals are
scipy's bit for bit), so results agree to rounding: numpy's SIMD complex product, which rotates
points into a sample's frame, does not round like the plain formula on every machine, and the
24-term Gauss-Legendre sum runs in another order. Measured: a few ulp (z within 2e-14 m, normal
within 5e-15, theta identical); tests/roads/test_fast.py holds them to 1e-12.

numba is a dependency; :data:`AVAILABLE` stays for callers that ask.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.roads.alignment import _FRESNEL_T_MAX, _GL_W, _GL_X
from truckgym.envs.validation import broadcast

AVAILABLE = True  # numba is a dependency: the kernel is always compiled


# ---------------------------------------------------------------- Fresnel integrals (cephes)
# scipy.special.fresnel is cephes ``fresnl`` (scipy's xsf C++ port): rational approximations for
# x^2 < 2.5625 and the auxiliary functions f, g with sin/cos(pi x^2 / 2) by sinpi/cospi beyond.
# Only |x| <= _FRESNEL_T_MAX is ever asked for here (the x > 36974 branch is left out).
# fmt: off
_SN = np.array([-2.99181919401019853726e3, 7.08840045257738576863e5, -6.29741486205862506537e7,
                2.54890880573376359104e9, -4.42979518059697779103e10,
                3.18016297876567817986e11])
_SD = np.array([2.81376268889994315696e2, 4.55847810806532581675e4, 5.17343888770096400730e6,
                4.19320245898111231129e8, 2.24411795645340920940e10,
                6.07366389490084639049e11])  # leading 1 implied (p1evl)
_CN = np.array([-4.98843114573573548651e-8, 9.50428062829859605134e-6,
                -6.45191435683965050962e-4, 1.88843319396703850064e-2,
                -2.05525900955013891793e-1, 9.99999999999999998822e-1])
_CD = np.array([3.99982968972495980367e-12, 9.15439215774657478799e-10,
                1.25001862479598821474e-7, 1.22262789024179030997e-5,
                8.68029542941784300606e-4, 4.12142090722199792936e-2,
                1.00000000000000000118e0])
_FN = np.array([4.21543555043677546506e-1, 1.43407919780758885261e-1,
                1.15220955073585758835e-2, 3.45017939782574027900e-4,
                4.63613749287867322088e-6, 3.05568983790257605827e-8,
                1.02304514164907233465e-10, 1.72010743268161828879e-13,
                1.34283276233062758925e-16, 3.76329711269987889006e-20])
_FD = np.array([7.51586398353378947175e-1, 1.16888925859191382142e-1,
                6.44051526508858611005e-3, 1.55934409164153020873e-4,
                1.84627567348930545870e-6, 1.12699224763999035261e-8,
                3.60140029589371370404e-11, 5.88754533621578410010e-14,
                4.52001434074129701496e-17, 1.25443237090011264384e-20])  # leading 1 implied
_GN = np.array([5.04442073643383265887e-1, 1.97102833525523411709e-1,
                1.87648584092575249293e-2, 6.84079380915393090172e-4,
                1.15138826111884280931e-5, 9.82852443688422223854e-8,
                4.45344415861750144738e-10, 1.08268041139020870318e-12,
                1.37555460633261799868e-15, 8.36354435630677421531e-19,
                1.86958710162783235106e-22])
_GD = np.array([1.47495759925128324529e0, 3.37748989120019970451e-1,
                2.53603741420338795122e-2, 8.14679107184306179049e-4,
                1.27545075667729118702e-5, 1.04314589657571990585e-7,
                4.60680728146520428211e-10, 1.10273215066240270757e-12,
                1.38796531259578871258e-15, 8.39158816283118707363e-19,
                1.86958710162783236342e-22])  # leading 1 implied
# fmt: on


@njit(cache=True)
def _polevl(x, coef):
    ans = coef[0]
    for i in range(1, coef.size):
        ans = ans * x + coef[i]
    return ans


@njit(cache=True)
def _p1evl(x, coef):
    ans = x + coef[0]
    for i in range(1, coef.size):
        ans = ans * x + coef[i]
    return ans


@njit(cache=True)
def _sinpi(x):
    """sin(pi x) as scipy's xsf ``cephes::sinpi`` (x >= 0 here)."""
    r = np.fmod(x, 2.0)
    if r < 0.5:
        return math.sin(math.pi * r)
    if r > 1.5:
        return math.sin(math.pi * (r - 2.0))
    return -math.sin(math.pi * (r - 1.0))


@njit(cache=True)
def _cospi(x):
    """cos(pi x) as scipy's xsf ``cephes::cospi`` (x >= 0 here)."""
    r = np.fmod(x, 2.0)
    if r == 0.5:
        return 0.0
    if r < 1.0:
        return -math.sin(math.pi * (r - 0.5))
    return math.sin(math.pi * (r - 1.5))


@njit(cache=True)
def fresnel(xxa):
    """(S(x), C(x)) as ``scipy.special.fresnel``, for |x| <= 36974."""
    x = abs(xxa)
    x2 = x * x
    if x2 < 2.5625:
        t = x2 * x2
        ss = x * x2 * _polevl(t, _SN) / _p1evl(t, _SD)
        cc = x * _polevl(t, _CN) / _polevl(t, _CD)
    else:
        t = math.pi * x2
        u = 1.0 / (t * t)
        t = 1.0 / t
        f = 1.0 - u * _polevl(u, _FN) / _p1evl(u, _FD)
        g = t * _polevl(u, _GN) / _p1evl(u, _GD)
        c = _cospi(x2 / 2.0)
        s = _sinpi(x2 / 2.0)
        t = math.pi * x
        cc = 0.5 + (f * s - g * c) / t
        ss = 0.5 - (f * c + g * s) / t
    if xxa < 0.0:
        cc = -cc
        ss = -ss
    return ss, cc


# ---------------------------------------------------------------- horizontal alignment
@njit(cache=True)
def _local_xy(k0, c, u):
    """``alignment._local_xy`` for one point."""
    if c == 0.0:
        if k0 == 0.0:
            return u, 0.0
        sn = math.sin(0.5 * k0 * u)
        return math.sin(k0 * u) / k0, 2.0 * (sn * sn) / k0
    a = math.sqrt(abs(c) / math.pi)
    sigma = 1.0 if c > 0.0 else -1.0
    t0 = a * k0 / c
    t1 = a * (u + k0 / c)
    if max(abs(t0), abs(t1)) <= _FRESNEL_T_MAX:
        s1, c1 = fresnel(t1)
        s0, c0 = fresnel(t0)
        dc = c1 - c0
        ds = sigma * (s1 - s0)
        phi0 = k0 * k0 / (2.0 * c)
        cp, sp = math.cos(phi0), math.sin(phi0)
        return (dc * cp + ds * sp) / a, (ds * cp - dc * sp) / a
    sx = 0.0
    sy = 0.0
    hc = 0.5 * c
    for j in range(_GL_X.size):
        ub = u * 0.5 * (_GL_X[j] + 1.0)
        th = k0 * ub + hc * (ub * ub)
        sx += math.cos(th) * _GL_W[j]
        sy += math.sin(th) * _GL_W[j]
    half = 0.5 * u
    return half * sx, half * sy


@njit(cache=True)
def _search_right(a, v):
    """``np.searchsorted(a, v, side="right")``."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) >> 1
        if v < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True)
def _search_left(a, v):
    """``np.searchsorted(a, v, side="left")``."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) >> 1
        if a[mid] < v:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True)
def _evaluate(s, el_s, el):
    """``HorizontalAlignment.evaluate`` for one station: (x, y, heading, curvature)."""
    i = min(max(_search_right(el_s, s) - 1, 0), el_s.size - 1)
    u = s - el_s[i]
    k0, c, h0 = el[i, 0], el[i, 1], el[i, 4]
    dx, dy = _local_xy(k0, c, u)
    ch, sh = math.cos(h0), math.sin(h0)
    x = el[i, 2] + ch * dx - sh * dy
    y = el[i, 3] + sh * dx + ch * dy
    return x, y, h0 + k0 * u + 0.5 * c * u * u, k0 + c * u


@njit(cache=True)
def _refine(x, y, s, el_s, el):
    """``Road._refine`` for one point: Newton iterations for the foot point."""
    for _ in range(3):
        xc, yc, hd, k = _evaluate(s, el_s, el)
        ch, sh = math.cos(hd), math.sin(hd)
        t = (x - xc) * ch + (y - yc) * sh
        n = (y - yc) * ch - (x - xc) * sh
        s = s + t / (1.0 - k * n)
    xc, yc, hd, _ = _evaluate(s, el_s, el)
    return s, (y - yc) * math.cos(hd) - (x - xc) * math.sin(hd)


# ---------------------------------------------------------------- the contact kernel
# columns of the sample table
_SC, _XC, _YC, _ER, _EI, _KS, _KC, _HD, _JUMP = range(9)
# entries of the parameter vector
(
    _P_INV_CELL,
    _P_STRIDE,
    _P_INV_H,
    _P_LAST,
    _P_PAVED,
    _P_VERGE,
    _P_INV_DX,
    _P_NPROF,
    _P_DL,
    _P_DR,
    _P_INV_B,
    _P_TH_BASE,
    _P_TH_VERGE,
) = range(13)


class RoadTables(NamedTuple):
    """The arrays :func:`contact_kernel` reads, packed from a road by :func:`tables`."""

    samp: np.ndarray  # (n, 9) centreline samples: s, x, y, unit tangent, curvatures, heading, jump
    hkeys: np.ndarray  # (h,) sorted 2 m cell keys, the last +inf
    hidx: np.ndarray  # (h,) int64 the cells' centreline samples
    seg_s0: np.ndarray  # (m,) [m] starts of the vertical/cross-slope segments
    seg: np.ndarray  # (m, 5) their height, grade, vertical curve, cross slope and its rate
    prof: np.ndarray  # (p, 4) roughness profiles: left value and step, right value and step
    zones: np.ndarray  # (z, 5) adhesion zones: s range, d range, theta
    el_s: np.ndarray  # (e,) [m] starts of the horizontal alignment's elements
    el: np.ndarray  # (e, 5) the elements: start curvature, its rate, start point, heading
    par: np.ndarray  # (13,) the scalars (the _P_ indices)


@njit(cache=True, error_model="numpy")
def contact_kernel(x, y, guess, t):
    """z, normal (n, 3), theta, first-guess samples and a status for points (x, y) (1-D) on
    the road of the :class:`RoadTables` ``t``.

    ``guess`` holds a first-guess sample per point or is empty (then the cell hash gives it).
    Status: 0 done; -1 a coordinate is not finite (nothing computed); m > 0: m points are off the
    hashed corridor (their guess is -1, nothing computed; call again with the guesses filled).
    """
    samp, hkeys, hidx, seg_s0, seg = t.samp, t.hkeys, t.hidx, t.seg_s0, t.seg
    prof, zones, el_s, el, par = t.prof, t.zones, t.el_s, t.el, t.par
    n = x.size
    z = np.empty(n)
    nrm = np.empty((n, 3))
    theta = np.empty(n)
    i0 = np.empty(n, np.int64)
    for k in range(n):
        if not (math.isfinite(x[k]) and math.isfinite(y[k])):
            return z, nrm, theta, i0, -1
    inv_cell, stride = par[_P_INV_CELL], par[_P_STRIDE]
    if guess.size == n:
        i0[:] = guess
    else:
        miss = 0
        for k in range(n):
            key = np.floor(x[k] * inv_cell) * stride + np.floor(y[k] * inv_cell)
            pos = _search_left(hkeys, key)  # the last key is +inf: pos is valid
            if hkeys[pos] == key:
                i0[k] = hidx[pos]
            else:
                i0[k] = -1
                miss += 1
        if miss:
            return z, nrm, theta, i0, miss
    inv_h, last = par[_P_INV_H], par[_P_LAST]
    paved, verge = par[_P_PAVED], par[_P_VERGE]
    inv_dx, n_prof = par[_P_INV_DX], par[_P_NPROF]
    d_left, d_right, inv_b = par[_P_DL], par[_P_DR], par[_P_INV_B]
    for k in range(n):
        xk, yk = x[k], y[k]
        # ---- station lookup (Road._locate, _project)
        i = i0[k]
        px, py = xk - samp[i, _XC], yk - samp[i, _YC]
        er, ei = samp[i, _ER], samp[i, _EI]
        wr = px * er - py * ei
        wi = px * ei + py * er
        s = samp[i, _SC] + wr / (1.0 - samp[i, _KS] * wi)
        v = np.rint(s * inv_h)
        i = 0 if v < 0.0 else (int(last) if v > last else int(v))
        px, py = xk - samp[i, _XC], yk - samp[i, _YC]
        er, ei = samp[i, _ER], samp[i, _EI]
        t = px * er - py * ei
        nn = px * ei + py * er
        kk = samp[i, _KS]
        a = 1.0 - kk * nn
        b = kk * t
        ds = math.atan2(b, a) / kk
        d = (nn + nn - kk * (nn * nn + t * t)) / (1.0 + math.hypot(a, b))
        s = samp[i, _SC] + ds
        if samp[i, _JUMP] != 0.0:
            s, d = _refine(xk, yk, s, el_s, el)
        # ---- height and gradient (Road._height_sd with grad)
        j = max(_search_right(seg_s0, s) - 1, 0)
        u = s - seg_s0[j]
        z0, g0, hv, c0, c1 = seg[j, 0], seg[j, 1], seg[j, 2], seg[j, 3], seg[j, 4]
        c = c0 + c1 * u
        dp = min(max(d, -paved), paved)
        outside = abs(d) - paved
        zk = z0 + u * (g0 + hv * u) + c * dp
        zk -= verge * max(outside, 0.0)
        ur = s * inv_dx
        ir = min(max(int(ur), 0), int(n_prof) - 2)
        f = min(max(ur - ir, 0.0), 1.0)
        p0, p1, q0, q1 = prof[ir, 0], prof[ir, 1], prof[ir, 2], prof[ir, 3]
        r_left = p0 + f * p1
        r_right = q0 + f * q1
        w = min(max((d - d_right) * inv_b, 0.0), 1.0)
        r_lr = r_left - r_right
        zk += r_right + w * r_lr
        inside = 1.0 if (ur >= 0.0 and ur <= n_prof - 1.0) else 0.0
        z_s = g0 + 2.0 * hv * u + c1 * dp + inside * (q1 + w * (p1 - q1)) * inv_dx
        # on the verge |d| > paved >= 0, so sign(d) is +-1
        z_d = -verge * math.copysign(1.0, d) if outside > 0.0 else c
        between = 1.0 if (d > d_right and d < d_left) else 0.0
        z_d += between * r_lr * inv_b
        # ---- normal (Road._height_normal_at): chain rule at the projection sample
        kc = samp[i, _KC]
        hd = samp[i, _HD] + kc * ds
        ch, sh = math.cos(hd), math.sin(hd)
        z_s /= 1.0 - kc * d
        gx = z_s * ch - z_d * sh
        gy = z_s * sh + z_d * ch
        inv = 1.0 / math.sqrt(1.0 + gx * gx + gy * gy)
        z[k] = zk
        nrm[k, 0] = -gx * inv
        nrm[k, 1] = -gy * inv
        nrm[k, 2] = inv
        # ---- adhesion (Road._theta_sd): later zones win
        th = par[_P_TH_VERGE] if abs(d) > paved else par[_P_TH_BASE]
        for m in range(zones.shape[0]):
            if s >= zones[m, 0] and s < zones[m, 1] and d >= zones[m, 2] and d <= zones[m, 3]:
                th = zones[m, 4]
        theta[k] = th
    return z, nrm, theta, i0, 0


# ---------------------------------------------------------------- tables and the wrapper
_NO_GUESS = np.empty(0, np.int64)


def _build_tables(road) -> RoadTables:
    n = road._sc.size
    jump = np.zeros(n) if road._near_jump is None else road._near_jump.astype(float)
    samp = np.column_stack(
        [
            road._sc,
            road._pc.real,
            road._pc.imag,
            road._ec.real,
            road._ec.imag,
            road._ks,
            road._kc,
            road._hd,
            jump,
        ]
    )
    seg = np.column_stack([road._seg_z0, road._seg_g0, road._seg_v, road._seg_c0, road._seg_c1])
    # profile values and steps per sample; the step column has one entry less (never read there)
    prof = np.zeros((road._n_prof, 4))
    prof[:, 0], prof[:-1, 1] = road._pl, road._dpl
    prof[:, 2], prof[:-1, 3] = road._pr, road._dpr
    zones = np.array(road._zones, dtype=float).reshape(-1, 5)
    al = road.alignment
    el = np.column_stack([al._k0, al._c, al._x0, al._y0, al._h0])
    from truckgym.envs.roads.road import _KEY_STRIDE

    par = np.zeros(13)
    par[_P_INV_CELL], par[_P_STRIDE] = road._inv_cell, _KEY_STRIDE
    par[_P_INV_H], par[_P_LAST] = road._inv_h, road._last
    par[_P_PAVED], par[_P_VERGE] = road._paved, road._verge_slope
    par[_P_INV_DX], par[_P_NPROF] = road._inv_dx, road._n_prof
    par[_P_DL], par[_P_DR], par[_P_INV_B] = road._d_left, road._d_right, road._inv_b
    par[_P_TH_BASE], par[_P_TH_VERGE] = road._theta_base, road._theta_verge
    arrays = (
        samp,
        road._hash_keys,
        road._hash_idx.astype(np.int64),
        road._seg_s0,
        seg,
        prof,
        zones,
        al.starts,
        el,
        par,
    )
    return RoadTables(*(np.ascontiguousarray(a) for a in arrays))


def empty_tables() -> RoadTables:
    """Stand-in tables of the right kinds (no road), for a compiled step on another ground."""
    e1 = np.zeros(0)
    return RoadTables(
        np.zeros((0, 9)),
        e1,
        np.zeros(0, np.int64),
        e1,
        np.zeros((0, 5)),
        np.zeros((0, 4)),
        np.zeros((0, 5)),
        e1,
        np.zeros((0, 5)),
        np.zeros(13),
    )


def tables(road) -> RoadTables:
    """The kernel's arrays for ``road`` (built on first use and cached on the road)."""
    t = road.__dict__.get("_fast_tables")
    if t is None:
        t = road._fast_tables = _build_tables(road)
    return t


def contact(road, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``road.contact(x, y)`` through the kernel: z, normal ``(..., 3)``, theta."""
    t = road.__dict__.get("_fast_tables") or tables(road)
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.shape != y.shape:
        x, y = broadcast({"x": x, "y": y})
    shape = x.shape
    xr, yr = x.ravel(), y.ravel()
    if not (xr.flags.writeable and yr.flags.writeable):  # one compiled signature is enough
        xr, yr = xr.copy(), yr.copy()
    z, normal, theta, i0, status = contact_kernel(xr, yr, _NO_GUESS, t)
    if status != 0:
        if status < 0:
            road._xy(x, y)  # raises the ValueError naming the argument
        miss = i0 < 0  # off the corridor: nearest centreline sample
        i0[miss] = road._tree.query(np.column_stack([xr[miss], yr[miss]]))[1]
        z, normal, theta, _, _ = contact_kernel(xr, yr, i0, t)
    return z.reshape(shape), normal.reshape(*shape, 3), theta.reshape(shape)


__all__ = [
    "AVAILABLE",
    "RoadTables",
    "contact",
    "contact_kernel",
    "empty_tables",
    "fresnel",
    "tables",
]
