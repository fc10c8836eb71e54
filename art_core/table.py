"""The ART lookup table (paper §4.3): everything the runtime needs, per 2D tile ID.

A table stores, for each of the ``M = m*m`` 2D IDs,

* ``points[t, c]`` -- the sample point of class ``c`` in tile coordinates
  [0, 1)^2 (one class for progressive tables, several for multi-class ones);
* ``children[t, j]`` -- the 2D ID of child ``j`` (column ``j % r``, row ``j // r``);
* ``order[t, k]`` -- the child visited at rank ``k``; ``order[t, 0]`` is the
  nominated child, whose point is the parent's point (self-similarity, §4.2),

plus the ID configuration (``n``, the periodic ID sequence of the optimization
environment) and its provenance.  Files are ``.npz`` archives written
byte-reproducibly (fixed zip timestamps) with a SHA-256 content checksum that
:func:`load_table` verifies.

Multi-class tables: the progressive invariants (nominated child, self-similar
positions) concern class 0; further classes are level-0 points only.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import io
import json
import os
import weakref
import zipfile
from pathlib import Path

import numpy as np

from .ids import ThueMorseIDs, _log2_ratio
from .snap import nominate, snap

__all__ = ["Table", "TableError", "load_table", "tables", "random_table", "derived", "FORMAT_VERSION"]

FORMAT_VERSION = 1
TABLE_DIR = Path(__file__).with_name("tables")
#: Name of the table used when none is given (first in :func:`tables`).
DEFAULT_TABLE = "art64_4x4"  # ties the rook table in the study (spaced nets), keeps the environment's spacing (README)

_ARRAYS = ("points", "children", "order", "periodic_ids")


class TableError(ValueError):
    """A table file or object that breaks the format or an ART invariant."""


@dataclasses.dataclass(eq=False)
class Table:
    """One ART lookup table.  Build with the pipeline, :func:`random_table` or :func:`load_table`."""

    name: str
    n: int
    ratio: int
    points: np.ndarray        # (M, C, 2) float64
    children: np.ndarray      # (M, r*r) int32
    order: np.ndarray         # (M, r*r) uint8
    periodic_ids: np.ndarray  # (P,) int32: 1D IDs of the periodic environment
    provenance: dict = dataclasses.field(default_factory=dict)
    #: Which spaced flips its net projections take: ``""`` its own, ``"light"`` those of
    #: the light dimensions (:func:`art_core.flips.flips_variant`; same data and checksum).
    flips: str = ""

    def __post_init__(self):
        self.points = np.ascontiguousarray(self.points, dtype=np.float64)
        if self.points.ndim == 2:
            self.points = self.points[:, None, :]
        self.children = np.ascontiguousarray(self.children, dtype=np.int32)
        self.order = np.ascontiguousarray(self.order, dtype=np.uint8)
        self.periodic_ids = np.ascontiguousarray(self.periodic_ids, dtype=np.int32)

    # -- derived quantities ----------------------------------------------------
    @property
    def m(self) -> int:
        """Number of 1D IDs."""
        return int(round(np.sqrt(len(self.points))))

    @property
    def size(self) -> int:
        """Number of 2D IDs ``M = m*m``."""
        return len(self.points)

    @property
    def classes(self) -> int:
        return self.points.shape[1]

    @property
    def period(self) -> int:
        return len(self.periodic_ids)

    @functools.cached_property
    def ids(self) -> ThueMorseIDs:
        return ThueMorseIDs(self.n)

    @property
    def nbytes(self) -> int:
        return sum(getattr(self, a).nbytes for a in _ARRAYS)

    def __repr__(self):
        return (f"Table({self.name!r}, n={self.n}, ids={self.m}x{self.m}, ratio={self.ratio}x{self.ratio}, "
                f"classes={self.classes}, period={self.period}, {self.nbytes / 1024:.0f} KiB)")

    # -- checksum --------------------------------------------------------------
    def _meta(self) -> dict:
        return {"format": FORMAT_VERSION, "name": self.name, "n": self.n, "ratio": self.ratio,
                "provenance": self.provenance}

    def checksum(self) -> str:
        """SHA-256 over the arrays (dtype, shape, bytes) and the metadata."""
        h = hashlib.sha256()
        for a in _ARRAYS:
            arr = np.ascontiguousarray(getattr(self, a))
            h.update(f"{a}:{arr.dtype.str}:{arr.shape}".encode())
            h.update(arr.tobytes())
        h.update(json.dumps(self._meta(), sort_keys=True).encode())
        return h.hexdigest()

    # -- invariants --------------------------------------------------------------
    def problems(self) -> list:
        """Every broken invariant, as one message each (empty when valid)."""
        out = []
        try:
            _log2_ratio(self.ratio)
            ids = ThueMorseIDs(self.n)
        except ValueError as e:
            return [f"configuration: {e}"]
        m, r2 = ids.m, self.ratio * self.ratio
        M = m * m
        if self.points.ndim != 3:
            return [f"shape: points has shape {self.points.shape}, expected (M, classes, 2)"]
        shapes = {"points": (M, self.classes, 2), "children": (M, r2), "order": (M, r2)}
        for a, shp in shapes.items():
            if getattr(self, a).shape != shp:
                out.append(f"shape: {a} has shape {getattr(self, a).shape}, expected {shp} "
                           f"for n={self.n} ({m} IDs) and ratio {self.ratio}")
        if out:
            return out
        p = self.points
        if not np.all(np.isfinite(p)):
            out.append("points: non-finite coordinates")
        elif np.any(p < 0) or np.any(p >= 1):
            bad = np.unique(np.nonzero((p < 0) | (p >= 1))[0])
            out.append(f"points: {len(bad)} IDs have points outside [0,1)^2 (first: ID {bad[0]})")
        if not np.array_equal(self.children, ids.children_2d(self.ratio)):
            bad = np.nonzero(np.any(self.children != ids.children_2d(self.ratio), axis=1))[0]
            out.append(f"children: {len(bad)} IDs have children inconsistent with the "
                       f"Thue-Morse scheme for n={self.n}, ratio {self.ratio} (first: ID {bad[0]})")
        perm = np.sort(self.order, axis=1) == np.arange(r2)
        if not perm.all():
            bad = np.nonzero(~perm.all(axis=1))[0]
            out.append(f"order: {len(bad)} rows are not permutations of 0..{r2 - 1} (first: ID {bad[0]})")
        if not out:
            nom = nominate(p[:, 0], self.ratio)
            if not np.array_equal(self.order[:, 0], nom):
                bad = np.nonzero(self.order[:, 0] != nom)[0]
                out.append(f"order: order[t,0] is not the child holding the parent's point "
                           f"for {len(bad)} IDs (first: ID {bad[0]})")
            else:
                c = self.order[:, 0].astype(np.int64)
                digit = np.stack([c % self.ratio, c // self.ratio], -1)
                h = self.children[np.arange(M), c]
                err = np.abs((digit + p[h, 0]) / self.ratio - p[:, 0]).max()
                if err > 1e-11:
                    out.append(f"self-similarity: points differ from (child offset + nominated "
                               f"child's point)/r by up to {err:.3g}")
        if self.classes > 1 and not out:
            # sorted by (x, y) within each tile, a shared point sits next to its twin
            order = np.lexsort((p[..., 1], p[..., 0]), axis=-1)
            q = np.take_along_axis(p, order[..., None], axis=1)
            if (q[:, 1:] == q[:, :-1]).all(-1).any():
                out.append("classes: two classes of one tile share a point")
        if self.period < self.n or np.any(self.periodic_ids != ids.periodic_ids(max(self.period, self.n))):
            out.append(f"periodic_ids: not the cyclic Thue-Morse prefix of length {self.period}")
        return out

    def validate(self) -> "Table":
        """Raise :class:`TableError` naming every broken invariant; return self if valid."""
        probs = self.problems()
        if probs:
            raise TableError(f"table {self.name!r} is invalid:\n  - " + "\n  - ".join(probs))
        return self

    # -- files -------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write a byte-reproducible ``.npz`` file (validates first)."""
        self.validate()
        meta = dict(self._meta(), checksum=self.checksum())
        entries = {a: getattr(self, a) for a in _ARRAYS}
        entries["meta"] = np.array(json.dumps(meta, sort_keys=True))
        return write_npz(path, entries)


def write_npz(path, entries: dict) -> Path:
    """Write ``entries`` (name -> array) as a byte-reproducible ``.npz`` (fixed zip timestamps)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for key, arr in entries.items():
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.asarray(arr), allow_pickle=False)
            info = zipfile.ZipInfo(key + ".npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, buf.getvalue())
    return path


def load_table(table=None, *, validate: bool = True) -> Table:
    """Load a shipped table by name, or a table file by path.

    Parameters
    ----------
    table : str, os.PathLike, Table or None
        A name from :func:`tables` (``None``: the default), a path to an
        ``.npz`` table file, or a :class:`Table` (returned as is).
    validate : bool
        Check every invariant after the checksum (default True).

    Raises
    ------
    TableError
        Unknown name, unreadable/corrupt/truncated file, checksum mismatch,
        or a broken invariant -- the message says which.
    """
    if isinstance(table, Table):
        return table.validate() if validate else table
    if table is None:
        table = DEFAULT_TABLE
    if not isinstance(table, (str, os.PathLike)):
        raise TableError(f"table must be a shipped name, a path or a Table, got {type(table).__name__}")
    shipped = TABLE_DIR / f"{table}.npz"
    if isinstance(table, str) and shipped.is_file():
        # Shipped tables load once per process; their arrays are read-only.
        if table not in _SHIPPED:
            t = _read(shipped, validate=True)
            for a in _ARRAYS:
                getattr(t, a).setflags(write=False)
            _SHIPPED[table] = t
        return _SHIPPED[table]
    path = Path(table)
    if not path.is_file():
        raise TableError(f"table {str(table)!r} is neither a shipped table {tables()} nor a readable file")
    return _read(path, validate)


_SHIPPED: dict = {}  # shipped name -> Table

#: What is derived from a table -- projected prefixes, window sequences, uniform levels,
#: net inverses, spaced flips, device copies -- per table and kind, freed with the table:
#: the one cache of derived data (each module asks :func:`derived` for its part).
_DERIVED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def derived(table: Table, kind: str) -> dict:
    """The cache of ``table``'s derived data of one ``kind`` (a dict the caller fills).

    >>> t = random_table()
    >>> derived(t, "example") is derived(t, "example"), derived(t, "example") is derived(random_table(), "example")
    (True, False)
    """
    return _DERIVED.setdefault(table, {}).setdefault(kind, {})


def _read(path: Path, validate: bool) -> Table:
    """Read, checksum and (optionally) validate one table file; errors name the path."""
    entries = read_npz(path)
    missing = [a for a in _ARRAYS + ("meta",) if a not in entries]
    if missing:
        raise TableError(f"table file {path} lacks entries {missing}")
    arrays = {a: entries[a] for a in _ARRAYS}
    try:
        meta = json.loads(str(entries["meta"].ravel()[0]))
    except (ValueError, IndexError) as e:
        raise TableError(f"cannot read table file {path}: {type(e).__name__}: {e}") from None
    if meta.get("format") != FORMAT_VERSION:
        raise TableError(f"table file {path} has format {meta.get('format')!r}, this art_core reads {FORMAT_VERSION}")
    try:
        t = Table(name=meta["name"], n=int(meta["n"]), ratio=int(meta["ratio"]),
                  provenance=meta.get("provenance", {}), **arrays)
    except (KeyError, TypeError, ValueError) as e:
        raise TableError(f"table file {path} has malformed metadata: {e}") from None
    if t.checksum() != meta.get("checksum"):
        raise TableError(f"table file {path}: checksum mismatch (stored {meta.get('checksum')}, "
                         f"content {t.checksum()}): the file is corrupt or was edited")
    if validate:
        probs = t.problems()
        if probs:
            raise TableError(f"table file {path} (table {t.name!r}) is invalid:\n  - " + "\n  - ".join(probs))
    return t


def read_npz(path, what: str = "table file") -> dict:
    """Every entry of an ``.npz`` file (no pickles); :class:`TableError` naming ``what`` and the path."""
    try:
        with open(path, "rb") as f:
            magic = f.read(4)
    except OSError as e:
        raise TableError(f"cannot read {what} {path}: {type(e).__name__}: {e}") from None
    if magic != b"PK\x03\x04":  # an .npz is a zip archive
        raise TableError(f"{path} is not a {what}: not an .npz (zip) archive"
                         + (" (the file is empty)" if not magic else ""))
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception as e:  # zipfile.BadZipFile, EOFError, ValueError, OSError ...
        raise TableError(f"cannot read {what} {path}: {type(e).__name__}: {e}") from None


def tables() -> list:
    """Names of the shipped tables, the default first."""
    names = sorted(p.stem for p in TABLE_DIR.glob("*.npz"))
    if DEFAULT_TABLE in names:
        names.remove(DEFAULT_TABLE)
        names.insert(0, DEFAULT_TABLE)
    return names


def assemble(name, n, ratio, points, rank_rest, periodic_ids, provenance) -> Table:
    """Snap class-0 points and build a :class:`Table`; ``rank_rest(t, nominated)``
    returns the other children in rank order (a §4.3 ranking or a random one)."""
    ids = ThueMorseIDs(n)
    children = ids.children_2d(ratio)
    points = np.asarray(points, dtype=np.float64).copy()
    if points.ndim == 2:
        points = points[:, None, :]
    points[:, 0], nominated, _ = snap(points[:, 0], children, ratio)
    order = np.array([[nominated[t], *rank_rest(t, nominated[t])] for t in range(len(points))])
    return Table(name=name, n=n, ratio=ratio, points=points, children=children, order=order,
                 periodic_ids=periodic_ids, provenance=provenance).validate()


def random_table(n: int = 5, ratio: int = 2, seed: int = 0, classes: int = 1, rho: int = 1) -> Table:
    """A valid table with white-noise points, snapped, and random ranks.

    The white-noise baseline of the construction pipeline and the small table
    the tests use; not a blue-noise table.

    >>> random_table(5, 2, seed=1).validate().size
    144
    """
    from .ids import periodic_environment
    rng = np.random.default_rng(seed)
    M = ThueMorseIDs(n).m ** 2
    points = rng.random((M, classes, 2))
    r2 = ratio * ratio

    def rank_rest(t, nom):
        rest = np.array([c for c in range(r2) if c != nom])
        return rng.permutation(rest)

    return assemble(f"random_n{n}_{ratio}x{ratio}_s{seed}", n, ratio, points, rank_rest,
                    periodic_environment(n, rho),
                    {"builder": "art_core.table.random_table", "seed": seed, "rho": rho})
