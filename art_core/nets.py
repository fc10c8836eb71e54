"""Blue-noise nets: the free flips of the net projections chosen for spacing (paper §4.4).

The net projection (:func:`~art_core.sequence.stratify_projections` with ``nets``)
makes the first ``N = 2^m`` samples of every tile a (0, m, 2)-net by nested (Owen)
flips of the leading digits, each chosen to follow the table's own points.  Any nested
flip keeps the net, its 1D strata and the ranked offsets inside them, so those of the
digits the sampler keeps -- above the uniform level ``b = m / 2`` and the
:data:`SHARED_SHIFT_DIGITS` below it that only a shared digital shift randomizes -- are
free to serve spacing instead.  :func:`optimize` searches them locally: a move swaps the
two halves of one dyadic interval of one axis (one node of the nested scramble) and is
kept where it lowers the overlap energy ``sum max(0, r0 - |p_i - p_j|)^2`` of the set,
averaged over digital shifts of the digits below ``b`` (what the sampler applies), plus,
where :data:`MOMENT` weighs it, a penalty on the set's bilinear moment
``mean (x - 1/2)(y - 1/2)``: a net integrates x and y alone to within its strata, but not
``x y``, which a smooth integrand (the irradiance of a large light) sees.  The shipped
flips weigh it nowhere (see ``docs/reference/tables.md``: it helps light dimensions and costs the
film's).

Only even ``m`` (:data:`SPACED_M`): there a single net puts ``2^(m-2b)`` points in every
``2^-b x 2^-b`` square, so the sampler's uniform level holds whatever the flips; odd ``m``
owe one more level to the superposition of all tiles, which per-tile moves would break.

The chosen flips are stored as the nested scramble that maps the closest-flip projection
to the spaced one (:class:`NetFlips`, ``art_core/tables/nets/<table>.npz``), built by
``scripts/build_tables.py --nets`` from a recorded seed, with a checksum of their own and
their table's, both verified on load.  :func:`~art_core.sequence.prefix_np` applies them.
"""

from __future__ import annotations

import numpy as np

from .analysis import hexagonal_spacing
from .flips import (  # noqa: F401  (the flips as data, also reachable from here)
    NETS_DIR,
    NETS_FORMAT,
    SHARED_SHIFT_DIGITS,
    SPACED_M,
    NetFlips,
    apply_flips,
    flips_between,
    flips_variant,
    free_depth,
    load_flips,
    net_flips,
)
from .sequence import prefix_np
from .table import Table, load_table

__all__ = ["NetFlips", "SPACED_M", "SHARED_SHIFT_DIGITS", "SHIPPED_NETS", "LIGHT_MOMENT", "build_flips", "load_flips",
           "reusable", "net_flips", "free_depth", "optimize", "apply_flips", "flips_between", "shipped_table"]

#: The shipped flips: ``table`` (its own) or ``table.variant`` (:data:`~art_core.flips.VARIANTS`)
#: -> recorded build parameters.  The ``light`` variants, for the dimensions after the
#: film's, weigh the bilinear moment at N = 4 and 16 (the other sizes keep the table's
#: own flips: at 64 the weight helped one scene and cost two; see ``docs/reference/tables.md``).
LIGHT_MOMENT = {2: 2.0, 4: 2.0}
SHIPPED_NETS = {"art64_4x4_rooks": {"seed": 20261215, "sweeps": 2}, "art64_4x4": {"seed": 20261216, "sweeps": 2},
                "art64_2x2": {"seed": 20261217, "sweeps": 2}, "art64_2x2_rooks": {"seed": 20261218, "sweeps": 2},
                **{f"{name}.light": {"seed": seed, "sweeps": 2, "ms": tuple(LIGHT_MOMENT), "moment": LIGHT_MOMENT}
                   for name, seed in (("art64_4x4", 20261219), ("art64_4x4_rooks", 20261220),
                                      ("art64_2x2", 20261221), ("art64_2x2_rooks", 20261222))}}
#: Shift keys the energy averages over, per ``m`` (fewer where the sets are larger).
KEYS = {2: 512, 4: 32, 6: 8, 8: 4, 10: 4}
#: Overlap radius of the energy per ``m``, in units of the hexagonal spacing of N points
#: (smaller at 1024, where the nested scramble's digits come closest to that spacing).
R0 = {2: 0.9, 4: 0.9, 6: 0.9, 8: 0.9, 10: 0.7}
#: Weight per ``m`` of the set's bilinear moment in the energy, ``MOMENT[m] N^2 sum_k c_k^2``
#: with ``c_k = mean (x - 1/2)(y - 1/2)`` under shift key ``k``: the error of the set on
#: ``f = x y``, which a smooth integrand's cross term sees (0: spacing alone, the shipped
#: build; 2 at m = 4 was measured, see ``docs/reference/tables.md``).
MOMENT = {2: 0.0, 4: 0.0, 6: 0.0, 8: 0.0, 10: 0.0}


def _keys(rng, K, b):
    return rng.integers(0, 2**32, size=(K, 2), dtype=np.uint64) & np.uint64(0xFFFFFFFF >> b)


def _positions(W):
    """The sampler's 24 digits of the 32-bit digits ``W`` as float32 (exact)."""
    return (W >> np.uint64(8)).astype(np.float32) * np.float32(2.0**-24)


def _layout(F, keys, b: int):
    """The shifted digits ``W`` ``(K, T, N, 2)``, float positions ``P`` (the sampler's 24
    digits), the ``2^-b`` squares ``cx, cy`` (``(K, T, N)``, from 1) and the grid
    ``(K, T, 2^b + 2, 2^b + 2)`` square -> its point (-1: none) of the nets ``F`` under
    the shift ``keys``."""
    G, N = 1 << b, F.shape[1]
    W = F[None] ^ keys[:, None, None, :]
    P = _positions(W)
    cx, cy = ((W[..., a] >> np.uint64(32 - b)).astype(np.int64) + 1 for a in (0, 1))
    K, T = W.shape[:2]
    grid = np.full((K, T, G + 2, G + 2), -1, dtype=np.int64)
    grid[np.arange(K)[:, None, None], np.arange(T)[None, :, None], cy, cx] = np.arange(N)
    return W, P, cx, cy, grid


def _overlap(P, Q, r0):
    return np.maximum(np.float32(0), r0 - np.sqrt(((P - Q) ** 2).sum(-1))) ** 2


def _shifted_moment(F, keys):
    """:func:`_moment` of the nets ``F`` (``(T, N, 2)`` 32-bit digits) under the shift ``keys``."""
    return _moment(_positions(F[None] ^ keys[:, None, None, :]))


def _moment(P):
    """``(K, T)`` bilinear moment ``c = mean (x - 1/2)(y - 1/2)`` of the shifted positions ``P``
    (``(K, T, N, 2)``), in float64: a net integrates x and y alone to within its strata, and
    ``c`` is its error on ``x y``."""
    return ((P[..., 0].astype(np.float64) - 0.5) * (P[..., 1] - 0.5)).mean(-1)


def _energy(F, keys, m: int, r0) -> np.ndarray:
    """(T,) overlap energy of the nets ``F`` (``(T, 2^m, 2)`` 32-bit digits, ``m`` even),
    summed over the shift ``keys`` (``(K, 2)``).  A net has one point in every
    ``2^-b x 2^-b`` square (``b = m / 2``) and ``r0`` is below that side, so each point
    meets only the points of its 8 neighbouring squares."""
    W, P, cx, cy, grid = _layout(F, keys, m // 2)
    k, t = np.arange(W.shape[0])[:, None, None], np.arange(W.shape[1])[None, :, None]
    E = np.zeros(W.shape[1])
    for dy, dx in ((0, 1), (1, -1), (1, 0), (1, 1)):                              # every pair once
        j = grid[k, t, cy + dy, cx + dx]
        Q = np.take_along_axis(P, np.maximum(j, 0)[..., None], 2)
        E += np.where(j >= 0, _overlap(P, Q, r0), 0).sum((0, 2))
    return E


_NEIGHBOURS = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx]


def _deep_delta(L, F, a: int, d: int, p: int, r0):
    """Energy change, per tile, of flipping digit ``d`` (at or below the uniform level
    ``b``: no point leaves its ``2^-b`` square) of axis ``a`` for the points whose leading
    ``d`` digits are ``p``: only the pairs with a moved point change.  ``L``: the
    :func:`_layout` of ``F`` (under the shift keys).  Returns the change and the moved points ``(T, n)``."""
    W, P, cx, cy, grid = L
    K, T, N = W.shape[:3]
    moved = (F[..., a] >> np.uint64(32 - d)) == np.uint64(p)                      # (T, N): N / 2^d per tile
    S = np.nonzero(moved)[1].reshape(T, -1)
    k, t = np.arange(K)[:, None, None], np.arange(T)[None, :, None]
    h = np.float32(2.0 ** -(d + 1))
    step = lambda Wa: np.where((Wa >> np.uint64(31 - d)) & np.uint64(1), -h, h)  # noqa: E731  the flip, in x

    def after(Pt, Wt):
        out = Pt.copy()
        out[..., a] += step(Wt[..., a])
        return out

    Ps, Ws = P[k, t, S], W[k, t, S]                                                 # (K, T, n, 2)
    Ps2 = after(Ps, Ws)
    delta = np.zeros(T)
    for dy, dx in _NEIGHBOURS:
        j = grid[k, t, cy[k, t, S] + dy, cx[k, t, S] + dx]                          # (K, T, n)
        jj = np.maximum(j, 0)
        Q, Wq = P[k, t, jj], W[k, t, jj]
        both = moved[np.arange(T)[None, :, None], jj]
        Q2 = np.where(both[..., None], after(Q, Wq), Q)
        w = np.where(j < 0, np.float32(0), np.where(both, np.float32(0.5), np.float32(1)))
        delta += (w * (_overlap(Ps2, Q2, r0) - _overlap(Ps, Q, r0))).sum((0, 2))
    dc = (_moment(Ps2) - _moment(Ps)) * (Ps.shape[2] / N)                         # (K, T)
    return delta, S, dc


def optimize(F, m: int, keys, sweeps: int = 2, progress: bool = False, chunk: int = 256,
             moment: float | None = None) -> np.ndarray:
    """Local search over the free flips of the nets ``F`` (``(T, 2^m, 2)`` 32-bit digits, ``m`` even).

    Every move flips digit ``d < free_depth(m)`` of one axis for the points whose leading
    ``d`` digits of that axis are ``p`` (one node of a nested scramble: the net stays a net),
    in every tile where it lowers the overlap energy summed over the shift ``keys``
    (``(K, 2)`` XOR masks of the digits below the uniform level), plus the bilinear moment
    ``w N^2 sum_k c_k^2`` (:func:`_moment`; ``w = moment``, by default :data:`MOMENT` ``[m]``).  ``sweeps`` passes over
    all nodes, depth by depth.  A move above the uniform level is scored on the whole
    set, one below it on the pairs of the points it moves (:func:`_deep_delta`).  Each
    tile's set is searched on its own, ``chunk`` tiles at a time.  Returns the new digits
    (the input is not changed).
    """
    F = np.array(F, dtype=np.uint64)
    T, N = F.shape[:2]
    if m % 2 or N != 1 << m:
        raise ValueError(f"optimize needs nets of 2^m points, m even, got {N} points, m={m}")
    r0, b = np.float32(R0[m] * hexagonal_spacing(N)), m // 2
    moves = [(a, d, p) for a in (0, 1) for d in range(free_depth(m)) for p in range(1 << d)] * sweeps
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=len(moves) * T, desc=f"spaced nets N={N}", unit="tile-move", leave=False, unit_scale=True)
    mu = (MOMENT[m] if moment is None else float(moment)) * N * N   # the moment's weight
    for lo in range(0, T, chunk):
        Fc = F[lo:lo + chunk]                                         # a view: F changes in place
        E, L, C = None, None, None                                    # overlap energy, layout, moment of Fc
        for a, d, p in moves:  # digit d of the points whose leading d digits (axis a) are p
            bit = np.uint64(1 << (31 - d))
            if d < b:  # whole squares move: score the set
                E = _energy(Fc, keys, m, r0) if E is None else E
                C = (_shifted_moment(Fc, keys) if mu else np.zeros((len(keys), len(Fc)))) if C is None else C
                top = Fc[..., a] >> np.uint64(32 - d)                     # values < 2^32: 0 at d = 0
                G = Fc.copy()
                G[..., a] ^= np.where(top == np.uint64(p), bit, np.uint64(0))
                E2, C2 = _energy(G, keys, m, r0), (_shifted_moment(G, keys) if mu else C)  # unweighted: not scored
                ok = E2 + mu * (C2 ** 2).sum(0) < E + mu * (C ** 2).sum(0)
                Fc[ok], E[ok], C[:, ok], L = G[ok], E2[ok], C2[:, ok], None
            else:      # inside their squares: score the moved pairs
                L = _layout(Fc, keys, b) if L is None else L
                C = (_moment(L[1]) if mu else np.zeros((len(keys), len(Fc)))) if C is None else C
                delta, S, dc = _deep_delta(L, Fc, a, d, p, r0)
                ok = np.nonzero(delta + mu * ((C + dc) ** 2 - C ** 2).sum(0) < 0)[0]
                if ok.size:
                    rows, cols = ok[:, None], S[ok]
                    Fc[rows, cols, a] ^= bit
                    W, P = L[0], L[1]
                    W[:, rows, cols, a] ^= bit
                    P[:, rows, cols, a] = _positions(W[:, rows, cols, a])
                    C[:, ok] += dc[:, ok]
                E = None
            if bar is not None:
                bar.update(len(Fc))
    if bar is not None:
        bar.close()
    return F


def shipped_table(name: str) -> Table:
    """The table an entry of :data:`SHIPPED_NETS` builds for: ``table`` or ``table.variant``
    (:func:`~art_core.flips.flips_variant` of the shipped table)."""
    base, _, variant = name.partition(".")
    return flips_variant(load_table(base), variant)


def _weights(moment, ms) -> dict:
    """The moment's weight per ``m``: ``moment[m]`` where given, else :data:`MOMENT`."""
    return {m: float((moment or {}).get(m, MOMENT[m])) for m in ms}


def _provenance(seed: int, sweeps: int, ms, moment=None) -> dict:
    w = _weights(moment, ms)
    return {"builder": "art_core.nets.build_flips", "seed": int(seed), "sweeps": int(sweeps),
            "R0": {str(m): R0[m] for m in ms}, "keys": {str(m): KEYS[m] for m in ms},
            "moment": {str(m): w[m] for m in ms}}


def _built_as(prov: dict, m: int) -> tuple:
    """What the search for ``2^m`` depends on, from a provenance: seed, sweeps, radius, keys
    and the moment's weight (0 where a provenance predates it)."""
    return (prov.get("seed"), prov.get("sweeps"), prov.get("R0", {}).get(str(m)), prov.get("keys", {}).get(str(m)),
            prov.get("moment", {}).get(str(m), 0.0))


def reusable(flips: NetFlips, table: Table, seed: int, sweeps: int = 2, ms=SPACED_M, moment=None):
    """The prefixes of ``flips`` built for ``table`` with this seed, sweeps, today's
    :data:`R0` and :data:`KEYS` and the moment's weights (``moment``, else :data:`MOMENT`)
    (None if none): what ``build_flips(reuse=...)`` may take instead of searching again."""
    if flips.table_checksum != table.checksum():
        return None
    keep = {m: f for m, f in flips.flips.items() if m in KEYS and m in ms and
            _built_as(flips.provenance, m) == _built_as(_provenance(seed, sweeps, (m,), moment), m)}
    return NetFlips(flips.table, flips.table_checksum, keep, flips.provenance) if keep else None


def build_flips(table: Table, seed: int, sweeps: int = 2, ms=SPACED_M, tiles=None,
                progress: bool = False, reuse=None, moment=None) -> NetFlips:
    """Spaced nets of ``table`` for the prefixes ``2^m``, ``m`` in ``ms`` (even):
    :func:`optimize` from the closest-flip projection, :data:`KEYS` shift keys drawn
    from ``(seed, m)``, the moment weighed by ``moment[m]`` (default :data:`MOMENT`).
    Every tile's set is optimized on its own: ``tiles`` (indices) builds those rows
    alone, as the whole build would.  ``reuse`` (a :class:`NetFlips` of this table): its
    flips for the ``m`` it holds with this seed, sweeps, radius, keys and weight are taken
    instead of searched again -- each ``m`` is its own search, so the result is the full
    build's."""
    flips = {}
    rows = slice(None) if tiles is None else np.asarray(tiles)
    for m in ms:
        if m not in KEYS:
            raise ValueError(f"spaced nets exist for m in {sorted(KEYS)} (N = 4 ... 1024), got m={m}")
        if reuse is not None and m in reuse.flips:
            want = _provenance(seed, sweeps, (m,), moment)
            if reuse.table_checksum != table.checksum() or _built_as(reuse.provenance, m) != _built_as(want, m):
                raise ValueError(f"reuse: the flips of m={m} were built for another table or configuration "
                                 f"({reuse.provenance}), this build is {want}")
            flips[m] = reuse.flips[m][rows]
            continue
        start = prefix_np(table, 1 << m, "nets", spaced=False)[rows]
        keys = _keys(np.random.default_rng([seed, m]), KEYS[m], m // 2)
        final = optimize(start, m, keys, sweeps=sweeps, progress=progress, moment=_weights(moment, (m,))[m])
        flips[m] = np.stack([flips_between(start[..., a], final[..., a], m, free_depth(m)) for a in (0, 1)], 1)
    return NetFlips(table.name, table.checksum(), flips, _provenance(seed, sweeps, ms, moment))


