"""Thue-Morse tile IDs against the paper's Table 1 and §3/§4.1."""
import numpy as np
import pytest

from art_core.ids import ThueMorseIDs, periodic_environment, thue_morse

TABLE1 = ["01101", "11010", "10100", "01001", "10011", "00110",
          "01100", "11001", "10010", "00101", "01011", "10110"]
CHILDREN = "A:EF B:GH C:IJ D:KL E:AB F:CD G:IJ H:KL I:GH J:EF K:AB L:CD"


def test_thue_morse_bits_from_index():
    assert "".join(str(thue_morse(i)) for i in range(24)) == "011010011001011010010110"
    i = np.arange(1 << 12)
    t = thue_morse(i)
    # fixed point of mu: T[2i] = T[i], T[2i+1] = 1 - T[i]
    assert np.array_equal(thue_morse(2 * i), t) and np.array_equal(thue_morse(2 * i + 1), 1 - t)
    with pytest.raises(ValueError, match="index"):
        thue_morse(-1)


def test_table1_ids_in_order_of_first_appearance():
    ids = ThueMorseIDs(5)
    assert ids.m == 12 and ids.letters == "ABCDEFGHIJKL"
    assert [ids.string(i) for i in range(12)] == TABLE1
    assert ids.string(0) == "".join(str(thue_morse(i)) for i in range(5))


def test_table1_successors():
    ids = ThueMorseIDs(5)
    two = {ids.letter(i) for i in range(ids.m) if len(ids.successors(i)) == 2}
    assert two == {"D", "F", "H", "L"}
    assert all(len(ids.successors(i)) >= 1 for i in range(ids.m))
    # A = 01101 can only be followed by B = 11010 ("011011" is not in T)
    assert ids.successors(ids.index("01101")) == {0: ids.index("11010")}
    # successor on bit b is s[1:] + b
    for i in range(ids.m):
        for b, j in ids.successors(i).items():
            assert ids.string(j) == ids.string(i)[1:] + str(b)


def test_table1_children_and_chain():
    ids = ThueMorseIDs(5)
    ch = ids.children(2)
    got = " ".join(f"{ids.letter(i)}:{''.join(ids.letter(c) for c in ch[i])}" for i in range(12))
    assert got == CHILDREN
    C = ids.index("10100")
    chain = ["".join(ids.letter(c) for c in ids.children(r)[C]) for r in (2, 4, 8)]
    assert chain == ["IJ", "GHEF", "IJKLABCD"]


def test_children_compose_across_ratios():
    ids = ThueMorseIDs(9)
    c2, c4 = ids.children(2), ids.children(4)
    # two steps of 2 are one step of 4
    assert np.array_equal(c2[c2].reshape(ids.m, 4), c4)


def test_children_2d_cartesian_product():
    ids = ThueMorseIDs(5)
    ch1, ch2 = ids.children(2), ids.children_2d(2)
    m = ids.m
    for t in (0, 17, 143):
        row, col = divmod(t, m)
        for c in range(4):
            assert ch2[t, c] == ch1[row][c // 2] * m + ch1[col][c % 2]


@pytest.mark.parametrize("n,p", [(5, 12), (15, 44), (21, 64), (33, 96)])
def test_factor_complexity(n, p):
    assert ThueMorseIDs(n).m == p


def test_environment_n5_rho1():
    ids = ThueMorseIDs(5)
    env = periodic_environment(5, 1)
    assert "".join(ids.letter(i) for i in env) == "GHEFABCDEFGHIJKLABCDIJKL"


def test_environment_n21_rho6_holds_every_33bit_factor():
    env = periodic_environment(21, 6)
    assert len(env) == 96
    bits = thue_morse(np.arange(96))
    cyc = np.concatenate([bits, bits[:32]])
    windows = {int("".join(map(str, cyc[x:x + 33])), 2) for x in range(96)}
    assert windows == set(int(v) for v in ThueMorseIDs(33).values)
    # every 21-bit ID occurs (about 1.5 times per axis, 2.25 per 2D ID)
    assert set(env) == set(range(64))


def test_aperiodic_column_ids_are_windows_of_T():
    ids = ThueMorseIDs(21)
    X = np.array([0, 1, 2, 1000, 123456789, 2**31 + 5])
    got = ids.column_ids(X)
    for x, i in zip(X, got):
        s = "".join(str(thue_morse(int(x) + j)) for j in range(21))
        assert ids.string(i) == s
    # consecutive columns follow the successor rule
    seq = ids.column_ids(np.arange(500))
    for a, b in zip(seq[:-1], seq[1:]):
        assert b in ids.successors(a).values()


def test_aperiodic_lattice_subdivides_consistently():
    """Children of column X are the IDs of the finer lattice's columns (§3)."""
    ids = ThueMorseIDs(7)
    X = np.arange(300)
    for r in (2, 4):
        # level-1 lattice: windows ending at r*(X + n - 1) + j
        fine = ids.children(r)[ids.column_ids(X)]
        start = (r * (X + ids.n - 1))[:, None] + np.arange(r) - (ids.n - 1)
        assert np.array_equal(fine, ids.column_ids(start))


def test_bad_arguments():
    with pytest.raises(ValueError, match="n must be"):
        ThueMorseIDs(1)
    ids = ThueMorseIDs(5)
    with pytest.raises(ValueError, match="ratio must be a power of two"):
        ids.children(3)
    with pytest.raises(ValueError, match="not a factor"):
        ids.index("11111")
    with pytest.raises(ValueError, match="rho"):
        periodic_environment(5, -1)


def test_index_takes_strings_of_exactly_n_bits():
    """"0110" is the value of the factor "00110" but has 4 bits: refused, as is a longer one."""
    ids = ThueMorseIDs(5)
    assert ids.index("00110") == ids.index(0b00110)
    for bad in ("0110", "001101", "", "0012a"):
        with pytest.raises(ValueError, match="5 bits"):
            ids.index(bad)
