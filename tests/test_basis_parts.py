"""ModalBasis split into modes, RotatingOperators and RoadLinearisation (issue #11).

Mode selection and storage are derived from the dataclass fields (their mode-axis metadata),
so these tests check them field by field against explicit indexing (exact: tolerance 0,
analytic) and on a toy dataclass that no hand-written list could know about.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from tyremodal.solver.eigen.fields import (
    MODE_COLUMNS,
    MODE_PAIRS,
    MODES,
    dataclass_from_arrays,
    dataclass_to_arrays,
    select_modes,
)
from tyremodal.solver.eigen.modes import ModalBasis, RoadLinearisation, RotatingOperators
from tyremodal.solver.pipeline import modal_basis


@pytest.fixture(scope="module")
def loaded() -> ModalBasis:
    return modal_basis("tyre-ring", n_modes=12, load=3000.0)


def _assert_same(a, b) -> None:
    """Field-by-field equality, recursing into the parts (exact)."""
    assert type(a) is type(b)
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "info":
            continue
        if dataclasses.is_dataclass(x):
            _assert_same(x, y)
        elif isinstance(x, np.ndarray):
            assert isinstance(y, np.ndarray) and x.dtype == y.dtype, f.name
            assert_array_equal(x, y, err_msg=f.name)
        else:
            assert type(x) is type(y) and x == y, f.name


def test_parts_are_typed_and_frozen(loaded):
    ops, road = loaded.rotating, loaded.road
    assert isinstance(ops, RotatingOperators) and isinstance(road, RoadLinearisation)
    m, dim = loaded.nmodes, loaded.dim
    for name in ("hub_stiffness", "hub_mass", "hub_convective", "hub_w"):
        assert getattr(ops, name).shape == (dim, m)
    assert ops.convective.shape == ops.convective2.shape == ops.centrifugal.shape == (m, m)
    assert road.rolling_load.shape == (4, m)
    assert road.nodes.shape == road.springs.shape == road.bed.shape == road.penetration.shape
    with pytest.raises(dataclasses.FrozenInstanceError):
        ops.spin = None
    with pytest.raises(dataclasses.FrozenInstanceError):
        road.springs = None


def test_select_indexes_every_modal_field(loaded):
    idx = np.array([5, 0, 9, 2])
    sub = loaded.select(idx)
    ix = np.ix_(idx, idx)
    ops, sops = loaded.rotating, sub.rotating
    for name in ("spin", "convective", "convective2", "centrifugal"):
        assert_array_equal(getattr(sops, name), getattr(ops, name)[ix], err_msg=name)
    for name in ("hub_stiffness", "hub_mass", "hub_convective", "hub_w"):
        assert_array_equal(getattr(sops, name), getattr(ops, name)[:, idx], err_msg=name)
    assert sops.state_speed == ops.state_speed and sops.spin_range == ops.spin_range
    assert_array_equal(sub.road.rolling_load, loaded.road.rolling_load[:, idx])
    assert_array_equal(sub.road.nodes, loaded.road.nodes)  # per candidate, not per mode
    assert_array_equal(sub.road.springs, loaded.road.springs)
    assert_array_equal(sub.shapes, loaded.shapes[:, idx])
    assert_array_equal(sub.omega, loaded.omega[idx])
    assert sub.direction == tuple(loaded.direction[i] for i in idx)
    assert_array_equal(sub.coords, loaded.coords)
    assert (sub.load, sub.deflection, sub.road_height) == (
        loaded.load,
        loaded.deflection,
        loaded.road_height,
    )
    mask = np.zeros(loaded.nmodes, dtype=bool)
    mask[idx] = True
    assert_array_equal(loaded.select(mask).rotating.hub_w, ops.hub_w[:, np.sort(idx)])


def test_arrays_round_trip_every_field(loaded):
    stored = loaded.arrays()
    assert "rotating.hub_stiffness" in stored and "road.rolling_load" in stored
    assert "info" not in stored
    again = ModalBasis.from_arrays(stored, info={"x": 1})
    _assert_same(loaded, again)
    assert again.info == {"x": 1}


def _toy_basis(m: int = 3) -> ModalBasis:
    return ModalBasis(
        model="toy",
        omega=np.arange(m, dtype=float),
        shapes=np.eye(2 * m)[:, :m],
        coords=np.zeros((m, 2)),
        free_dofs=np.arange(2 * m),
        n=np.arange(m),
        direction=("radial",) * m,
        rigid=np.zeros(m, dtype=bool),
        tread_nodes=np.arange(m),
        tread_beta=np.linspace(0, 2 * np.pi, m, endpoint=False),
    )


def test_a_basis_without_parts_round_trips_without_them():
    b = _toy_basis()
    again = ModalBasis.from_arrays(b.arrays())
    assert again.rotating is None and again.road is None
    _assert_same(b, again)
    assert_array_equal(b.road_stiffness(), np.zeros((3, 3)))
    with_spin = dataclasses.replace(b, rotating=RotatingOperators(spin=np.ones((3, 3))))
    back = ModalBasis.from_arrays(with_spin.arrays())
    assert back.rotating.convective is None and back.rotating.hub_w is None
    _assert_same(with_spin, back)


def test_a_missing_required_field_is_an_error():
    stored = _toy_basis().arrays()
    del stored["shapes"]
    with pytest.raises(TypeError):
        ModalBasis.from_arrays(stored)


@dataclass(frozen=True)
class _Inner:
    pair: np.ndarray = field(metadata=MODE_PAIRS)
    tag: str = "inner"


@dataclass(frozen=True)
class _Outer:
    values: np.ndarray = field(metadata=MODES)
    columns: np.ndarray = field(metadata=MODE_COLUMNS)
    shared: np.ndarray
    scale: float = 1.0
    flag: bool = False
    inner: _Inner | None = None


def test_selection_and_storage_come_from_the_fields():
    """A dataclass the storage has never seen: everything follows from its fields."""
    m = 4
    obj = _Outer(
        values=np.arange(m) * 1.5,
        columns=np.arange(2 * m).reshape(2, m),
        shared=np.arange(7),
        scale=2.5,
        flag=True,
        inner=_Inner(pair=np.arange(m * m).reshape(m, m)),
    )
    idx = np.array([3, 1])
    sub = select_modes(obj, idx)
    assert_array_equal(sub.values, obj.values[idx])
    assert_array_equal(sub.columns, obj.columns[:, idx])
    assert_array_equal(sub.inner.pair, obj.inner.pair[np.ix_(idx, idx)])
    assert sub.shared is obj.shared and sub.scale == 2.5 and sub.inner.tag == "inner"
    stored = dataclass_to_arrays(obj)
    assert set(stored) == {
        "values",
        "columns",
        "shared",
        "scale",
        "flag",
        "inner.pair",
        "inner.tag",
    }
    _assert_same(obj, dataclass_from_arrays(_Outer, stored))
    bare = dataclasses.replace(obj, inner=None)
    assert dataclass_from_arrays(_Outer, dataclass_to_arrays(bare)).inner is None
