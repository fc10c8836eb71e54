"""Adaptive ART in Dr.Jit (paper §5.2): the level-by-level descent of
:func:`~art_core.adaptive.adaptive_sample_np` with one kernel per level, and its
benchmark.  Returns the same samples in the same order as the NumPy reference."""

from __future__ import annotations

import weakref

import numpy as np

from .adaptive_setup import MAX_POINTS, AdaptiveSamples, _check_active, _Setup
from .density import _EPS_PX, Density, synthetic_image
from .table import derived, load_table

__all__ = ["adaptive_sample", "benchmark_adaptive"]

_dev_density: weakref.WeakKeyDictionary[Density, dict[str, dict]] = weakref.WeakKeyDictionary()


def _backend(backend):
    import importlib

    import drjit as dr
    if isinstance(backend, str):
        if backend not in ("llvm", "cuda", "llvm_ad", "cuda_ad"):
            raise ValueError(f"backend must be 'llvm', 'cuda', 'llvm_ad' or 'cuda_ad', got {backend!r}")
        mod = importlib.import_module("drjit." + backend.replace("_ad", ".ad"))
    else:
        mod = backend
    if not hasattr(mod, "Float64") or not hasattr(mod, "UInt32"):
        raise ValueError(f"backend must be a Dr.Jit array module such as drjit.llvm, got {backend!r}")
    from .device import _check_uint
    _check_uint(mod.UInt32(0), "backend")  # refuses a broken LLVM before any kernel compiles
    return dr, mod


def _device_points(table, m):
    per = derived(table, "adaptive points")  # {module name: (px, py)}
    if m.__name__ not in per:
        import drjit as dr
        px, py = m.Float64(table.points[:, 0, 0]), m.Float64(table.points[:, 0, 1])
        dr.make_opaque(px, py)
        per[m.__name__] = (px, py)
    return per[m.__name__]


def _device_density(dens, m, q):
    import drjit as dr
    per = _dev_density.setdefault(dens, {}).setdefault(m.__name__, {})
    key = ("level", q)
    if key not in per:
        per[key] = m.Float32(dens.levels[q].ravel())
        dr.make_opaque(per[key])
    if dens.kind == "image" and "image" not in per:
        per["image"] = m.Float32(dens.image.ravel())
        dr.make_opaque(per["image"])
    return per


def adaptive_sample(density, n, *, table=None, rect=None, tile_size=None, origin=(0, 0),
                    shift=(0.0, 0.0), dither: float = 0.5, region=None,
                    max_points: int = MAX_POINTS, periodic: bool = False,
                    backend="llvm", numpy: bool = True, expansion: str = "auto") -> AdaptiveSamples:
    """Dr.Jit version of :func:`adaptive_sample_np`: the same samples, in the same order.

    Level by level, one kernel visits the children of the active sub-tiles and
    decides, per child, whether its point is kept and whether its sub-tree can
    hold kept samples; ``dr.compress`` then compacts both, the kept samples are
    written straight into preallocated outputs, and the new active sub-tiles
    count their viable children (no Python branching on array values; the
    density is an image gather or the traced ``drjit_fn``/callable on
    ``Float64`` arrays).  Every per-call and per-level constant is opaque, so
    the kernels compile once and are reused by every level and every call.

    Parameters
    ----------
    As :func:`adaptive_sample_np`, plus
    backend : 'llvm' (default), 'cuda', or a Dr.Jit array module
    numpy : return NumPy arrays (default) or keep Dr.Jit arrays (points as
        ``Array2f``, float32; ``index``/``tile`` ``UInt32``; ``value`` ``Float32``)
    expansion : 'full' evaluates all ``r^2`` children of an active sub-tile (masking
        the ones the reference skips), 'compact' only the viable ones (a prefix sum maps
        slots to parents); 'auto' (default): full for 2x2, compact for larger ratios
        (measured faster each way).  Same result either way.

    >>> from art_core import random_table
    >>> a = adaptive_sample(lambda x, y: 0.1 + x * x, 400, table=random_table(5, 2))  # doctest: +SKIP
    """
    S = _Setup(density, n, table, rect, tile_size, origin, shift, dither, region, max_points, periodic)
    if expansion not in ("auto", "full", "compact"):
        raise ValueError(f"expansion must be 'auto', 'full' or 'compact', got {expansion!r}")
    compact = expansion == "compact" or (expansion == "auto" and S.r2 > 4)
    dr, m = _backend(backend)
    from .device import _array2f
    F32, UInt, Bool = m.Float32, m.UInt32, m.Bool
    g, dens = S.grid, S.density
    with dr.scoped_set_flag(dr.JitFlag.FastMath, False):  # the NumPy reference's float64 arithmetic
        kern = _LevelKernels(S, dr, m)
        # outputs, preallocated (grown if ever needed) and shrunk at the end
        expect = S.n * min(1.0, dens.mass_upper(S.query) / dens.integral)
        cap = min(S.hard_cap, int(expect * 1.02) + 4096)
        kinds = (F32, F32, UInt, UInt, F32)
        outs = [dr.empty(T, cap) for T in kinds]
        total = visited = max_active = peak = 0
        ab0 = np.arange(g.count) % g.tx | (np.arange(g.count) // g.tx) << 16
        state = (UInt(g.ids.astype(np.uint32)), dr.zeros(UInt, g.count), dr.zeros(UInt, g.count),
                 UInt(ab0.astype(np.uint32)))
        new, via = dr.full(Bool, True, g.count), None
        parent = plv = ex = None
        L = 0
        while True:
            lv = kern.level(L)
            Wc = dr.width(state[0])
            visited += Wc
            emit, descend, bad = kern.decide(lv, *state, new, via)
            dr.eval(emit, descend) if bad is None else dr.eval(emit, descend, bad)
            if bad is not None and dr.any(bad)[0]:
                raise ValueError(f"density function returned negative or NaN values at sample points (level {L})")
            ie, idd = dr.compress(emit), dr.compress(descend)
            E, Wn = dr.width(ie), dr.width(idd)
            if total + E > S.hard_cap:
                raise ValueError(f"the adaptive set exceeds {S.hard_cap} samples (max_points = {S.max_points}); "
                                 f"raise max_points")
            if total + E > cap:  # grow the outputs (rare: the count is close to n)
                outs, cap = _grow(dr, UInt, outs, kinds, total, min(S.hard_cap, max(2 * cap, total + E)))

            def pick(idx):
                return tuple(dr.gather(UInt, a, idx) for a in state) if L == 0 else kern.children(plv, parent, ex,
                                                                                                    idx)[0]

            if E:
                tid, XY, j, ab = pick(ie)
                x, y = kern.point(lv, tid, XY, ab)
                f, _ = kern.density_at(x, y, dr.full(Bool, True, E))
                slot = kern.U(total) + dr.arange(UInt, E)
                for o, v in zip(outs, (F32(x), F32(y), j, (ab >> 16) * kern.tx + (ab & 0xFFFF), F32(f))):
                    dr.scatter(o, v, slot)
            total += E
            _check_active(S, Wn, L)
            if Wn:
                tid, XY, j, ab = pick(idd)
                cnt = kern.viable_count(lv, j, kern.kbound(lv, XY, ab))
                active = (tid, XY, j, ab)
                dr.eval(*active, cnt)  # also runs the output scatters
            else:
                dr.eval()
            Wp = dr.width(parent[0]) if parent is not None else 0
            # live now: parents (20 B) and their slots (4 B each when compact), masks,
            # indices, the new active set, outputs
            peak = max(peak, 24 * Wp + 6 * Wc + 4 * (E + Wn) + 20 * Wn + 20 * cap)
            max_active = max(max_active, Wn)
            if not Wn:
                break
            parent, plv = active, lv
            ex, C = kern.expansion(cnt) if compact else ((None, None, cnt), Wn * S.r2)
            state, new, via = kern.children(lv, parent, ex, dr.arange(UInt, C))
            L += 1
        res = [dr.reshape(T, o, total, shrink=True) for o, T in zip(outs, kinds)]
    peak += 4 * dens.image.size if dens.image is not None else 0
    peak += sum(4 * lvl.size for lvl in dens.levels)
    out = AdaptiveSamples(points=_array2f(F32)(res[0], res[1]), index=res[2], tile=res[3], value=res[4],
                          grid=g, n=S.n, K=S.K, dither=S.dither, integral=dens.integral,
                          stats={"levels": L + 1, "visited": visited, "max_active": max_active,
                                 "count": total, "peak_bytes_estimate": peak})
    return out.numpy() if numpy else out


def _grow(dr, UInt, outs, kinds, total, new_cap):
    """The output arrays enlarged to ``new_cap`` entries, their first ``total`` kept."""
    keep = dr.arange(UInt, total)
    grown = [dr.empty(T, new_cap) for T in kinds]
    for o, gr, T in zip(outs, grown, kinds):
        dr.scatter(gr, dr.gather(T, o, keep), keep)
    dr.eval(*grown)
    return grown, new_cap


class _Level:
    """The opaque constants of one level ``L`` of :func:`adaptive_sample`."""

    def __init__(self, kern, L):
        S, F, U = kern.S, kern.F, kern.U
        scale, side, q = S.level_constants(L)
        self.L, self.scale, self.inv = L, F(scale), F(2.0 ** -q)
        self.Rd = F(float(S.r2) ** L + S.dither)  # new descendants have j >= j + r^(2L)
        self.deep = F(float(S.r2) ** (L + 1) + S.dither)  # rank 0's first undecided index
        self.R = U(S.r2 ** L) if L < S.D else None
        Hd, Wd = S.density.levels[q].shape
        self.bound = _device_density(S.density, kern.m, q)[("level", q)]
        self.bW, self.bWm2, self.bHm2 = U(Wd), F(Wd - 2), F(Hd - 2)


class _LevelKernels:
    """What :func:`adaptive_sample` evaluates per level, symbolic over the active sub-tiles:
    the per-call constants (opaque, so that the kernels compile once) and the steps of
    Algorithm 3 -- the sub-tiles' points, their keep/descend decisions, the density
    bound, the viable children and their expansion."""

    def __init__(self, S, dr, m):
        from .device import DeviceTable
        self.S, self.dr, self.m = S, dr, m
        t, g, dens = S.table, S.grid, S.density
        self.r, self.r2, self.k = S.r, S.r2, S.k
        H, W = dens.grid_shape
        self.step = DeviceTable.get(t, m.UInt32).step
        self.px64, self.py64 = _device_points(t, m)
        self.image = _device_density(dens, m, 0).get("image")
        F, U = self.F, self.U
        self.K, self.KBs, self.delta = F(S.K), F(S.KB), F(S.dither)
        self.ox, self.oy, self.ts = F(g.ox), F(g.oy), F(g.tile_size)
        self.qx0, self.qy0, self.qx1, self.qy1 = (F(v) for v in S.query)
        self.rx0, self.ry1, self.cu, self.cv = F(dens.rect[0]), F(dens.rect[3]), F(dens._cu), F(dens._cv)
        self.Wm1, self.Hm1, self.Wu, self.tx = F(W - 1), F(H - 1), U(W), U(g.tx)
        self.eps = F(_EPS_PX)

    def F(self, v):
        return self.dr.opaque(self.m.Float64, v)

    def U(self, v):
        return self.dr.opaque(self.m.UInt32, v)

    def level(self, L):
        return _Level(self, L)

    def density_at(self, x, y, active):
        dr, m = self.dr, self.m
        Float = m.Float64
        if self.image is not None:
            col = m.UInt32(dr.clip(dr.floor((x - self.rx0) * self.cu), 0, self.Wm1))
            row = m.UInt32(dr.clip(dr.floor((self.ry1 - y) * self.cv), 0, self.Hm1))
            return Float(dr.gather(m.Float32, self.image, row * self.Wu + col, active)), None
        v = Float(self.S.density.drjit_fn(x, y))
        return dr.select(active, v, 0.0), active & ~(v >= 0)

    def point(self, lv, tid, XY, ab):
        dr, Float = self.dr, self.m.Float64
        a, b = Float(ab & 0xFFFF), Float(ab >> 16)
        x = self.ox + (a + (Float(XY & 0xFFFF) + dr.gather(Float, self.px64, tid)) * lv.scale) * self.ts
        y = self.oy + (b + (Float(XY >> 16) + dr.gather(Float, self.py64, tid)) * lv.scale) * self.ts
        return x, y

    def decide(self, lv, tid, XY, j, ab, new, via=None):
        """Masks (emit, descend, bad) of the sub-tiles of level ``lv`` (symbolic)."""
        dr = self.dr
        x, y = self.point(lv, tid, XY, ab)
        test = new & (x >= self.qx0) & (x < self.qx1) & (y >= self.qy0) & (y < self.qy1)
        if via is not None:
            test &= via
        f, bad = self.density_at(x, y, test)
        jf = self.m.Float64(j)
        emit = test & (jf + self.delta < self.K * f)
        if lv.R is None:  # deepest level: nothing below
            return emit, dr.zeros(self.m.Bool, dr.width(emit)), bad
        descend = jf + lv.Rd < self.kbound(lv, XY, ab)
        return emit, descend if via is None else descend & via, bad

    def kbound(self, lv, XY, ab):
        """``K`` times the density bound over each sub-tile (0 outside the query box)."""
        dr, m, Float = self.dr, self.m, self.m.Float64
        a, b = Float(ab & 0xFFFF), Float(ab >> 16)
        Xf, Yf = Float(XY & 0xFFFF), Float(XY >> 16)
        xs = self.ox + (a + Xf * lv.scale) * self.ts
        xe = self.ox + (a + (Xf + 1) * lv.scale) * self.ts
        ys = self.oy + (b + Yf * lv.scale) * self.ts
        ye = self.oy + (b + (Yf + 1) * lv.scale) * self.ts
        hit = (xs < self.qx1) & (xe >= self.qx0) & (ys < self.qy1) & (ye >= self.qy0)
        bi = dr.clip(dr.floor(((xs - self.rx0) * self.cu - self.eps) * lv.inv), -1, lv.bWm2) + 1
        bj = dr.clip(dr.floor(((self.ry1 - ye) * self.cv - self.eps) * lv.inv), -1, lv.bHm2) + 1
        bnd = Float(dr.gather(m.Float32, lv.bound, m.UInt32(bj) * lv.bW + m.UInt32(bi), hit))
        return dr.select(hit, self.KBs * bnd, 0.0)

    def viable_count(self, lv, j, KB):
        """Viable children of each active sub-tile (the reference's ``expand``): all ``r^2``
        when rank 0 is viable, else ranks ``1 .. count`` (their first indices increase)."""
        dr, UInt, Float, r2 = self.dr, self.m.UInt32, self.m.Float64, self.r2
        n1 = dr.zeros(UInt, dr.width(j))
        for d in range(1, r2):
            n1 += dr.select(Float(j + lv.R * d) + self.delta < KB, UInt(1), UInt(0))
        return dr.select(Float(j) + lv.deep < KB, UInt(r2), n1)

    def children(self, lv, parent, ex, idx):
        """Child ``idx`` of the active sub-tiles ``parent`` (at level lv.L + 1).

        ``ex = (None, None, count)``: all ``r^2`` children in turn (rank ``idx % r^2``),
        flagged viable from the parent's count; else ``(P, offset, count)`` lists only the
        viable ones: the parent of every slot, each parent's first slot and count."""
        dr, UInt, r, r2, k = self.dr, self.m.UInt32, self.r, self.r2, self.k
        tid, XY, j, ab = parent
        P, off, cnt = ex
        if P is None:
            p, d = idx >> (2 * k), idx & (r2 - 1)
            cp = dr.gather(UInt, cnt, p)
            via = (cp == r2) | ((d != 0) & (d <= cp))
        else:
            p = dr.gather(UInt, P, idx)
            slot = idx - dr.gather(UInt, off, p)
            d = dr.select(dr.gather(UInt, cnt, p) == r2, slot, slot + 1)
            via = None
        s = dr.gather(UInt, self.step, dr.gather(UInt, tid, p) * r2 + d)
        c = s & 0xFF
        xy = dr.gather(UInt, XY, p)
        X = (xy & 0xFFFF) * r + (c & (r - 1))
        Y = (xy >> 16) * r + (c >> k)
        jc = dr.gather(UInt, j, p) + lv.R * d
        return (s >> 8, X | (Y << 16), jc, dr.gather(UInt, ab, p)), d != 0, via

    def expansion(self, cnt):
        """Slots of the viable children: the parent of every slot, offsets, counts."""
        dr, UInt = self.dr, self.m.UInt32
        off = dr.prefix_sum(cnt)  # exclusive
        C = int(dr.sum(cnt)[0])
        marks = dr.zeros(UInt, C)
        dr.scatter(marks, UInt(1), off, dr.arange(UInt, dr.width(cnt)) > 0)  # counts are >= 1
        P = dr.cumsum(marks)  # inclusive: the parent of each slot
        dr.eval(off, P)
        return (P, off, cnt), C


# ---------------------------------------------------------------------------------
# Importance sampling
# ---------------------------------------------------------------------------------


def benchmark_adaptive(table=None, n: int = 1 << 22, repeats: int = 3, backend="llvm",
                       image_size: int = 1024, peak_n: int = 10_000_000) -> dict:
    """Accepted samples per second of :func:`adaptive_sample` (Dr.Jit, device arrays kept).

    Times (best of ``repeats`` after a warm-up, ``dr.eval``/``dr.sync_thread``
    inside the generator) a smooth density ``0.05 + x^2 + y/2`` (traced
    callable) and an image density (a ``image_size``^2 synthetic image with
    smooth ramps, discs and hard edges), both on the unit square with ``n``
    expected samples.  For a ``peak_n``-sample run (scaled to 10^7 samples):
    ``adaptive_peak_MB_1e7`` is estimated from the sizes of the live device arrays,
    ``adaptive_peak_rss_MB_1e7`` measured as the rise of the process's peak
    resident set (Linux ``/proc``; LLVM backend, where device memory is host memory).

    Returns a dict: ``adaptive_Msps`` (smooth), ``adaptive_image_Msps``,
    ``adaptive_peak_MB_1e7``, ``adaptive_peak_rss_MB_1e7``, ``adaptive_bytes_per_sample``,
    counts and levels.

    >>> fig = benchmark_adaptive(n=1 << 18, repeats=1, peak_n=0)   # doctest: +SKIP
    """
    import time

    import drjit as dr
    table = load_table(table)
    smooth = Density(lambda x, y: 0.05 + x * x + 0.5 * y)
    image = Density(synthetic_image(image_size))
    fig = {"adaptive_n": int(n), "adaptive_table": table.name, "adaptive_threads": dr.thread_count()}

    def timed(dens, count):
        best, res = np.inf, None
        for i in range(repeats + 1):
            dr.sync_thread()
            t0 = time.perf_counter()
            res = adaptive_sample(dens, count, table=table, backend=backend, numpy=False)
            dr.eval(res.points, res.index, res.tile, res.value)
            dr.sync_thread()
            if i:  # the first run traces and compiles
                best = min(best, time.perf_counter() - t0)
        return best, res

    for key, dens in (("adaptive_Msps", smooth), ("adaptive_image_Msps", image)):
        dt, res = timed(dens, n)
        fig[key] = len(res) / dt / 1e6
        fig[key.replace("Msps", "count")] = len(res)
        fig[key.replace("Msps", "levels")] = res.stats["levels"]
    if peak_n:
        del res
        dr.flush_malloc_cache()
        rss0 = _reset_peak_rss()
        res = adaptive_sample(smooth, peak_n, table=table, backend=backend, numpy=False,
                              max_points=max(MAX_POINTS, int(peak_n)))
        dr.sync_thread()
        scale = 1e7 / len(res)
        fig["adaptive_peak_MB_1e7"] = res.stats["peak_bytes_estimate"] / 1e6 * scale
        fig["adaptive_bytes_per_sample"] = res.stats["peak_bytes_estimate"] / len(res)
        hwm = _proc_status_kb("VmHWM")
        if rss0 is not None and hwm is not None:  # measured: rise of the peak resident set
            fig["adaptive_peak_rss_MB_1e7"] = (hwm - rss0) * 1024 / 1e6 * scale
    return fig


def _proc_status_kb(key):
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def _reset_peak_rss():
    """Reset the kernel's peak-RSS mark (Linux); the current RSS in kB, or None."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        return None
    return _proc_status_kb("VmRSS")
