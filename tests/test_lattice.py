"""Uniform level-0 lattices: aperiodic Thue-Morse IDs and periodic IDs."""
import numpy as np
import pytest

from art_core.ids import ThueMorseIDs
from art_core.lattice import cell_ids_np, environment_points, lattice, lattice_np


def test_cells_hold_their_tiles_point(table2, rng):
    X, Y = rng.integers(0, 2**10, 500), rng.integers(0, 2**10, 500)  # exact in float64 to 2^-42
    p = lattice_np(table2, X, Y)
    assert np.all(np.floor(p[:, 0]) == X) and np.all(np.floor(p[:, 1]) == Y)
    ids = ThueMorseIDs(table2.n)
    tid = ids.column_ids(Y) * table2.m + ids.column_ids(X)
    np.testing.assert_allclose(p - np.stack([X, Y], -1), table2.points[tid, 0], rtol=0, atol=1e-9)


def test_periodic_lattice_repeats_the_environment(table2):
    P = table2.period
    X = np.arange(3 * P)
    a = cell_ids_np(table2, X, 5, periodic=True)
    assert np.array_equal(a[:P], a[P:2 * P]) and np.array_equal(a[:P], a[2 * P:])
    env = environment_points(table2)
    assert env.shape == (P * P, 2) and env.min() >= 0 and env.max() < 1


@pytest.mark.parametrize("periodic", [False, True])
def test_drjit_equals_reference(small_table, llvm, rng, periodic):
    X, Y = rng.integers(0, 2**31, 100_000), rng.integers(0, 2**31, 100_000)
    U = llvm.UInt32
    got = lattice(small_table, U(X.astype(np.uint32)), U(Y.astype(np.uint32)), periodic)
    got = np.stack([got.x.numpy(), got.y.numpy()], -1).astype(np.float64)
    ref = lattice_np(small_table, X, Y, periodic)
    # float32 lattice coordinates: compare relative to the coordinate's magnitude
    np.testing.assert_allclose(got, ref, rtol=2.0**-23, atol=2.0**-23)
    # and exactly the same cells
    small = rng.integers(0, 4096, 10_000)
    got = lattice(small_table, U(small.astype(np.uint32)), U(small[::-1].astype(np.uint32)), periodic)
    ref = lattice_np(small_table, small, small[::-1], periodic)
    np.testing.assert_allclose(got.x.numpy(), ref[:, 0], atol=2.0**-12)
    np.testing.assert_allclose(got.y.numpy(), ref[:, 1], atol=2.0**-12)


def test_drjit_aperiodic_ids_for_n21(llvm):
    """The perfect hash of the window values covers the 64 IDs of the paper's n=21."""
    from art_core.lattice import _WindowHash
    ids = ThueMorseIDs(21)
    h = _WindowHash(ids)
    assert np.array_equal(h.lut[ids.values % h.Q], np.arange(ids.m))
