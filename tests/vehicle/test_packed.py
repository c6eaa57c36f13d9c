"""The fused step's packed tables: the same values, and the same step, as the named tables,
for each tire model with a compiled kernel."""

import numpy as np
import pybullet as pb
import pytest
from numba import njit

from truckgym.envs.roads import Road, straight_grade
from truckgym.envs.vehicle import _packed, _step
from truckgym.envs.vehicle.vehicle import Controls, Vehicle


@njit
def _unpacked(fb, ib, sp):
    return _packed._unpack(fb, ib, sp)


@pytest.fixture(scope="module", params=["lugre", "lugre_lumped", "magic_formula"])
def vehicle(request):
    road = Road.build(straight_grade(600.0, 0.04, "C"), np.random.default_rng(0))
    cid = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    v = Vehicle(cid, road, tire_model=request.param)
    assert v.truck.fused is not None
    pos, yaw = road.pose(50.0)
    v.reset(pos, yaw, 15.0)
    yield v
    pb.disconnect(physicsClientId=cid)


def _named(f, t):
    tt = f.tire_tables
    assert tt.kind == t.wheels.kernel_kind
    assert tt[1 + tt.kind] is t.wheels.kernel_tables  # the model's own; stand-ins for the others
    return (
        f.ground,
        tt,
        f.par,
        t.envelope_offsets,
        t.suspension.tables,
        f.carriers,
        f.work,
    )


def _leaves(value):
    """The fields of a (nested) table, depth first."""
    if hasattr(value, "_fields"):
        for v in value:
            yield from _leaves(v)
    else:
        yield value


def test_every_field_comes_back_with_its_value_shape_and_type(vehicle):
    f, t = vehicle.truck.fused, vehicle.truck
    back = _unpacked(*f._packed)
    for name, orig, got in zip(_packed.SIGNATURE, _named(f, t), back, strict=True):
        assert type(orig) is type(got) or not hasattr(orig, "_fields"), name
        fields_o, fields_g = list(_leaves(orig)), list(_leaves(got))
        assert len(fields_o) == len(fields_g), name
        for k, (a, b) in enumerate(zip(fields_o, fields_g, strict=True)):
            a, b = np.asarray(a), np.asarray(b)
            assert a.shape == b.shape and a.dtype == b.dtype, (name, k, a.shape, b.shape)
            np.testing.assert_array_equal(a, b, err_msg=f"{name} field {k}")
    named = dict(zip(_packed.SIGNATURE, _named(f, t), strict=True))
    for name in ("ground", "tire", "susp", "work"):  # the Python views: the same tables
        view = _packed.views(f._packed, name)
        assert type(view) is type(named[name])
        for a, b in zip(_leaves(view), _leaves(named[name]), strict=True):
            np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=name)


def test_the_work_views_share_the_kernels_memory(vehicle):
    f = vehicle.truck.fused
    *_, work = _unpacked(*f._packed)
    vehicle.step(Controls(brake=0.1))
    np.testing.assert_array_equal(f.work.wrench, work.wrench)  # a view, not a copy
    assert np.shares_memory(f.work.gen, f._packed.fbuf)
    assert np.abs(f.work.wrench).sum() > 0.0  # the step wrote its wrenches there


def test_the_packed_step_equals_the_named_step_bit_for_bit(vehicle):
    """Two copies of the wheel state, one advanced by each call form, from the same state."""
    f, t = vehicle.truck.fused, vehicle.truck
    ws = t.wheels
    flat = t.state()
    n = len(ws.omega)
    drive, brake, extra = np.full(n, 300.0), np.full(n, 2000.0), np.zeros(n)
    outs = []
    for packed in (True, False):
        omega, z, spin = ws.omega.copy(), f.bristles().copy(), t.spin_angle.copy()
        rec = np.empty((_step.N_RECORD, n))
        io = _step.WheelIO(drive, brake, extra, omega, z, spin, rec)
        if packed:
            status = _packed.tire_step_packed(flat, 0.01, 0.012, io, ws.n_iter, *f._packed)
            gen = f.work.gen.copy()
        else:
            named = _named(f, t)
            work = _step.Workspace(*(np.zeros_like(a) for a in named[-1]))
            status = _step.tire_step(
                flat, 0.01, 0.012, io, f.ground, f.tire_tables, ws.n_iter, *named[2:-1], work
            )
            gen = work.gen.copy()
        assert status == 0
        outs.append((rec, omega, z, gen))
    for a, b in zip(*outs, strict=True):
        np.testing.assert_array_equal(a, b)


def test_a_field_of_the_wrong_kind_or_a_wrong_table_is_refused(vehicle):
    f, t = vehicle.truck.fused, vehicle.truck
    tables = dict(zip(_packed.SIGNATURE, _named(f, t), strict=True))
    _packed.pack(**tables)  # the real tables pack
    with pytest.raises(ValueError, match="par: a field of kind f1 got int64"):
        _packed.pack(**{**tables, "par": np.zeros(9, dtype=np.int64)})
    with pytest.raises(ValueError, match="ground must be a GroundTables"):
        _packed.pack(**{**tables, "ground": tuple(tables["ground"])})
    with pytest.raises(ValueError, match="tables must be"):
        _packed.pack(**dict(reversed(tables.items())))
