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

:data:`FIELDS` gives the kind of each field of each table, in order: ``f`` a float, ``i`` an
integer, ``fN`` / ``iN`` an N-dimensional float64 / int64 array, or a table class for a nested
table; a table's fields take one row of the shape table each, depth first. The compiled reader
(:func:`_unpack`) is generated from it, so that it cannot drift from the packer.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from truckgym.envs.roads._fast import RoadTables
from truckgym.envs.tires._fast import DistributedTables, LuGreTables, LumpedTables
from truckgym.envs.tires._fast_mf import MagicFormulaTables
from truckgym.envs.vehicle._step import (
    CarrierTables,
    GroundTables,
    TireTables,
    Workspace,
    tire_step,
)
from truckgym.envs.vehicle.suspension import SuspensionTables

#: the kinds of the fields of each table (module docstring)
FIELDS = {
    RoadTables: "f2 f1 i1 f1 f2 f2 f2 f1 f2 f1",
    GroundTables: ("i", RoadTables, "f1"),
    LuGreTables: "f1 f1 f f f1 f1 f1",
    DistributedTables: (LuGreTables, "f1 f1 i1 f2 f f2"),
    LumpedTables: (LuGreTables, "f1 i1 f1 f f2"),
    MagicFormulaTables: "f1 f f f f f f",
    TireTables: ("i", DistributedTables, LumpedTables, MagicFormulaTables),
    SuspensionTables: "f2 f1 f1 f1 f2 f1 f1 f1 f2 f1 f1 i f f f",
    CarrierTables: "i1 f2 i f1 f1 f1 f1",
    Workspace: "f1 f1 f2 f2 f1",
}
#: the packed step's tables, in the order :func:`tire_step_packed` passes them on: a table
#: class, or the kind of a single value
SIGNATURE = {
    "ground": GroundTables,
    "tire": TireTables,
    "par": "f1",
    "offsets": "f1",
    "susp": SuspensionTables,
    "carriers": CarrierTables,
    "work": Workspace,
}


def _field_kinds(cls) -> list:
    """One entry per field of ``cls``: its kind, or the class of a nested table."""
    out = []
    for part in FIELDS[cls] if isinstance(FIELDS[cls], tuple) else (FIELDS[cls],):
        out.extend(part.split() if isinstance(part, str) else [part])
    if len(out) != len(cls._fields):
        raise ImportError(f"FIELDS[{cls.__name__}] has {len(out)} kinds for {cls._fields}")
    return out


_KINDS = {cls: _field_kinds(cls) for cls in FIELDS}


def _rows(entry) -> int:
    """How many rows of the shape table a table (or a single value) takes."""
    if isinstance(entry, str):
        return 1
    return sum(_rows(k) for k in _KINDS[entry])


class Packed(NamedTuple):
    """The packed tables: float and integer buffers and, per field, (offset, shape...)."""

    fbuf: np.ndarray  # float64 (n,)
    ibuf: np.ndarray  # int64 (m,)
    spec: np.ndarray  # int64 (n_fields, 4): offset into its buffer, then up to 3 extents


def _leaves(name: str, entry, value):
    """(kind, value) of every field of ``value``, a table ``entry`` or one value, depth first."""
    if isinstance(entry, str):
        yield entry, value
        return
    if not isinstance(value, entry):
        raise ValueError(f"{name} must be a {entry.__name__}, got {type(value).__name__}")
    for kind, v in zip(_KINDS[entry], value, strict=True):
        yield from _leaves(name, kind, v)


def pack(**tables) -> Packed:
    """Pack the named tables (keyword names and order of :data:`SIGNATURE`)."""
    if list(tables) != list(SIGNATURE):
        raise ValueError(f"tables must be {list(SIGNATURE)} in that order, got {list(tables)}")
    floats: list[np.ndarray] = []
    ints: list[np.ndarray] = []
    spec = []
    n_f = n_i = 0
    for name, value in tables.items():
        for kind, v in _leaves(name, SIGNATURE[name], value):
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


def _view(packed: Packed, entry, k: int):
    """The table (or single value) ``entry`` from row ``k`` of the shape table on."""
    if not isinstance(entry, str):
        fields = []
        for kind in _KINDS[entry]:
            fields.append(_view(packed, kind, k))
            k += _rows(kind)
        return entry(*fields)
    o, *shape = packed.spec[k]
    buf = packed.fbuf if entry[0] == "f" else packed.ibuf
    ndim = int(entry[1:]) if len(entry) > 1 else 0
    if ndim == 0:
        return buf[o].item()
    shape = tuple(int(s) for s in shape[:ndim])
    return buf[o : o + int(np.prod(shape))].reshape(shape)


def views(packed: Packed, name: str):
    """The table ``name`` as numpy views into the packed buffers (writes go to the buffers)."""
    k = 0
    for key, entry in SIGNATURE.items():
        if key == name:
            return _view(packed, entry, k)
        k += _rows(entry)
    raise KeyError(name)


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


#: the compiled read of one field of each kind, from row {k} of the shape table
_READ = {
    "f": "_fs(fb, sp, {k})",
    "i": "_is(ib, sp, {k})",
    "f1": "_a1(fb, sp, {k})",
    "i1": "_a1(ib, sp, {k})",
    "f2": "_a2(fb, sp, {k})",
}


def _read_code(entry, k: int, names: dict) -> str:
    """The expression that reads ``entry`` from row ``k`` on (the classes it names go into
    ``names``)."""
    if isinstance(entry, str):
        return _READ[entry].format(k=k)
    names[entry.__name__] = entry
    args = []
    for kind in _KINDS[entry]:
        args.append(_read_code(kind, k, names))
        k += _rows(kind)
    return f"{entry.__name__}({', '.join(args)})"


def _tables(fb, ib, sp):
    """The tables of :data:`SIGNATURE` as views into the buffers; compiled code only (its
    implementation is generated from :data:`FIELDS` when numba compiles a call)."""
    raise NotImplementedError("_tables runs in compiled code only")


@overload(_tables, inline="always")
def _tables_compiled(fb, ib, sp):
    names = {"_fs": _fs, "_is": _is, "_a1": _a1, "_a2": _a2}
    reads, k = [], 0
    for entry in SIGNATURE.values():
        reads.append(_read_code(entry, k, names))
        k += _rows(entry)
    source = f"def impl(fb, ib, sp):\n    return ({', '.join(reads)},)\n"
    exec(source, names)  # generated from FIELDS above: no outside input
    return names["impl"]


@njit(cache=True)
def _unpack(fb, ib, sp):
    """The tables of :data:`SIGNATURE`, as views into the buffers (same order)."""
    return _tables(fb, ib, sp)


@njit(cache=True)
def tire_step_packed(flat, steer_left, steer_right, io, n_iter, fb, ib, sp):
    """:func:`truckgym.envs.vehicle._step.tire_step` on the packed tables; its status."""
    ground, tire, par, offsets, susp, carriers, work = _tables(fb, ib, sp)
    return tire_step(
        flat, steer_left, steer_right, io, ground, tire, n_iter, par, offsets, susp, carriers, work
    )


__all__ = ["FIELDS", "SIGNATURE", "Packed", "pack", "tire_step_packed", "views"]
