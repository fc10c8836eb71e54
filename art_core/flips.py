"""The spaced nets' flips as data: what the sampler reads at run time (paper §4.4).

The net projection (:func:`~art_core.sequence.stratify_projections` with ``nets``)
makes the first ``N = 2^m`` samples of every tile a (0, m, 2)-net by nested (Owen)
flips of the leading digits.  The spaced ones (:mod:`art_core.nets` searches them) are
stored as the nested scramble that maps the closest-flip projection to the spaced one
(:class:`NetFlips`, ``art_core/tables/nets/<table>.npz``), with a checksum of their own
and their table's, both verified on load.  :func:`~art_core.sequence.prefix_np` applies
them (:func:`net_flips`).  A table's ``light`` variant (:func:`light_table`) reads the
flips searched for the dimensions after the film's, ``nets/<table>.light.npz``, where
those differ from its own.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from .table import TABLE_DIR, Table, TableError, derived, read_npz, write_npz

__all__ = ["NetFlips", "SPACED_M", "SHARED_SHIFT_DIGITS", "NETS_DIR", "VARIANTS", "load_flips", "net_flips",
           "free_depth", "apply_flips", "flips_between", "flips_variant", "light_table", "flips_path"]

NETS_DIR = TABLE_DIR / "nets"
NETS_FORMAT = 1
#: Flip variants beside a table's own: ``light``, searched for the dimensions after the
#: film's (the light and BSDF samples), which weighs the bilinear moment (``art_core.nets``).
VARIANTS = ("light",)
#: Digits below the uniform level that the sampler randomizes by one shared digital
#: shift alone (``randomize='owen'`` scrambles the digits below these).
SHARED_SHIFT_DIGITS = 3
#: Prefix sizes ``2^m`` with spaced flips: the even ``m`` up to 1024 samples.
SPACED_M = (2, 4, 6, 8, 10)


def free_depth(m: int) -> int:
    """Leading digits per axis whose flips the sampler keeps for ``N = 2^m`` samples:
    the uniform level ``m // 2`` and the shared-shift digits below it.

    >>> [free_depth(m) for m in SPACED_M]              # below: the nested scramble's digits
    [2, 4, 6, 7, 8]
    """
    return min(m, m // 2 + SHARED_SHIFT_DIGITS)


def _node(lead, m: int, d: int) -> np.ndarray:
    """Heap index ``2^d - 1 + q`` of the depth-``d`` node of ``m``-digit values ``lead``
    (``q``: their leading ``d`` digits)."""
    return (lead >> np.uint64(m - d)).astype(np.int64) + ((1 << d) - 1)


def flips_between(start, final, m: int, depth: int) -> np.ndarray:
    """The nested scramble that maps the leading ``m`` digits of ``start`` to those of
    ``final`` (``(T, N)`` 32-bit digits of one axis): ``(T, 2^depth - 1)`` bool, node
    ``2^d - 1 + q`` flipping digit ``d`` of the points whose leading ``d`` digits are ``q``.
    Raises ``ValueError`` when ``final`` is no such scramble of ``start``."""
    s, f = (np.asarray(v, np.uint64) >> np.uint64(32 - m) for v in (start, final))
    T = s.shape[0]
    out = np.zeros((T, (1 << depth) - 1), dtype=bool)
    rows = np.repeat(np.arange(T), s.shape[1]).reshape(s.shape)
    for d in range(m):
        node = _node(s, m, d)
        flip = ((s ^ f) >> np.uint64(m - 1 - d)) & np.uint64(1)
        if d >= depth:
            if flip.any():
                raise ValueError(f"digit {d} differs: not a scramble of depth {depth}")
            continue
        out[rows, node] = flip.astype(bool)
        if (out[rows, node] != flip.astype(bool)).any():
            raise ValueError(f"digit {d}: points of one node flip differently: not a nested scramble")
    return out


def apply_flips(V, flips, m: int) -> np.ndarray:
    """``V`` (``(T, N)`` 32-bit digits, one axis) with its leading ``m`` digits through the
    nested scramble ``flips`` (``(T, 2^depth - 1)`` bool, :func:`flips_between`)."""
    V = np.asarray(V, dtype=np.uint64)
    lead = V >> np.uint64(32 - m)
    depth = (flips.shape[1] + 1).bit_length() - 1
    out = V.copy()
    for d in range(depth):
        out ^= np.take_along_axis(flips, _node(lead, m, d), 1).astype(np.uint64) << np.uint64(31 - d)
    return out


@dataclasses.dataclass(eq=False)
class NetFlips:
    """The spaced nets of one table: per ``m`` the nested scramble ``flips[m]``
    ``(size, 2, 2^free_depth(m) - 1)`` bool (:func:`flips_between`) of each tile's axes."""

    table: str
    table_checksum: str
    flips: dict
    provenance: dict

    def apply(self, F, m: int) -> np.ndarray:
        """The closest-flip nets ``F`` (``(size, 2^m, 2)`` 32-bit digits) made the spaced ones."""
        return np.stack([apply_flips(F[..., a], self.flips[m][:, a], m) for a in (0, 1)], -1).astype(np.uint32)

    def _meta(self) -> dict:
        return {"format": NETS_FORMAT, "table": self.table, "table_checksum": self.table_checksum,
                "provenance": self.provenance, "m": sorted(self.flips)}

    def _arrays(self) -> dict:
        return {f"flips_m{m}": np.packbits(self.flips[m], axis=-1) for m in sorted(self.flips)}

    def checksum(self) -> str:
        """SHA-256 over the stored arrays and the metadata."""
        h = hashlib.sha256()
        for k, arr in self._arrays().items():
            h.update(f"{k}:{arr.dtype.str}:{arr.shape}".encode())
            h.update(np.ascontiguousarray(arr).tobytes())
        h.update(json.dumps(self._meta(), sort_keys=True).encode())
        return h.hexdigest()

    def save(self, path) -> Path:
        """Write a byte-reproducible ``.npz`` file."""
        entries = self._arrays()
        entries["meta"] = np.array(json.dumps(dict(self._meta(), checksum=self.checksum()), sort_keys=True))
        return write_npz(path, entries)


def load_flips(path) -> NetFlips:
    """Read and checksum a spaced-nets file (:class:`~art_core.table.TableError` naming the path)."""
    entries = read_npz(path, "spaced nets file")
    try:
        meta = json.loads(str(entries.pop("meta").ravel()[0]))
        if meta.get("format") != NETS_FORMAT:
            raise TableError(f"spaced nets file {path} has format {meta.get('format')!r}, this art_core reads "
                             f"{NETS_FORMAT}")
        flips = {int(m): np.unpackbits(entries[f"flips_m{m}"], axis=-1, count=(1 << free_depth(int(m))) - 1)
                 .astype(bool) for m in meta["m"]}
        nf = NetFlips(meta["table"], meta["table_checksum"], flips, meta.get("provenance", {}))
    except TableError:
        raise
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise TableError(f"spaced nets file {path} is malformed: {type(e).__name__}: {e}") from None
    if nf.checksum() != meta.get("checksum"):
        raise TableError(f"spaced nets file {path}: checksum mismatch (stored {meta.get('checksum')}, content "
                         f"{nf.checksum()}): the file is corrupt or was edited")
    return nf




def flips_path(table: Table) -> Path:
    """The shipped file of ``table``'s flips: ``nets/<name>.npz``, or for a variant
    ``nets/<name>.<variant>.npz``."""
    return NETS_DIR / (f"{table.name}.{table.flips}.npz" if table.flips else f"{table.name}.npz")


def flips_variant(table: Table, variant: str) -> Table:
    """``table`` whose net projections take the ``variant`` flips (``""``: its own; one of
    :data:`VARIANTS`): the same arrays and checksum, a Table of its own (so that every
    per-table cache holds its projected sets apart), one per table and variant."""
    if variant not in ("",) + VARIANTS:
        raise ValueError(f"flips variant must be one of {('',) + VARIANTS}, got {variant!r}")
    if table.flips:
        raise ValueError(f"flips_variant takes a table with its own flips, got the {table.flips!r} variant")
    if not variant:
        return table
    cache = derived(table, "flips variants")
    if variant not in cache:
        cache[variant] = dataclasses.replace(table, flips=variant)
    return cache[variant]


def light_table(table: Table) -> Table:
    """The table the dimensions after the film's read: ``table``'s ``light`` variant where
    flips are shipped for it (:func:`flips_variant`), else ``table`` itself.

    >>> from art_core import load_table, random_table
    >>> light_table(load_table()).flips, light_table(random_table()).flips
    ('light', '')
    """
    if table.flips:
        return table
    v = flips_variant(table, "light")
    return v if flips_path(v).is_file() and net_flips(v) is not None else table


def net_flips(table: Table):
    """The :class:`NetFlips` shipped for ``table`` -- ``tables/nets/<name>.npz`` when that
    file was built for a table with this one's checksum --, else None (the projection
    keeps its closest flips).  A variant's are its file's, and its table's own for the
    prefix sizes that file does not hold.

    >>> from art_core import load_table, random_table
    >>> sorted(net_flips(load_table()).flips)          # N = 4, 16, 64, 256, 1024
    [2, 4, 6, 8, 10]
    >>> net_flips(random_table()) is None
    True
    """
    cache = derived(table, "net flips")
    if "flips" not in cache:
        path, nf = flips_path(table), None
        if path.is_file():
            nf = load_flips(path)
            if nf.table_checksum != table.checksum():
                nf = None
            else:
                for m, f in nf.flips.items():
                    want = (table.size, 2, (1 << free_depth(m)) - 1)
                    if f.shape != want:
                        raise TableError(f"spaced nets file {path}: flips of m={m} have shape {f.shape}, table "
                                         f"{table.name!r} needs {want}")
                    f.setflags(write=False)
        if nf is not None and table.flips:  # the table's own flips where the variant has none
            own = net_flips(dataclasses.replace(table, flips="")) if (NETS_DIR / f"{table.name}.npz").is_file() \
                else None
            merged = {**(own.flips if own is not None else {}), **nf.flips}
            nf = NetFlips(nf.table, nf.table_checksum, merged, nf.provenance)
        cache["flips"] = nf
    return cache["flips"]
