"""Table format: invariants, validate() messages, files, checksums."""
import dataclasses
import zipfile

import numpy as np
import pytest

import art_core
from art_core.table import Table, TableError, load_table, random_table


def broken(table, **changes):
    fields = {f.name: getattr(table, f.name) for f in dataclasses.fields(Table)}
    fields.update({k: v for k, v in changes.items()})
    return Table(**{k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in fields.items()})


def test_random_table_is_valid(small_table):
    t = small_table.validate()
    assert t.size == 144 and t.m == 12 and t.period == 24
    assert t.problems() == []


def test_self_similarity_of_nominated_chain(table2):
    t = table2
    c = t.order[:, 0].astype(int)
    h = t.children[np.arange(t.size), c]
    offs = np.stack([c % 2, c // 2], -1)
    np.testing.assert_allclose((offs + t.points[h, 0]) / 2, t.points[:, 0], atol=1e-11)


def test_determinism():
    a, b = random_table(5, 2, seed=9), random_table(5, 2, seed=9)
    assert a.checksum() == b.checksum()
    assert random_table(5, 2, seed=10).checksum() != a.checksum()


def _mess(table, what):
    if what == "points outside":
        p = table.points.copy(); p[7, 0, 0] = 1.0
        return broken(table, points=p), "points: 1 IDs have points outside"
    if what == "nan":
        p = table.points.copy(); p[3, 0, 1] = np.nan
        return broken(table, points=p), "points: non-finite"
    if what == "children":
        ch = table.children.copy(); ch[5, 1] = (ch[5, 1] + 1) % table.size
        return broken(table, children=ch), "children: 1 IDs have children inconsistent"
    if what == "not a permutation":
        o = table.order.copy(); o[2, 1] = o[2, 2]
        return broken(table, order=o), "order: 1 rows are not permutations"
    if what == "nominated":
        o = table.order.copy(); o[4, [0, 1]] = o[4, [1, 0]]
        return broken(table, order=o), "order[t,0] is not the child holding the parent's point"
    if what == "self-similarity":
        p = table.points.copy()
        c = table.order[11, 0]
        cx, cy = c % table.ratio, c // table.ratio
        p[11, 0] = [(cx + 0.5) / table.ratio, (cy + 0.5) / table.ratio]  # same child, wrong spot
        return broken(table, points=p), "self-similarity"
    if what == "periodic":
        ids = table.periodic_ids.copy(); ids[0] = (ids[0] + 1) % table.m
        return broken(table, periodic_ids=ids), "periodic_ids"
    if what == "shape":
        return broken(table, order=table.order[:, :3]), "shape: order"
    raise KeyError(what)


@pytest.mark.parametrize("what", ["points outside", "nan", "children", "not a permutation",
                                  "nominated", "self-similarity", "periodic", "shape"])
def test_validate_names_each_broken_invariant(table2, what):
    bad, message = _mess(table2, what)
    with pytest.raises(TableError, match=None) as e:
        bad.validate()
    assert message in str(e.value), str(e.value)


def test_multiclass_classes_must_differ():
    t = random_table(5, 2, seed=1, classes=3)
    assert t.classes == 3 and t.problems() == []
    p = t.points.copy(); p[6, 2] = p[6, 1]
    with pytest.raises(TableError, match="classes"):
        broken(t, points=p).validate()


def test_save_load_roundtrip_is_byte_reproducible(table4, tmp_path):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    table4.save(a)
    random_table(5, 4, seed=4).save(b)
    assert a.read_bytes() == b.read_bytes()
    t = load_table(a)
    assert t.checksum() == table4.checksum()
    for f in ("points", "children", "order", "periodic_ids"):
        assert np.array_equal(getattr(t, f), getattr(table4, f))
    assert t.provenance == table4.provenance and t.ratio == 4 and t.n == 5


def test_load_rejects_truncated_file(table2, tmp_path):
    p = tmp_path / "t.npz"
    table2.save(p)
    data = p.read_bytes()
    (tmp_path / "cut.npz").write_bytes(data[: len(data) // 2])
    with pytest.raises(TableError, match="cannot read table file"):
        load_table(tmp_path / "cut.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip at all")
    with pytest.raises(TableError, match="junk.npz is not a table file"):
        load_table(tmp_path / "junk.npz")
    (tmp_path / "empty.npz").write_bytes(b"")
    with pytest.raises(TableError, match="not a table file.*empty"):
        load_table(tmp_path / "empty.npz")


def test_load_rejects_edited_content(table2, tmp_path):
    """A file whose arrays were changed after saving fails the checksum."""
    p, q = tmp_path / "t.npz", tmp_path / "edited.npz"
    table2.save(p)
    with zipfile.ZipFile(p) as zin, zipfile.ZipFile(q, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item)
            if item.filename == "points.npy":
                data = data[:-8] + np.float64(0.5).tobytes()
            zout.writestr(item, data)
    with pytest.raises(TableError, match="checksum mismatch"):
        load_table(q)


def test_load_rejects_missing_entries_and_unknown_names(table2, tmp_path):
    q = tmp_path / "partial.npz"
    np.savez(q, points=table2.points)
    with pytest.raises(TableError, match="lacks entries"):
        load_table(q)
    with pytest.raises(TableError, match="neither a shipped table"):
        load_table("no_such_table")
    with pytest.raises(TableError, match="must be a shipped name"):
        load_table(42)


def test_shipped_tables_load_and_validate():
    names = art_core.tables()
    for name in names:
        t = load_table(name)
        assert t.name == name and t.problems() == []
        assert "seed" in t.provenance
