"""The samples the ``art`` sampler delivers to one pixel's dimension: NumPy reference and engine.

A pixel's progressive dimension (every dimension in mode ``progressive``, those outside
the light group in the tiled modes) is one randomized set of the pixel's ``N`` samples,
made from four 32-bit keys of (pixel, dimension) (:func:`~art_core.scramble.hash4_np`):

* ``N`` a power of two, or not with ``index_scramble`` other than ``permute``
  (:func:`progressive_np`): pixel sample ``j`` reads index ``pi(j)`` of the first ``n``
  samples (``n`` the power of two >= ``N``) of tile ``h0 mod size``, projected
  (:func:`~art_core.sequence.prefix_np`: nets, N-rooks or the table's own points), then
  symmetry ``h1 & 7``, a digital shift of the digits below the uniform level ``b``
  (:func:`~art_core.sequence.uniform_bits`) and, with ``randomize='owen'``, a nested
  (Owen) scramble of digits ``b + 3 .. log2 n`` (paper §4.4; Burley 2020);
* otherwise (:func:`multijittered_np`): a correlated multi-jittered set (Kensler 2013)
  whose sub-strata permutations come from a window of the ART lattice
  (:func:`~art_core.sequence.window_strata_np`), for ``N = s^2``, ``s`` an odd prime, with
  the cells of every dimension after the film's two columns of a Bose orthogonal array
  over the film's cell (Jarosz et al. 2019).

These functions compute, digit for digit, what the Dr.Jit sampler computes
(``mitsuba_art.nets.ProgressiveNets`` and ``mitsuba_art.jittered.MultiJittered``); :class:`ART` is a
``scipy.stats.qmc``-style engine on top of them: one pixel's dimension of the sampler.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np

from .device import ONE_MINUS, DeviceTable, bits_to_float_np, fixed_np
from .flips import SHARED_SHIFT_DIGITS, light_table
from .scramble import (
    hash4_np,
    kensler_pow2_np,
    mix,
    mix_np,
    mul_hi_np,
    owen_digits_np,
    owen_index_np,
    permute_kensler_np,
    reverse_bits_np,
)
from .sequence import (
    PROJECTIONS,
    apply_symmetry_digits_np,
    depth_for,
    prefix_np,
    strata_grid,
    strata_stride,
    uniform_bits,
    window_strata_np,
)
from .table import Table, derived, load_table
from .validate import integer

__all__ = ["Plan", "ART", "RANDOMIZE", "INDEX_SCRAMBLES", "AUTO_PROJECTIONS", "STRATA_LIMIT", "seed_hash",
           "pixel_seed", "pixel_seed_np", "pixel_keys", "resolve_projections", "strata_for", "odd_prime",
           "index_np", "scrambled_index_np", "progressive_np", "multijittered_np", "delivered_np", "split_strata",
           "offset_order_np", "split_offset_np", "draw_1d_np", "fold_stratified"]

#: How an ART sample is made uniform over the sampler's randomization.
RANDOMIZE = ("owen", "digits", "none")
#: How pixel sample j maps to the sequence index of each dimension.
INDEX_SCRAMBLES = ("permute", "xor", "none")
#: What ``projections='auto'`` takes where the precomputed sets fit (chosen by the study).
AUTO_PROJECTIONS = "nets"
#: Most pixel samples the multi-jittered sets of counts that are not powers of two take
#: (their 1D strata of width 1/N stay apart in float32).
STRATA_LIMIT = 1 << 20

#: Salts of the keys derived from a sequence's four: the nested-scramble seeds, the
#: multi-jittered sets' y rotation and jitter, the orthogonal-array cells.
OWEN_X, OWEN_Y = 0x3C6EF372, 0xA54FF53A
STRATA_Y, JITTER = 0x510E527F, 0x9B05688C
OA_X, OA_Y, OA_PAIR = 0x1F83D9AB, 0x5BE0CD19, 0x2F9C3A1D
#: keys of the per-(pixel, dimension) permutations of the array's column values
OA_PERM_X, OA_PERM_Y = 0x6A09E667, 0xBB67AE85
#: keys of the multi-jittered sets' offsets inside their 1D strata (a permutation per axis)
OFFSET_X, OFFSET_Y = 0x082EFA98, 0xEC4E6C89
#: salt of the dimension whose TEA keys the light group's lattice offset (``emitter_count``)
SPLIT = 0x428A2F98
#: salt of the dimension whose TEA keys a 1D draw (``next_1d``)
SALT_1D = 0x5BD1E995


# ---------------------------------------------------------------------------------
# keys
# ---------------------------------------------------------------------------------

def seed_hash(seed):
    """The hash of the sampler's seed (its ``seed`` parameter plus the seed passed to
    ``Sampler.seed``, mod 2^32) from which every pixel's seed derives.  Any uint32 array kind."""
    return mix(seed * 0x9E3779B9 + 0x7F4A7C15)


def pixel_seed(base_hash, pixel):
    """Pixel ``pixel``'s seed (lane ``pixel * samples_per_pass + j``) of :func:`seed_hash`."""
    return mix(pixel ^ base_hash)


def pixel_seed_np(seed: int, pixel) -> np.ndarray:
    """:func:`pixel_seed` of :func:`seed_hash` in NumPy (uint32)."""
    with np.errstate(over="ignore"):
        h = seed_hash(np.asarray([int(seed) & 0xFFFFFFFF], dtype=np.uint32))
        pixel = np.asarray(pixel, dtype=np.uint32)
        return np.asarray(pixel_seed(h, pixel.reshape(-1)), dtype=np.uint32).reshape(pixel.shape)


def pixel_keys(seed: int, pixel, dimension):
    """The four keys ``(h0, h1, h2, h3)`` (uint32 arrays) of the sampler's ``(pixel,
    dimension)`` for sampler seed ``seed``."""
    return hash4_np(pixel_seed_np(seed, pixel), dimension)


# ---------------------------------------------------------------------------------
# what a sampler's count and options resolve to
# ---------------------------------------------------------------------------------

def odd_prime(s: int) -> bool:
    return s > 2 and all(s % d for d in range(2, math.isqrt(s) + 1))


def pow2(n: int) -> int:
    """Smallest power of two >= n."""
    return 1 << max(0, int(n) - 1).bit_length()


def split_strata(count: int, multijittered: bool, emitter_count: int) -> int:
    """The 1D strata ``M`` of a light dimension whose x offsets form a lattice, or 0.

    Mitsuba picks one of ``emitter_count`` emitters uniformly with the light sample's x
    and reuses ``n x - index`` on it, so the integrand is periodic in x with period
    ``1 / n``.  With every offset inside the ``M`` x-strata equal (``(i + u) / M``), the
    map ``x -> n x mod 1`` takes the set to a shifted lattice of ``M`` points again when
    ``n`` does not divide ``M``, and the emitters' counts differ by at most one; jittered
    offsets map to an unstratified set.  Where ``n`` divides ``M`` each emitter holds
    whole strata, and the jittered offsets are kept (``M`` the set's x strata: ``count``
    for the multi-jittered sets, else the power of two >= ``count``).

    >>> split_strata(16, False, 3), split_strata(9, True, 3), split_strata(16, False, 1)
    (16, 0, 0)
    """
    M = count if multijittered else pow2(count)
    return M if emitter_count > 1 and M % emitter_count else 0


def split_offset_np(seed: int, pixel, dimension: int) -> np.float32:
    """The lattice offset ``u`` in [0, 1) of a light dimension (:func:`split_strata`): the
    top 24 digits of a TEA of the pixel's seed and the salted dimension, independent of
    the keys that place the samples, so that ``(i + u) / M`` stays uniform."""
    h = hash4_np(pixel_seed_np(seed, pixel), np.uint32(dimension) ^ np.uint32(SPLIT))[0]
    return np.float32(bits_to_float_np(h))


def resolve_projections(option: str, count: int, randomize: str, tables, who: str = "ART") -> str:
    """What ``projections=option`` gives ``count`` pixel samples: projected sets come from
    the precomputed prefixes of the power of two >= ``count``, which must fit
    :meth:`~art_core.device.DeviceTable.fits` for every one of ``tables``; ``auto`` takes
    :data:`AUTO_PROJECTIONS` where they fit and ``table`` beyond, others raise."""
    if option == "table":
        return "table"
    n = pow2(count)
    digits = 16 if randomize != "none" else 32            # what the sampler's retrieval reads
    if all(DeviceTable.fits(t.size, n, digits) for t in tables):
        return AUTO_PROJECTIONS if option == "auto" else option
    if option != "auto":
        most = 1
        while all(DeviceTable.fits(t.size, 2 * most, digits) for t in tables):
            most *= 2
        raise ValueError(f"{who}: projections={option!r} allows sample_count <= {most} "
                         f"with table {tables[0].name!r} (the first N samples of every tile are "
                         f"precomputed, N the power of two >= sample_count), got sample_count={count}; use "
                         f"projections='auto' ({AUTO_PROJECTIONS} up to that count, 'table' beyond) or 'table'")
    return "table"


def strata_for(table: Table, count: int, index_scramble: str, option: str):
    """``(s, t, stride)`` where a pixel's ``count`` samples of a progressive dimension are a
    correlated multi-jittered set of ``s x t`` cells (``count`` not a power of two, the
    permuted index, projections other than ``table``;
    :func:`~art_core.sequence.window_strata_np`), else None."""
    if count & (count - 1) == 0 or index_scramble != "permute" or option == "table" or count > STRATA_LIMIT:
        return None
    s, t = strata_grid(count)
    stride = strata_stride(table, s, t)
    return (s, t, stride) if stride else None


def net_orthogonal(count: int, projections: str, index_scramble: str) -> bool:
    """Whether later dimensions take orthogonal-array cells over GF(2^m) of the film's:
    N = 4^m, 16 <= N <= 1024, net projections, the permuted index."""
    m2 = count.bit_length() - 1
    return (count == 1 << m2 and m2 % 2 == 0 and 4 <= m2 <= 10 and projections == "nets"
            and index_scramble == "permute")


def paired_dimensions(count: int, orthogonal: bool, net_orthogonal: bool, light_end: int = 1) -> int:
    """The dimensions ``1 .. P`` after the film's that take a column pair of the
    orthogonal array over its cells (0 without an array): the ``(s - 1) / 2`` of
    ``count = s^2`` that get a disjoint pair each, or the light group ``1 ..
    light_end`` if it is longer, whose dimensions cycle the pairs so that each pixel
    sample's k light samples lie in shifted cells.  The dimensions after them pair at
    random: a repeated pair would copy an earlier dimension's cells up to a shift (a
    BSDF sample the light sample's at one vertex, a bounce the one before)."""
    return max((math.isqrt(count) - 1) // 2, light_end) if orthogonal or net_orthogonal else 0


#: primitive polynomials of GF(2^m), m = 1..5
GF_POLY = {1: 0b11, 2: 0b111, 3: 0b1011, 4: 0b10011, 5: 0b100101}


@functools.lru_cache(maxsize=None)
def gf_mul_np(m: int) -> np.ndarray:
    """The ``(s, s)`` multiplication table of GF(2^m), s = 2^m (read-only)."""
    s, poly = 1 << m, GF_POLY[m]
    out = np.zeros((s, s), np.uint32)
    for x in range(s):
        for y in range(s):
            p, a, b = 0, x, y
            while b:
                if b & 1:
                    p ^= a
                b, a = b >> 1, a << 1
                if a & s:
                    a ^= poly
            out[x, y] = p
    out.setflags(write=False)
    return out


def net_inverse_np(table: Table, n: int, projections: str) -> np.ndarray:
    """Per tile, the index of each of the s x s cells of its first ``n = 4^m`` (projected)
    samples, a net: ``inv[tile, cy * s + cx]`` (read-only; ``ValueError`` if they are not
    a net)."""
    cache = derived(table, "net inverse")  # {(n, projections): inverse}
    if (n, projections) not in cache:
        cache[n, projections] = _net_inverse(table, n, projections)
    return cache[n, projections]


def _net_inverse(table: Table, n: int, projections: str) -> np.ndarray:
    m = (n.bit_length() - 1) // 2
    pre = prefix_np(table, n, projections)
    cells = (pre[..., 1] >> np.uint32(32 - m)) * np.uint32(1 << m) + (pre[..., 0] >> np.uint32(32 - m))
    if not np.array_equal(np.sort(cells, 1), np.broadcast_to(np.arange(n, dtype=cells.dtype), cells.shape)):
        raise ValueError(f"table {table.name!r}: the first {n} samples are not a net")
    inv = np.empty_like(cells)
    inv[np.arange(cells.shape[0])[:, None], cells] = np.arange(n, dtype=cells.dtype)[None, :]
    inv.setflags(write=False)
    return inv


def _net_cell_np(plan: Plan, tile, sym: int, idx) -> tuple:
    """The final s x s cell (after the symmetry) of indices ``idx`` of ``tile``."""
    m = (pow2(plan.count).bit_length() - 1) // 2
    X, Y = apply_symmetry_digits_np(*_fixed_point(plan, tile, np.asarray(idx, dtype=np.int64)), sym)
    return X >> np.uint32(32 - m), Y >> np.uint32(32 - m)


def _net_orthogonal_index_np(plan: Plan, dim: int, keys, film_keys, j, tile: int, sym: int,
                             film_shape=None) -> np.ndarray:
    """The indices of dimension ``dim`` >= 1 at N = 4^m: the ones whose final cells are
    (pi(a + l1 b) + u, pi'(a + l2 b) + v) over GF(2^m), (a, b) the film's cells (the sampler's
    ``_net_orthogonal_index``); ``film_shape``: the film's (tile, symmetry), default keyed."""
    h0, h1, h2, h3 = (np.uint32(np.asarray(h).reshape(())) for h in keys)
    f0, f1, f2, _ = (np.uint32(np.asarray(h).reshape(())) for h in film_keys)
    table, n = plan.table, pow2(plan.count)
    m = (n.bit_length() - 1) // 2
    s = 1 << m
    film = scrambled_index_np(j, plan.count, plan.index_scramble, f1 >> np.uint32(3), f2)
    film_plan = plan if plan.film_table is None else dataclasses.replace(plan, table=plan.film_table)
    ft, fs = (int(f0) % table.size, int(f1) & 7) if film_shape is None else film_shape
    a, b = _net_cell_np(film_plan, ft, fs, film)
    t = (dim - 1 + int(mul_hi_np(mix_np(f0 ^ np.uint32(OA_PAIR)), s - 1))) % (s - 1)
    l1, l2 = 1 + (2 * t) % (s - 1), 1 + (2 * t + 1) % (s - 1)
    mul = gf_mul_np(m)
    u, v = int(mix_np(h2 ^ np.uint32(OA_X))) >> (32 - m), int(mix_np(h3 ^ np.uint32(OA_Y))) >> (32 - m)
    fx = kensler_pow2_np(a ^ mul[l1, b], s, mix_np(h2 ^ np.uint32(OA_PERM_X))) ^ np.uint32(u)
    fy = kensler_pow2_np(a ^ mul[l2, b], s, mix_np(h3 ^ np.uint32(OA_PERM_Y))) ^ np.uint32(v)
    gx, gy = fx ^ np.uint32(s - 1 if sym & 1 else 0), fy ^ np.uint32(s - 1 if sym & 2 else 0)
    cx, cy = (gy, gx) if sym & 4 else (gx, gy)
    return net_inverse_np(table, n, plan.projections)[tile, cy * np.uint32(s) + cx]


@dataclasses.dataclass(frozen=True)
class Plan:
    """What one progressive dimension of ``count`` pixel samples reads, resolved once.

    ``projections`` is the resolved one (``auto`` made ``nets`` or ``table``), ``strata``
    the multi-jittered grid or None, ``orthogonal`` whether later dimensions take
    orthogonal-array cells over the film's, ``bits`` the uniform level of the
    power-of-two path and ``digits`` the table digits its retrieval delivers."""

    table: Table
    count: int
    projections: str = "auto"
    randomize: str = "owen"
    index_scramble: str = "permute"
    option: str = "auto"
    strata: tuple | None = None
    orthogonal: bool = False
    bits: int = 0
    digits: int = 32
    net_orthogonal: bool = False
    light_end: int = 1
    emitter_count: int = 1
    #: the film's table, whose cells the orthogonal-array dimensions pair with (None: ``table``)
    film_table: Table | None = None

    @property
    def paired_dimensions(self) -> int:
        """Dimensions 1 .. this take orthogonal-array cells (:func:`paired_dimensions`)."""
        return paired_dimensions(self.count, self.orthogonal, self.net_orthogonal, self.light_end)

    @property
    def split(self) -> int:
        """The strata over which the light group's x offsets form a lattice, or 0
        (:func:`split_strata`; none without randomization)."""
        if self.randomize == "none":
            return 0
        return split_strata(self.count, bool(self.strata), self.emitter_count)

    @classmethod
    def make(cls, table: Table, count: int, projections: str = "auto", randomize: str = "owen",
             index_scramble: str = "permute", who: str = "ART", light_end: int = 1,
             emitter_count: int = 1, film_table: Table | None = None, fit: tuple = ()) -> "Plan":
        """The plan of ``count`` samples of ``table``; the projected prefixes must also fit
        the tables in ``fit`` (the sampler's light-window table)."""
        count = integer("sample_count", count, 1, 2**31, who=who)
        for name, value, accepted in (("projections", projections, ("auto",) + PROJECTIONS),
                                      ("randomize", randomize, RANDOMIZE),
                                      ("index_scramble", index_scramble, INDEX_SCRAMBLES)):
            if value not in accepted:
                raise ValueError(f"{who}: unknown {name!r} {value!r}; accepted values: {', '.join(accepted)}")
        proj = resolve_projections(projections, count, randomize, [table, *fit], who)
        strata = strata_for(table, count, index_scramble, projections)
        orthogonal = bool(strata) and strata[0] == strata[1] and odd_prime(strata[0])
        n = pow2(count)
        index_range = {"permute": count, "xor": n, "none": 0}[index_scramble]
        bits = 0 if strata else uniform_bits(table, index_range, projections=proj, count=n)
        digits = 16 if randomize != "none" and bits <= 16 else 32
        return cls(table, count, proj, randomize, index_scramble, projections, strata, orthogonal, bits, digits,
                   net_orthogonal(count, proj, index_scramble), integer("light_end", light_end, 1, who=who),
                   integer("emitter_count", emitter_count, 1, 1 << 20, who=who), film_table)


# ---------------------------------------------------------------------------------
# the NumPy reference
# ---------------------------------------------------------------------------------

def index_np(j, count: int, key, rot) -> np.ndarray:
    """Pixel sample ``j`` as a uniformly random index of 0..count-1 per ``key``: a hashed
    permutation (a nested uniform scramble of the index digits for powers of two,
    :func:`~art_core.scramble.owen_index_np`; Kensler's otherwise), then a rotation by
    ``rot`` (an independent key), which lands every ``j`` on every index with probability
    1/count."""
    j = np.asarray(j, dtype=np.uint32)
    if count & (count - 1) == 0:
        return ((owen_index_np(j, count, key).astype(np.uint64) + rot) & np.uint64(count - 1)).astype(np.uint32)
    perm = permute_kensler_np(j, count, key).astype(np.uint64)
    return ((perm + mul_hi_np(rot, count)) % np.uint64(count)).astype(np.uint32)


def scrambled_index_np(j, count: int, mode: str, key, rot) -> np.ndarray:
    """The sequence index of pixel sample ``j``: ``permute`` (:func:`index_np`), ``xor`` (a
    digital shift of ``j`` by ``key``) or ``none``."""
    j = np.asarray(j, dtype=np.uint32)
    if mode == "permute":
        return index_np(j, count, key, rot)
    if mode == "xor":
        return j ^ (np.asarray(key, dtype=np.uint32) & np.uint32(pow2(count) - 1))
    return j


def _fixed_point(plan: Plan, tile, index) -> tuple[np.ndarray, np.ndarray]:
    """The 32-bit digits the sampler's retrieval reads (``sample_fixed`` with the plan's
    depth, count, digits and projections): the precomputed prefix where it fits, else
    the unrolled descent of Algorithm 2."""
    table, n = plan.table, pow2(plan.count)
    if DeviceTable.fits(table.size, n, plan.digits):
        F = prefix_np(table, n, plan.projections)[tile, index]
        X, Y = F[..., 0], F[..., 1]
        if plan.digits == 16:
            X, Y = X & np.uint32(0xFFFF0000), Y & np.uint32(0xFFFF0000)
        return X, Y
    r, k, depth = table.ratio, table.ratio.bit_length() - 1, depth_for(table, n)
    tid, i = np.broadcast_arrays(np.asarray(tile, dtype=np.int64), np.asarray(index, dtype=np.int64))
    X = np.zeros(tid.shape, dtype=np.uint64)
    Y = np.zeros_like(X)
    for _ in range(depth):  # every level, the extra ones through nominated children (rank 0)
        c = table.order[tid, i & (r * r - 1)].astype(np.int64)
        tid = table.children[tid, c]
        X, Y = X * np.uint64(r) + (c & (r - 1)).astype(np.uint64), Y * np.uint64(r) + (c >> k).astype(np.uint64)
        i = i >> (2 * k)
    P, bits = fixed_np(table.points[tid, 0]).astype(np.uint64), depth * k
    lead = lambda D: (D << np.uint64(32 - bits)) & np.uint64(0xFFFFFFFF) if bits else np.uint64(0)  # noqa: E731
    return ((lead(X) | (P[..., 0] >> np.uint64(bits))).astype(np.uint32),
            (lead(Y) | (P[..., 1] >> np.uint64(bits))).astype(np.uint32))


def progressive_np(plan: Plan, keys, j, tile=None, symmetry=None, dim: int = 0, film_keys=None,
                   shift=None, owen_from=None, film_shape=None) -> np.ndarray:
    """Pixel samples ``j`` of a power-of-two-path dimension with keys ``(h0, h1, h2, h3)``:
    ``(len(j), 2)`` float32.  ``tile`` / ``symmetry`` replace ``h0 mod size`` / ``h1 & 7``.
    With a ``net_orthogonal`` plan, dimension ``dim`` >= 1 needs the film's keys.
    ``shift`` ``(kx, ky)`` replaces the shift of the digits below the uniform level by
    one of every digit, ``owen_from`` the uniform level where the nested scramble starts
    and ``film_shape`` the film's (tile, symmetry) (``screen_space='keys'``)."""
    h0, h1, h2, h3 = (np.uint32(np.asarray(h).reshape(())) for h in keys)
    table = plan.table
    tile = int(h0) % table.size if tile is None else tile
    sym = int(h1) & 7 if symmetry is None else symmetry
    if plan.net_orthogonal and 1 <= dim <= plan.paired_dimensions:
        if film_keys is None:
            raise ValueError("an orthogonal-array dimension (dim >= 1) needs film_keys (the keys of dimension 0)")
        idx = _net_orthogonal_index_np(plan, dim, keys, film_keys, j, tile, sym, film_shape)
    else:
        idx = scrambled_index_np(j, plan.count, plan.index_scramble, h1 >> np.uint32(3), h2)
    X, Y = _fixed_point(plan, tile, idx.astype(np.int64))
    X, Y = apply_symmetry_digits_np(X, Y, sym)
    if shift is not None:
        X, Y = X ^ np.uint32(shift[0]), Y ^ np.uint32(shift[1])
    elif plan.randomize != "none":  # the digital shift of the digits below the uniform level
        mask = np.uint32((0xFFFFFFFF >> plan.bits) if plan.bits < 32 else 0)
        X, Y = X ^ ((h2 ^ h0) & mask), Y ^ (h3 & mask)
    first = (plan.bits if owen_from is None else owen_from) + SHARED_SHIFT_DIGITS
    if plan.randomize == "owen" and first < 32:  # the nested scramble of every digit from b + 3 down
        X = owen_digits_np(X, first, 32, mix_np(h0 ^ np.uint32(OWEN_X)))
        Y = owen_digits_np(Y, first, 32, mix_np(h3 ^ np.uint32(OWEN_Y)))
    return np.stack([bits_to_float_np(X), bits_to_float_np(Y)], -1)


def _jitter_np(key, c) -> np.ndarray:
    """A uniform offset in [0, 1) per sample: a hash of the sequence's key and cell (float32)."""
    with np.errstate(over="ignore"):
        v = mix_np(mix_np(np.uint32(key) ^ np.uint32(JITTER)) + np.asarray(c, dtype=np.uint32))
    return bits_to_float_np(v)


def _in_cell_np(c, local, count: int) -> np.ndarray:
    """``(c + local) / count`` in float32, kept below the cell's upper edge (Dr.Jit divides
    by a scalar as a product with its float32 reciprocal)."""
    c, rcp = np.asarray(c).astype(np.float32), np.float32(1.0 / count)
    g = (c + np.minimum(local, ONE_MINUS)) * rcp
    up = ((c + np.float32(1)) * rcp).view(np.uint32) - np.uint32(1)
    return np.minimum(np.minimum(g, up.view(np.float32)), ONE_MINUS)


@functools.lru_cache(maxsize=8)
def offset_order_np(n: int) -> np.ndarray:
    """The order of the offsets inside the ``n`` 1D strata of a multi-jittered set: stratum
    ``g`` takes sub-stratum ``sigma(g)``, the rank of ``g``'s base-2 radical inverse among
    those of ``0 .. n-1`` (read-only uint32): neighbouring strata get offsets far apart, as
    in a van der Corput sequence.  The sampler rotates it uniformly per (pixel, dimension).

    >>> offset_order_np(5).tolist()                  # radical inverses 0, .5, .25, .75, .125
    [0, 3, 2, 4, 1]
    """
    n = integer("n", n, 1)
    sigma = np.empty(n, dtype=np.uint32)
    sigma[np.argsort(reverse_bits_np(np.arange(n), 32), kind="stable")] = np.arange(n, dtype=np.uint32)
    sigma.setflags(write=False)
    return sigma


def _strata(plan: Plan) -> tuple:
    """``plan.strata``, which a multi-jittered dimension needs (``ValueError`` if the plan has none)."""
    if plan.strata is None:
        raise ValueError(f"a plan of {plan.count} samples (a power of two) has no multi-jittered strata")
    return plan.strata


def _orthogonal_cell_np(plan: Plan, dim: int, key, film_keys) -> np.ndarray:
    """The cell of every pixel sample in dimension ``dim >= 1`` for ``N = s^2``, ``s`` an odd
    prime: columns ``pi(a + l b) + u`` and ``pi'(a + (l + 1) b) + v`` (mod ``s``) of the Bose
    orthogonal array over the film's cell ``(a, b)`` (Jarosz et al. 2019), ``l = 2k + 1``
    for the ``k``-th column pair, one to each of dimensions 1 .. ``plan.paired_dimensions``
    from a random start."""
    s = _strata(plan)[0]
    f0, f1, f2, _ = (np.uint32(np.asarray(h).reshape(())) for h in film_keys)
    c0 = index_np(np.arange(plan.count), plan.count, f1 >> np.uint32(3), f2).astype(np.int64)
    b, a = np.divmod(c0, s)
    q = (s - 1) // 2
    k = (dim - 1 + int(mul_hi_np(mix_np(f0 ^ np.uint32(OA_PAIR)), q))) % q
    lam = 2 * k + 1
    u, v = int(mul_hi_np(mix_np(key ^ np.uint32(OA_X)), s)), int(mul_hi_np(mix_np(key ^ np.uint32(OA_Y)), s))
    px = permute_kensler_np((a + lam * b) % s, s, mix_np(key ^ np.uint32(OA_PERM_X))).astype(np.int64)
    py = permute_kensler_np((a + (lam + 1) * b) % s, s, mix_np(key ^ np.uint32(OA_PERM_Y))).astype(np.int64)
    return ((py + v) % s) * s + (px + u) % s


def multijittered_np(plan: Plan, keys, j, dim: int = 0, film_keys=None, symmetry=None,
                     offset=None) -> np.ndarray:
    """Pixel samples ``j`` of a multi-jittered dimension (``plan.strata``) with keys ``(h0,
    h1, h2, h3)``: ``(len(j), 2)`` float32.  Cell ``pi(j) = (cx, cy)`` of the ``s x t``
    cells (or, for ``dim >= 1`` of an orthogonal plan, the orthogonal-array cell over the
    film's, whose keys are ``film_keys``), x-sub-stratum ``rho_x[cy] + tau_x`` (mod ``t``),
    y-sub-stratum ``rho_y[cx] + tau_y`` (mod ``s``), then a symmetry; inside its 1D stratum
    ``g`` of ``N``, each axis's offset is sub-stratum ``sigma(g) + r`` (mod ``N``) of ``N``
    (:func:`offset_order_np`, ``r`` a uniform rotation per axis), jittered."""
    (s, t, stride), N = _strata(plan), plan.count
    h0, h1, h2, h3 = (np.uint32(np.asarray(h).reshape(())) for h in keys)
    j = np.asarray(j, dtype=np.int64)
    c = index_np(j, N, h1 >> np.uint32(3), h2).astype(np.int64)
    if plan.orthogonal and 1 <= dim <= plan.paired_dimensions:
        if film_keys is None:
            raise ValueError("multijittered_np: dimensions after the film's take cells over the film's: "
                             "give film_keys (the keys of dimension 0)")
        c = _orthogonal_cell_np(plan, dim, h2, film_keys)[j]
    cy, cx = np.divmod(c, s)
    F = window_strata_np(plan.table, s, t, stride)
    w = int(h0) % F.shape[0]
    a, b = F[w, cy].astype(np.int64), F[w, t + cx].astype(np.int64)
    if plan.randomize == "none":  # the set as it is, offsets centred
        tx = ty = 0
        dx = dy = np.full(j.shape, 0.5, dtype=np.float32)
    else:
        tx, ty = int(mul_hi_np(h3, t)), int(mul_hi_np(mix_np(h3 ^ np.uint32(STRATA_Y)), s))
        dx, dy = _jitter_np(h0, c), _jitter_np(h0 ^ np.uint32(STRATA_Y), c)
    gx, gy = cx * t + (a + tx) % t, cy * s + (b + ty) % s  # the 1D strata of N, one sample each
    sym = int(h1) & 7 if symmetry is None else symmetry
    if s == t and sym & 4:
        gx, gy, dx, dy = gy, gx, dy, dx
    gx = N - 1 - gx if sym & 1 else gx
    gy = N - 1 - gy if sym & 2 else gy
    if plan.randomize != "none":  # the offsets inside the 1D strata: a permutation of N sub-strata
        sigma = offset_order_np(N).astype(np.uint64)
        rx, ry = (int(mul_hi_np(mix_np(h2 ^ np.uint32(k)), N)) for k in (OFFSET_X, OFFSET_Y))
        ix, iy = ((sigma[np.asarray(g, dtype=np.int64)] + np.uint64(r)) % np.uint64(N) for g, r in ((gx, rx), (gy, ry)))
        rcp = np.float32(1.0 / N)
        dx = (ix.astype(np.float32) + np.minimum(dx, ONE_MINUS)) * rcp
        dy = (iy.astype(np.float32) + np.minimum(dy, ONE_MINUS)) * rcp
    if offset is not None:  # a light dimension's lattice offset (:func:`split_strata`)
        dx = np.full(j.shape, offset, dtype=np.float32)
    return np.stack([_in_cell_np(gx, dx, N), _in_cell_np(gy, dy, N)], -1)


def delivered_np(plan: Plan, keys, j, dim: int = 0, film_keys=None, tile=None, symmetry=None,
                 offset=None) -> np.ndarray:
    """Pixel samples ``j`` of a progressive dimension ``dim`` as the ``art`` sampler delivers
    them: :func:`multijittered_np` where the plan has strata, else :func:`progressive_np`.
    In the light group (1 <= ``dim`` <= ``plan.light_end``) of a plan with ``split``, x's
    offsets inside its strata are ``offset`` (:func:`split_offset_np`)."""
    M = plan.split if 1 <= dim <= plan.light_end else 0
    if M and offset is None:
        raise ValueError(f"delivered_np: light dimension {dim} of a plan with emitter_count="
                         f"{plan.emitter_count} needs its lattice offset (split_offset_np)")
    if plan.strata:
        return multijittered_np(plan, keys, j, dim, film_keys, symmetry, offset if M else None)
    x = progressive_np(plan, keys, j, tile, symmetry, dim, film_keys)
    if M:  # M a power of two: the stratum floor(x M) is exact
        x[:, 0] = _in_cell_np(np.floor(x[:, 0] * np.float32(M)), np.float32(offset), M)
    return x


def fold_stratified(a, m: int, key, shift_key):
    """The 32-bit digits of a 1D draw of index ``a`` of ``N = 2^m`` (NumPy uint32 or Dr.Jit
    UInt32): ``u = (q + f) / 4`` with ``f``'s leading ``m`` digits a bijection of the
    stratum ``s = a xor r`` (its bits above the lowest two in van der Corput order, then
    those two), a jitter below them, and quarter ``q = brev2(s mod 4) xor k``; the jitter
    is a hash of ``key`` and ``a``, and ``r`` (``m`` digits) and ``k`` (two) come from
    ``shift_key``.

    Both ``u`` and ``frac(4 u) = f`` put one sample in each of the N strata, and every
    offset inside them is drawn apart: Mitsuba's spectral variants trace a sample's four
    wavelengths at ``u + i/4``, so the pixel's 4N wavelengths are stratified too, where a
    shifted lattice ``δ + i/N`` repeats them (at N = 4, one set for every sample) and a
    nested scramble of ``u`` alone leaves ``frac(4 u)`` unstratified.  Uniform whatever
    ``a``: the uniform shift ``r`` and the jitter make ``f`` uniform, and the uniform ``k``
    makes ``q`` uniform and independent of it.

    >>> a = np.arange(4, dtype=np.uint32)
    >>> u = fold_stratified(a, 2, np.uint32(7), np.uint32(0)) / 2**32
    >>> sorted((u * 4).astype(int).tolist()), sorted((u * 16 % 4).astype(int).tolist())
    ([0, 1, 2, 3], [0, 1, 2, 3])
    """
    if isinstance(a, np.ndarray):
        UInt, mixer, brev = np.uint32, mix_np, lambda v: reverse_bits_np(v, 32).astype(np.uint32)
    else:
        import drjit as dr
        UInt, mixer, brev = type(a), mix, dr.brev
    with np.errstate(over="ignore"):
        jitter = mixer(mixer(key ^ UInt(JITTER)) + a)
        stratum = a ^ (mixer(shift_key ^ UInt(OFFSET_X)) >> UInt(32 - m)) if m else a
    # f's digits: the stratum's bits above its lowest two in van der Corput order, then those
    # two (which the quarter's digits repeat, reversed): u's leading digits are then the
    # index's from the lowest, so every power-of-two prefix of the table's order
    # (index_scramble='none') is stratified too
    f = (brev(stratum >> UInt(2)) | ((stratum & UInt(3)) << UInt(32 - m)) | (jitter >> UInt(m))) if m else jitter
    q = (brev(stratum) >> UInt(30)) ^ (shift_key >> UInt(30))
    return (q << UInt(30)) | (f >> UInt(2))


def draw_1d_np(plan: Plan, seed: int, pixel: int, dim: int, j) -> np.ndarray:
    """Pixel samples ``j`` of the ``art`` sampler's 1D draw (``next_1d``) in dimension
    ``dim`` of ``pixel`` under sampler seed ``seed``: float32, bit for bit (per-pixel
    order, no ``screen_space``).

    Power-of-two counts: :func:`fold_stratified` of the scrambled index -- ``u`` and
    ``frac(4 u)`` both stratified, each offset drawn apart (a digital shift would repeat
    one offset δ + i/N).  Other counts: stratum pi(j) of N (for an orthogonal plan,
    dimensions 1 .. ``paired_dimensions`` read their array cell's strata), jittered; for
    odd N inside one random quarter of the strata (``4 c mod N`` is then a permutation, so
    ``frac(4 u)`` is stratified too).

    >>> import art_core
    >>> plan = Plan.make(art_core.load_table(), 4)
    >>> u = draw_1d_np(plan, seed=1, pixel=0, dim=2, j=range(4))
    >>> sorted((u * 4).astype(int).tolist()), len(set((u * 4) % 1))   # stratified, offsets apart
    ([0, 1, 2, 3], 4)
    """
    h0, h1, h2, h3 = (np.uint32(np.asarray(h).reshape(())) for h in pixel_keys(seed, pixel, dim ^ SALT_1D))
    j, N = np.asarray(j, dtype=np.uint32), plan.count
    if plan.strata:
        c = index_np(j, N, h1, h2).astype(np.int64)
        if plan.orthogonal and 1 <= dim <= plan.paired_dimensions:
            s = plan.strata[0]
            oc = _orthogonal_cell_np(plan, dim, h2, pixel_keys(seed, pixel, 0))[j.astype(np.int64)]
            c = (oc % s) * s + oc // s
        jitter = _jitter_np(h0, c)
        if N % 2:  # odd N: the offsets in one random quarter of the strata, so frac(4u) is stratified too
            jitter = (np.float32(h3 >> np.uint32(30)) + jitter) * np.float32(0.25)
        return _in_cell_np(c, jitter, N)
    i = scrambled_index_np(j, N, plan.index_scramble, h1, h2)
    return bits_to_float_np(fold_stratified(i, (N - 1).bit_length(), h0, h3))


# ---------------------------------------------------------------------------------
# scipy.stats.qmc-style engine
# ---------------------------------------------------------------------------------

class ART:
    """ART samples in [0, 1)^2, ``scipy.stats.qmc`` style: the progressive randomized ART
    sequence, or one pixel's dimension of the ``art`` sampler.

    Without ``sample_count``, the engine is the progressive sequence of one randomized
    top-level tile (Algorithm 2, the table's own order): :meth:`random` may be called any
    number of times, every prefix of 4^m samples (2 x 2 tables; 16^m for 4 x 4) has one
    point in each 2^-m x 2^-m cell, and every sample is exactly uniform (a random tile and
    symmetry, a digital shift of the digits below the level at which that is uniform, and
    nested scrambling below).

    With ``sample_count=N``, ``ART(seed=s, pixel=p, dimension=d, ...).random(N)`` is, float32
    value for float32 value, what the Mitsuba sampler ``art`` with ``sample_count=N`` and
    the same ``projections``, ``randomize`` and ``index_scramble`` delivers to dimension
    ``d`` of pixel ``p`` under seed ``s`` (mode ``progressive``, or a dimension outside the
    light group): N samples of one randomized set of the table (:func:`delivered_np`),
    drawn in one or several calls.

    Parameters
    ----------
    table : str, path or Table, optional
        A shipped table name (default: the first of :func:`art_core.tables`),
        a table file, or a :class:`Table`.
    seed : None, int or numpy.random.Generator
        An int in [0, 2^32) is the sampler's seed (its ``seed`` parameter plus the seed
        passed to ``Sampler.seed``); None or a Generator draws one.
    sample_count : int, optional
        The sampler's ``sample_count`` N, the size of the set; None (default): the
        progressive sequence, of up to :attr:`PROGRESSIVE_LIMIT` samples.
    pixel, dimension : int
        The pixel (lane ``pixel * samples_per_pass + j``) and the sampler's dimension.
    projections, randomize, index_scramble : str, optional
        As for the sampler (defaults equal; the progressive sequence takes
        ``projections='table'`` and ``index_scramble='none'``, the only ones it has):
        ``randomize='none', projections='table', index_scramble='none'`` gives the table's
        own points in sequence order.
    light_samples : int
        The sampler's ``light_samples`` k (default 1): dimensions 1 .. k are its light
        group, which the orthogonal-array pairing covers (:func:`paired_dimensions`).
    emitter_count : int
        The sampler's ``emitter_count`` (default 1): with several emitters the light
        group's x offsets may form a lattice (:func:`split_strata`).
    tile : int, optional
        This top-level tile instead of the keyed one (power-of-two sets).
    symmetry : int in 0..7, optional
        This symmetry instead of the keyed one (0 = identity).

    Examples
    --------
    >>> from art_core import ART
    >>> engine = ART(seed=7)               # the progressive sequence
    >>> a, b = engine.random(4), engine.random(12)
    >>> x = np.concatenate([a, b])         # 16 samples: one in each 1/4 x 1/4 cell
    >>> len({(int(u * 4), int(v * 4)) for u, v in x})
    16
    >>> pixel = ART(seed=7, sample_count=16).random(16)   # one pixel of the sampler: a (0, 4, 2)-net
    >>> len(set((pixel[:, 0] * 16).astype(int)))
    16
    """

    d = 2

    #: Samples computed per block by :meth:`random` (bounds its temporaries).
    CHUNK = 1 << 20
    #: Most samples one :meth:`random` call returns (``(n, 2)`` float64: 256 MiB).
    MAX_DRAW = 1 << 24
    #: Length of the progressive sequence (Algorithm 2 unrolled to 24 binary digits per axis).
    PROGRESSIVE_LIMIT = 1 << 24

    def __init__(self, table=None, seed=None, *, sample_count: int | None = None, pixel: int = 0,
                 dimension: int = 0, projections: str | None = None, randomize: str = "owen",
                 index_scramble: str | None = None, light_samples: int = 1, tile: int | None = None,
                 symmetry: int | None = None, emitter_count: int = 1):
        self.table = load_table(table)
        if seed is None or isinstance(seed, np.random.Generator):
            seed = int(np.random.default_rng(seed).integers(2**32))
        self.seed = integer("seed", seed, 0, 2**32 - 1, who="ART")
        self.pixel = integer("pixel", pixel, 0, 2**32 - 1, who="ART")
        self.dimension = integer("dimension", dimension, 0, 2**32 - 1, who="ART")
        self.keys = pixel_keys(self.seed, self.pixel, self.dimension)
        self._film_keys = pixel_keys(self.seed, self.pixel, 0)
        Plan.make(self.table, 1, projections or "auto", randomize, index_scramble or "permute")  # names checked
        self.progressive = sample_count is None
        if self.progressive:
            for name, value, only in (("projections", projections, "table"),
                                      ("index_scramble", index_scramble, "none")):
                if value not in (None, only):
                    raise ValueError(f"ART: the progressive sequence (no sample_count) is the table's own order, "
                                     f"{name}={only!r}; {name}={value!r} makes a set of N samples: give sample_count")
            projections, index_scramble = "table", "none"
        self._options: dict[str, Any] = dict(
            projections=projections or "auto", randomize=randomize, index_scramble=index_scramble or "permute",
            light_end=integer("light_samples", light_samples, 1, who="ART"),
            emitter_count=integer("emitter_count", emitter_count, 1, 1 << 20, who="ART"))
        self._offset = split_offset_np(self.seed, self.pixel, self.dimension)
        # the dimensions after the film's read the table's light flips (where shipped)
        self._dim_table = self.table if self.dimension == 0 else light_table(self.table)
        self._options["film_table"] = self.table
        self.tile = int(self.keys[0]) % self.table.size
        self.symmetry = int(self.keys[1]) & 7
        self._tile = self._symmetry = None
        if tile is not None:
            self.tile = self._tile = integer("tile", tile, 0, self.table.size - 1, who="ART")
        if symmetry is not None:
            self.symmetry = self._symmetry = integer("symmetry", symmetry, 0, 7, who="ART")
        count = self.PROGRESSIVE_LIMIT if sample_count is None else sample_count
        self.plan = Plan.make(self._dim_table, count, **self._options)
        self.num_generated = 0

    @property
    def sample_count(self) -> int | None:
        """The set's size N, or None for the progressive sequence."""
        return None if self.progressive else self.plan.count

    def __repr__(self):
        return (f"ART(table={self.table.name!r}, seed={self.seed}, pixel={self.pixel}, dimension={self.dimension}, "
                f"sample_count={self.sample_count}, num_generated={self.num_generated})")

    def _left(self) -> int:
        return self.plan.count - self.num_generated

    def random(self, n: int = 1) -> np.ndarray:
        """The next ``n`` samples, shape ``(n, 2)``, float64 (holding the sampler's float32 values)."""
        n = integer("n", n, 0, self.MAX_DRAW, who="ART.random", why="samples per call; draw more in several calls")
        if n > self._left():
            what = (f"the progressive sequence has {self.plan.count}" if self.progressive else
                    f"a pixel of the sampler has sample_count={self.sample_count}")
            raise ValueError(f"ART.random: {what} samples; {self.num_generated} were drawn, so at most "
                             f"{self._left()} remain, not {n}")
        out = np.empty((n, 2))
        for lo in range(0, n, self.CHUNK):
            j = np.arange(self.num_generated + lo, self.num_generated + min(n, lo + self.CHUNK))
            out[lo:lo + len(j)] = delivered_np(self.plan, self.keys, j, self.dimension, self._film_keys,
                                               self._tile, self._symmetry, self._offset)
        self.num_generated += n
        return out

    def reset(self) -> "ART":
        """Back to the first sample of the same sequence or set."""
        self.num_generated = 0
        return self

    def fast_forward(self, n: int) -> "ART":
        """Skip ``n`` samples."""
        n = integer("n", n, 0, self._left(), who="ART.fast_forward")
        self.num_generated += n
        return self
