"""The fused step's constant tables, packed into one float64 and one int64 buffer.

Numba unboxes every array of every argument on every call from Python (it checks the array
and wraps it in a reference-counted descriptor), and the fused step's named tables hold about
fifty arrays: their unboxing cost more than the step's arithmetic. :func:`pack` copies the
tables once, when the backend is built, into two flat buffers and a shape table;
:func:`tire_step_packed` views them back, inside the compiled code, as the same named tuples
and calls :func:`truckgym.envs.vehicle._step.tire_step` with them. The values, and so every
result, are the same bit for bit; a call from Python unboxes three buffers instead of the
tables. The scratch arrays (``Workspace``) live in the float buffer too: :func:`views` gives
Python the same memory as numpy views.

Each table's fields have a fixed kind, written in :data:`SIGNATURE` in the order
:func:`_unpack` reads them: ``f`` a float, ``i`` an integer, ``fN`` / ``iN`` an N-dimensional
float64 / int64 array.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.tires._fast import DistributedTables, LumpedTables
from truckgym.envs.tires._fast_mf import MagicFormulaTables
from truckgym.envs.vehicle._step import (
    CarrierTables,
    GroundTables,
    TireTables,
    Workspace,
    tire_step,
)
from truckgym.envs.vehicle.suspension import SuspensionTables

#: the kinds of the fields of each table, in the order the packed step reads them
SIGNATURE = {
    "ground": (GroundTables, "i f2 f1 i1 f1 f2 f2 f2 f1 f2 f1"),
    "tire_kind": (None, "i"),
    "tire": (DistributedTables, "f1 f1 f f f1 f1 f1 f1 f1 i1 f2 f f2"),
    "lumped": (LumpedTables, "f1 f1 f f f1 f1 f1 f1 i1 f1 f f2"),
    "mf": (MagicFormulaTables, "f1 f f f f f f"),
    "par": (None, "f1"),
    "offsets": (None, "f1"),
    "susp": (SuspensionTables, "f2 f1 f1 f1 f2 f1 f1 f1 f2 f1 f1 i f f f"),
    "carriers": (CarrierTables, "i1 f2 i f1 f1 f1 f1"),
    "work": (Workspace, "f1 f1 f2 f2 f1"),
}


class Packed(NamedTuple):
    """The packed tables: float and integer buffers and, per field, (offset, shape...)."""

    fbuf: np.ndarray  # float64 (n,)
    ibuf: np.ndarray  # int64 (m,)
    spec: np.ndarray  # int64 (n_fields, 4): offset into its buffer, then up to 3 extents


def _fields(name: str, value) -> list:
    cls, sig = SIGNATURE[name]
    kinds = sig.split()
    values = [value] if cls is None else list(value)
    if cls is not None and not isinstance(value, cls):
        raise ValueError(f"{name} must be a {cls.__name__}, got {type(value).__name__}")
    if len(values) != len(kinds):
        raise ValueError(f"{name}: {len(values)} fields, the signature has {len(kinds)}")
    return list(zip(kinds, values, strict=True))


def pack(**tables) -> Packed:
    """Pack the named tables (keyword names and order of :data:`SIGNATURE`)."""
    if list(tables) != list(SIGNATURE):
        raise ValueError(f"tables must be {list(SIGNATURE)} in that order, got {list(tables)}")
    floats: list[np.ndarray] = []
    ints: list[np.ndarray] = []
    spec = []
    n_f = n_i = 0
    for name, value in tables.items():
        for kind, v in _fields(name, value):
            dtype = np.float64 if kind[0] == "f" else np.int64
            a = np.asarray(v)
            ndim = int(kind[1:]) if len(kind) > 1 else 0
            if a.ndim != ndim or (ndim and a.dtype != dtype):
                raise ValueError(
                    f"{name}: a field of kind {kind} got {a.dtype} with shape {a.shape}"
                )
            flat = np.ascontiguousarray(a, dtype=dtype).ravel()
            shape = list(a.shape) + [0] * (3 - a.ndim)
            if kind[0] == "f":
                spec.append([n_f, *shape])
                floats.append(flat)
                n_f += flat.size
            else:
                spec.append([n_i, *shape])
                ints.append(flat)
                n_i += flat.size
    fbuf = np.concatenate(floats) if floats else np.zeros(0)
    ibuf = np.concatenate(ints) if ints else np.zeros(0, np.int64)
    return Packed(fbuf, ibuf, np.array(spec, dtype=np.int64))


def views(packed: Packed, name: str):
    """The table ``name`` as numpy views into the packed buffers (writes go to the buffers)."""
    k = 0
    for key in SIGNATURE:
        n = len(SIGNATURE[key][1].split())
        if key == name:
            break
        k += n
    cls, sig = SIGNATURE[name]
    out = []
    for kind in sig.split():
        o, *shape = packed.spec[k]
        buf = packed.fbuf if kind[0] == "f" else packed.ibuf
        ndim = int(kind[1:]) if len(kind) > 1 else 0
        if ndim == 0:
            out.append(buf[o].item())
        else:
            shape = tuple(int(s) for s in shape[:ndim])
            out.append(buf[o : o + int(np.prod(shape))].reshape(shape))
        k += 1
    return out[0] if cls is None else cls(*out)


@njit(cache=True)
def _fs(fb, sp, k):
    return fb[sp[k, 0]]


@njit(cache=True)
def _is(ib, sp, k):
    return ib[sp[k, 0]]


@njit(cache=True)
def _a1(buf, sp, k):
    o = sp[k, 0]
    return buf[o : o + sp[k, 1]]


@njit(cache=True)
def _a2(buf, sp, k):
    o = sp[k, 0]
    return buf[o : o + sp[k, 1] * sp[k, 2]].reshape((sp[k, 1], sp[k, 2]))


def _starts() -> tuple[int, ...]:
    """The index of each table's first field in the spec (order of :data:`SIGNATURE`)."""
    out, k = [], 0
    for _cls, sig in SIGNATURE.values():
        out.append(k)
        k += len(sig.split())
    return tuple(out)


# compile-time constants of _unpack
(_GROUND, _KIND, _TIRE, _LUMPED, _MF, _PAR, _OFFSETS, _SUSP, _CARRIERS, _WORK) = _starts()
if tuple(SIGNATURE) != (
    "ground",
    "tire_kind",
    "tire",
    "lumped",
    "mf",
    "par",
    "offsets",
    "susp",
    "carriers",
    "work",
):
    raise ImportError("_packed._unpack does not follow SIGNATURE")


@njit(cache=True)
def _unpack(fb, ib, sp):
    """The tables of :data:`SIGNATURE`, as views into the buffers (same order)."""
    g = _GROUND
    ground = GroundTables(
        _is(ib, sp, g),
        _a2(fb, sp, g + 1),
        _a1(fb, sp, g + 2),
        _a1(ib, sp, g + 3),
        _a1(fb, sp, g + 4),
        _a2(fb, sp, g + 5),
        _a2(fb, sp, g + 6),
        _a2(fb, sp, g + 7),
        _a1(fb, sp, g + 8),
        _a2(fb, sp, g + 9),
        _a1(fb, sp, g + 10),
    )
    kind = _is(ib, sp, _KIND)
    t = _TIRE
    tire = DistributedTables(
        _a1(fb, sp, t),
        _a1(fb, sp, t + 1),
        _fs(fb, sp, t + 2),
        _fs(fb, sp, t + 3),
        _a1(fb, sp, t + 4),
        _a1(fb, sp, t + 5),
        _a1(fb, sp, t + 6),
        _a1(fb, sp, t + 7),
        _a1(fb, sp, t + 8),
        _a1(ib, sp, t + 9),
        _a2(fb, sp, t + 10),
        _fs(fb, sp, t + 11),
        _a2(fb, sp, t + 12),
    )
    u = _LUMPED
    lumped = LumpedTables(
        _a1(fb, sp, u),
        _a1(fb, sp, u + 1),
        _fs(fb, sp, u + 2),
        _fs(fb, sp, u + 3),
        _a1(fb, sp, u + 4),
        _a1(fb, sp, u + 5),
        _a1(fb, sp, u + 6),
        _a1(fb, sp, u + 7),
        _a1(ib, sp, u + 8),
        _a1(fb, sp, u + 9),
        _fs(fb, sp, u + 10),
        _a2(fb, sp, u + 11),
    )
    m = _MF
    mf = MagicFormulaTables(
        _a1(fb, sp, m),
        _fs(fb, sp, m + 1),
        _fs(fb, sp, m + 2),
        _fs(fb, sp, m + 3),
        _fs(fb, sp, m + 4),
        _fs(fb, sp, m + 5),
        _fs(fb, sp, m + 6),
    )
    par = _a1(fb, sp, _PAR)
    offsets = _a1(fb, sp, _OFFSETS)
    s = _SUSP
    susp = SuspensionTables(
        _a2(fb, sp, s),
        _a1(fb, sp, s + 1),
        _a1(fb, sp, s + 2),
        _a1(fb, sp, s + 3),
        _a2(fb, sp, s + 4),
        _a1(fb, sp, s + 5),
        _a1(fb, sp, s + 6),
        _a1(fb, sp, s + 7),
        _a2(fb, sp, s + 8),
        _a1(fb, sp, s + 9),
        _a1(fb, sp, s + 10),
        _is(ib, sp, s + 11),
        _fs(fb, sp, s + 12),
        _fs(fb, sp, s + 13),
        _fs(fb, sp, s + 14),
    )
    c = _CARRIERS
    carriers = CarrierTables(
        _a1(ib, sp, c),
        _a2(fb, sp, c + 1),
        _is(ib, sp, c + 2),
        _a1(fb, sp, c + 3),
        _a1(fb, sp, c + 4),
        _a1(fb, sp, c + 5),
        _a1(fb, sp, c + 6),
    )
    w = _WORK
    work = Workspace(
        _a1(fb, sp, w),
        _a1(fb, sp, w + 1),
        _a2(fb, sp, w + 2),
        _a2(fb, sp, w + 3),
        _a1(fb, sp, w + 4),
    )
    return ground, kind, tire, lumped, mf, par, offsets, susp, carriers, work


@njit(cache=True)
def tire_step_packed(flat, steer_left, steer_right, io, n_iter, fb, ib, sp):
    """:func:`truckgym.envs.vehicle._step.tire_step` on the packed tables; its status."""
    ground, kind, tire, lumped, mf, par, offsets, susp, carriers, work = _unpack(fb, ib, sp)
    tires = TireTables(kind, tire, lumped, mf)
    return tire_step(
        flat, steer_left, steer_right, io, ground, tires, n_iter, par, offsets, susp, carriers, work
    )


__all__ = ["SIGNATURE", "Packed", "pack", "tire_step_packed", "views"]
