"""The ``art``, ``ld_grouped`` and ``zsobol`` samplers as Mitsuba 3 sampler plugins.

Registered from Python (``mi.register_sampler``) for every JIT variant; see
``mitsuba_art.register``.  The classes are defined once, here; ``mi.Sampler`` is a
different type in each variant, so :func:`make_classes` gives each of them that
variant's base.

All three number the lanes of a wavefront ``pixel * samples_per_pass + j``.
``art`` and ``ld_grouped`` keep one hash per pixel, from which every dimension
derives its own randomization (``zsobol`` one per dimension for the whole image,
ordering the pixels by their Morton codes).  Both treat ``light_samples`` consecutive 2D dimensions from
``light_dimension`` -- the emitter samples of the ``direct`` integrator -- as one
*light group* whose p x k points per pixel are drawn as one set.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi
import numpy as np

from art_core.device import ONE_MINUS, DeviceTable, apply_symmetry, below, gather_pair, to_unit
from art_core.flips import SHARED_SHIFT_DIGITS
from art_core.samples import JITTER as _JITTER
from art_core.samples import OA_PAIR as _OA_PAIR
from art_core.samples import OA_PERM_X as _OA_PERM_X
from art_core.samples import OA_PERM_Y as _OA_PERM_Y
from art_core.samples import OA_X as _OA_X
from art_core.samples import OA_Y as _OA_Y
from art_core.samples import OFFSET_X as _OFFSET_X
from art_core.samples import OFFSET_Y as _OFFSET_Y
from art_core.samples import OWEN_X as _OWEN_X
from art_core.samples import OWEN_Y as _OWEN_Y
from art_core.samples import SALT_1D as _SALT_1D
from art_core.samples import SPLIT as _SPLIT
from art_core.samples import STRATA_Y as _STRATA_Y
from art_core.samples import fold_stratified, gf_mul_np, net_inverse_np, offset_order_np, pixel_seed, seed_hash
from art_core.scramble import kensler_pow2 as _permute_pow2
from art_core.scramble import mix as _mix
from art_core.screen import device_screen, screen_tiles, screen_uniform_bits
from art_core.sequence import (
    depth_for,
    device_fixed,
    device_strata,
    device_windows,
    prefix_np,
    sample_fixed,
    uniform_bits,
    window_stride,
    window_uniform_bits,
)

from . import ld, reference, zsobol
from .config import LDConfig, SamplerConfig, ZSobolConfig
from .parameters import rst_table

SHARED_PERMUTATIONS, FILM_PERMUTATIONS = reference.SHARED_PERMUTATIONS, reference.FILM_PERMUTATIONS

#: Hash inputs that separate the per-pixel group keys from the per-dimension ones.
_WINDOW_KEY, _FILM_ORDER_KEY, _SCREEN_KEY = reference.WINDOW_KEY, reference.FILM_ORDER_KEY, reference.SCREEN_KEY
_GROUP_KEY = ld.GROUP_KEY


_DEVICE_ARRAYS = {}  # (variant, what, ...) -> UInt32 array


def _cell_after_symmetry(X, Y, sym, m):
    """The 2^m x 2^m cell ``(cx, cy)`` of 32-bit digits ``X, Y`` after the symmetry ``sym``
    (swap, then mirrors: :func:`art_core.device.to_unit`); the shift and scramble act below."""
    swap, full = (sym & 4) != 0, type(X)((1 << m) - 1)
    X, Y = dr.select(swap, Y, X), dr.select(swap, X, Y)
    return ((X >> (32 - m)) ^ dr.select((sym & 1) != 0, full, 0),
            (Y >> (32 - m)) ^ dr.select((sym & 2) != 0, full, 0))


def _gf_pair_table(m):
    """The two column products of pair t over GF(2^m), one UInt32 per (t, b): ``l1 b``
    in the low half, ``l2 b`` in the high, l1 = 1 + 2t mod (s - 1), l2 = 1 + (2t + 1) mod
    (s - 1) -- one gather per paired draw instead of two."""
    key = (mi.variant(), "gf pairs", m)
    if key not in _DEVICE_ARRAYS:
        s, mul = 1 << m, gf_mul_np(m).astype(np.uint32)
        t = np.arange(s - 1)
        l1, l2 = 1 + (2 * t) % (s - 1), 1 + (2 * t + 1) % (s - 1)
        _DEVICE_ARRAYS[key] = mi.UInt32((mul[l1] | (mul[l2] << np.uint32(16))).ravel())
    return _DEVICE_ARRAYS[key]


def _offset_order(n):
    """:func:`art_core.samples.offset_order_np` on the device."""
    key = (mi.variant(), "offset order", n)
    if key not in _DEVICE_ARRAYS:
        _DEVICE_ARRAYS[key] = mi.UInt32(offset_order_np(n))
    return _DEVICE_ARRAYS[key]


def _cell_prefix(table, n, digits, projections):
    """The first ``n = 4^m`` (net) samples of every tile in the order of their cells
    (:func:`art_core.samples.net_inverse_np`), packed as the sampler's prefix is
    (:func:`art_core.sequence.device_prefix`): entry ``tile * n + cy * s + cx``."""

    def make(t):
        pre = prefix_np(t, n, projections)
        P = pre[np.arange(pre.shape[0])[:, None], net_inverse_np(t, n, projections)].reshape(-1, 2)
        return (P[:, 0] >> 16) | (P[:, 1] & np.uint32(0xFFFF0000)) if digits == 16 else P
    return DeviceTable.get(table, mi.UInt32).derived(("cell prefix", n, digits, projections), make)


def _hash4(seed, dim, salt=0):
    """Four 32-bit hashes of (seed, dimension): one TEA (Mitsuba's) and two cheap mixes."""
    h0, h1 = mi.sample_tea_32(seed, dim ^ salt if salt else dim)
    h2 = _mix(h0 ^ (h1 * 0x9E3779B9))
    return h0, h1, h2, _mix(h2 ^ 0x85EBCA6B)


def _owen_index(i, n, seed):
    """A nested uniform scramble of the log2(n) digits of index ``i`` (n a power of two):
    Burley's hash-based Owen scrambling of ``i / n`` read back as an index."""
    m = (n - 1).bit_length()
    if m == 0:
        return i & 0
    return ld.owen(i << (32 - m), seed) >> (32 - m)


def _pow2(n):
    """Smallest power of two >= n."""
    return 1 << max(0, int(n) - 1).bit_length()


class GroupedSampler:
    """Seeding, passes, copies and the light-group bookkeeping of both samplers."""

    def __init__(self, props, config):
        mi.Sampler.__init__(self, props)
        self.cfg = config
        mi.Sampler.set_sample_count(self, self.cfg.sample_count)
        self._pass = 0
        self._seeded = self._drew = False
        self._ended = None  # (trace, dimension) of the last pass before advance()
        self._known, self._film_cell = None, None  # the dimension drawn, if known while tracing
        self._film_chunk = None  # the light group's chunk, from the film's cell (see _sequence_chunk)
        self._trace = [0, None]  # trace-time dimension counter, kind of the last draw
        self._dim = 0  # the dimension while it is known at trace time, else None
        self.m_pixel_seed = mi.UInt32(0)
        self.m_lane_sample = mi.UInt32(0)
        self.m_sample_index = mi.UInt32(0)
        self.m_dimension = mi.UInt32(0)

    # -- sample count and seeding --------------------------------------------
    def set_sample_count(self, spp):
        if isinstance(spp, bool) or not isinstance(spp, (int, np.integer)):
            raise TypeError(f"{self.cfg.plugin} sampler: set_sample_count(): 'spp' must be an int, got "
                            f"{type(spp).__name__} {spp!r}")
        spp = int(spp)
        if spp < 1:
            raise ValueError(f"{self.cfg.plugin} sampler: set_sample_count(): 'sample_count' must be >= 1, got {spp}")
        if self.cfg.samples_per_pass_auto:
            self.cfg.samples_per_pass = max(1, spp)  # mi.render(scene, spp=N): one pass of N
        self.cfg.check_sample_count(spp)
        self.cfg.sample_count = spp
        mi.Sampler.set_sample_count(self, spp)

    #: Whether a frozen function (``dr.freeze``) may record this sampler: every JIT array
    #: its kernels read must then be one of its members, created before the recording.
    freezable = True

    def seed(self, seed, wavefront_size=2**32 - 1):
        if not self.freezable and dr.flag(dr.JitFlag.FreezingScope):
            raise RuntimeError(f"{self.cfg.plugin} sampler: frozen functions (dr.freeze) are not supported: its "
                               f"lookup tables are uploaded when a kernel is first traced, which a frozen "
                               f"recording cannot take as inputs; call mi.render without dr.freeze (zsobol, "
                               f"ld_grouped and Mitsuba's samplers can be frozen)")
        W = int(wavefront_size)
        if W == 1:  # mi.render re-seeds to one lane once the render is done
            self._check_trace()
        spw = self.cfg.samples_per_pass  # lane = pixel * spw + sample within the pass
        if W < 1:
            raise ValueError(f"{self.cfg.plugin} sampler: seed(): 'wavefront_size' must be >= 1 (one lane per "
                             f"pixel sample of a pass), got {W}")
        mi.Sampler.seed(self, seed, W)
        lane = dr.arange(mi.UInt32, W)
        base = mi.UInt32(self.cfg.seed) + mi.UInt32(seed)  # a JIT value: re-seeding reuses kernels
        dr.make_opaque(base)
        # one integer hash per pixel (the per-dimension keys hash it again with TEA)
        self._base_hash = seed_hash(base)
        self._pixels, self._lane_pixel = (W + spw - 1) // spw, lane // spw
        self.m_pixel_seed = self._seed_of(self._lane_pixel)
        self.m_lane_sample = lane % spw
        self._pass = 0
        self.m_sample_index = mi.UInt32(self.m_lane_sample)
        self.m_dimension = dr.opaque(mi.UInt32, 0)
        self._trace, self._dim, self._ended = [0, None], 0, None
        self._film_cell = self._film_chunk = None  # the film's cells, traced with its draw (see _progressive)
        self._seeded = True
        self._seed_group()

    def _seed_group(self):
        pass

    def _check_film(self, who):
        """The film width, after checking that the film's size numbers the lanes
        (``pixel * samples_per_pass + j``, pixels row-major): of the film ``check_scene``
        registered with the wavefront's pixel count (sensors may share the sampler), or
        the ``film_width`` x ``film_height`` set."""
        cfg = self.cfg
        spw = cfg.samples_per_pass
        W = self.wavefront_size()  # 1: mi.render's re-seed once the render is done
        if W <= 1:
            return cfg.film_width
        film = cfg.film_for(W // spw) if W % spw == 0 else None
        if film is not None:
            cfg.set_film(*film)
        w, h = cfg.film_width, cfg.film_height
        if w == 0:
            raise RuntimeError(f"{who}: the film size is unknown: load the scene with "
                               f"mitsuba_art.load_file() or call mitsuba_art.check_scene(scene), or set "
                               f"film_width and film_height")
        if W != w * h * spw:
            if W % (w * h) == 0:
                raise RuntimeError(f"{who}: the integrator renders {W // (w * h)} samples per pixel in a pass of {W} "
                                   f"lanes over the {w} x {h} film, but the sampler's samples_per_pass is {spw}: "
                                   f"give the sampler the integrator's samples_per_pass")
            raise RuntimeError(f"{who}: a wavefront of {W} lanes is not film_width x film_height x "
                               f"samples_per_pass = {w} x {h} x {spw}: set film_width and film_height to the "
                               f"film's crop size (mitsuba_art.check_scene does)")
        return w

    def _seed_of(self, pixel):
        return pixel_seed(self._base_hash, pixel)

    def _per_pixel(self, make, seed_of=None):
        """Values that depend on the pixel alone: ``make(pixel seeds)`` (a tuple of
        UInt32 vectors) evaluated once per pixel here, then read per lane with one
        packet gather each -- not re-hashed in every kernel that draws a sample.
        ``seed_of(pixels)``: the seeds (default: one hash per pixel)."""
        pixels = dr.arange(mi.UInt32, self._pixels)
        out = []
        seeds = pixel_seed(self._base_hash, pixels) if seed_of is None else seed_of(pixels)
        for v in make(seeds):
            flat = dr.zeros(mi.UInt32, len(v) * self._pixels)
            dr.scatter(flat, v, pixels)
            dr.eval(flat)
            out.append(dr.gather(type(v), flat, self._lane_pixel))
        return out

    # (Calling a base method through the base class re-enters the Python override once
    # via the trampoline; seed and set_sample_count are idempotent, advance and
    # schedule_state do not call the base, whose counters these samplers never read.)
    def advance(self):
        self._ended = (self._trace, self._dim)  # the pass just traced, for _check_trace
        self._pass += 1
        self.m_sample_index = self.m_lane_sample + dr.opaque(mi.UInt32, self._pass * self.cfg.samples_per_pass)
        self.m_dimension = dr.opaque(mi.UInt32, 0)
        self._trace, self._dim = [0, None], 0
        self._film_cell = self._film_chunk = None

    def _state(self):
        return ("m_pixel_seed", "m_lane_sample", "m_sample_index", "m_dimension")

    def schedule_state(self):
        dr.schedule(*(getattr(self, a) for a in self._state()))

    def _next_dimension(self, kind):
        cfg = self.cfg
        if not self._seeded:
            raise RuntimeError(f"{cfg.plugin} sampler: seed() must be called before drawing samples")
        if self._pass * cfg.samples_per_pass >= cfg.sample_count:
            raise RuntimeError(
                f"{cfg.plugin} sampler: pass {self._pass} runs past sample_count={cfg.sample_count}; if the "
                f"integrator renders in passes (its 'samples_per_pass', or Mitsuba's own split when "
                f"pixels x spp exceeds 2^32), give the sampler the same 'samples_per_pass'")
        if cfg.grouped:
            self._check_group(kind)
        self._drew = True
        dim = self.m_dimension
        if self._dim is not None and not dr.flag(dr.JitFlag.SymbolicScope):
            # known while tracing: an opaque value, so that every dimension runs the same kernel
            self._known = self._dim
            self._dim += 1
            self.m_dimension = dr.opaque(mi.UInt32, self._dim)
        else:  # inside (or after) a recorded loop
            self._dim = self._known = None
            self.m_dimension = dim + 1
        return dim

    def _check_group(self, kind):
        """What the sampler can see of its integrator, checked while the kernel is
        traced: the light group must be k consecutive 2D draws, as the ``direct``
        integrator's emitter samples are.  A 1D draw inside the group means fewer
        emitter samples than ``light_samples`` (followed by a BSDF sample) or
        another integrator (``path`` draws BSDF and Russian-roulette samples
        between its emitter samples).  ``direct``'s BSDF samples may follow the
        group (a 2D and a 1D draw each, in either order), but two 2D draws right
        after it, with no 1D between, mean more emitter samples than
        ``light_samples``; :meth:`_check_trace` catches the rest when the trace ends."""
        cfg = self.cfg
        d, last = self._trace
        self._trace = [d + 1, kind]
        k, a = cfg.light_samples, cfg.light_dimension
        if k == 0:
            if kind == "2d":
                raise RuntimeError(
                    f"{cfg.plugin} sampler: 'light_samples' is auto (0) and was never resolved: load the scene "
                    f"with mitsuba_art.load_file() or call mitsuba_art.check_scene(scene), or set "
                    f"light_samples to the direct integrator's emitter_samples")
            return
        if kind == "1d" and a <= d < a + k and k > 1:
            raise RuntimeError(
                f"{cfg.plugin} sampler (mode '{cfg.mode}'): dimension {d} inside the light group "
                f"[{a}, {a + k}) was drawn as a 1D sample: either the 'direct' integrator has fewer "
                f"emitter_samples than light_samples={k} (set light_samples to its emitter_samples), or the "
                f"integrator is not 'direct' (e.g. 'path'), whose samples the group cannot serve: use sampler "
                f"'art' (progressive) or light_samples=1")
        if kind == "2d" and d == a + k + 1 and last == "2d":
            raise RuntimeError(self._too_many())

    def _too_many(self):
        cfg = self.cfg
        return (f"{cfg.plugin} sampler (mode '{cfg.mode}'): the integrator draws more consecutive 2D samples "
                f"than light_samples={cfg.light_samples} from dimension {cfg.light_dimension}: set "
                f"light_samples to the 'direct' integrator's emitter_samples, and light_dimension to the "
                f"sensor's dimension count (mitsuba_art.load_file does both)")

    def _check_trace(self):
        """After a render (``mi.render`` re-seeds the sampler to one lane when it is
        done): a sampler ``samples_per_pass`` the integrator followed (``advance``
        between passes); the light
        group was drawn whole, and not followed by one lone 2D draw (an emitter
        sample more than ``light_samples``; ``direct``'s BSDF samples add a 1D)."""
        cfg = self.cfg
        drew, self._drew = self._drew, False
        if not (self._seeded and drew):
            return
        if not cfg.samples_per_pass_auto and self._pass == 0 and cfg.samples_per_pass < cfg.sample_count:
            raise RuntimeError(
                f"{cfg.plugin} sampler: 'samples_per_pass' is {cfg.samples_per_pass}, but the integrator "
                f"rendered all sample_count={cfg.sample_count} samples in one pass: remove samples_per_pass "
                f"from the sampler, or give the integrator the same samples_per_pass")
        (d, last), dim = (self._trace, self._dim) if self._trace[0] or not self._ended else self._ended
        if not (cfg.grouped and cfg.light_samples and dim is not None):
            return
        k, a = cfg.light_samples, cfg.light_dimension
        if a < d < a + k:
            raise RuntimeError(
                f"{cfg.plugin} sampler (mode '{cfg.mode}'): the integrator drew {d - a} of the light group's "
                f"light_samples={k} emitter samples (dimensions {a}..{a + k - 1}): set light_samples to the "
                f"'direct' integrator's emitter_samples (mitsuba_art.load_file does it)")
        if d == a + k + 1 and last == "2d":
            raise RuntimeError(self._too_many())

    def _group_position(self, dim):
        """Where dimension ``dim`` stands in the light group: ``q`` (a Python int) inside
        it, None outside -- both known while tracing outside recorded loops, from the
        trace-time counter -- or, inside a recorded loop (``path``), ``dim -
        light_dimension`` as a UInt32 (wrapping to a huge value below the group)."""
        cfg = self.cfg
        if dr.flag(dr.JitFlag.SymbolicScope):
            return dim - cfg.light_dimension
        q = self._trace[0] - 1 - cfg.light_dimension
        return q if 0 <= q < cfg.light_samples else None

    # -- copies ----------------------------------------------------------------
    def _copy(self, with_state):
        other = type(self)(config=self.cfg.copy())
        if with_state and self._seeded:
            mi.Sampler.seed(other, 0, self.wavefront_size())
            for a in self._state():
                v = getattr(self, a)
                setattr(other, a, type(v)(v))
            other._pass, other._seeded, other._trace, other._dim = self._pass, True, list(self._trace), self._dim
            other._known, other._film_cell, other._film_chunk = self._known, self._film_cell, self._film_chunk
        return other

    def clone(self):
        return self._copy(True)

    def fork(self):
        return self._copy(False)

    def __repr__(self):
        return self.to_string()

    #: The permutation of 0..N-1 for power-of-two N: Kensler's hash without cycle
    #: walking (``ld_grouped``: its dimensions are digital sequences, which a nested
    #: scramble of the index would pair digitally).
    _pow2_permutation = staticmethod(_permute_pow2)

    def _index(self, key, rot, j=None):
        """Pixel sample j as a uniformly random permutation index of 0..N-1 per
        ``key``: a hashed permutation (Kensler's; :attr:`_pow2_permutation` for
        power-of-two N), then a rotation by ``rot`` (an independent hash), which
        makes every j land on every index with probability 1/N."""
        N = self.cfg.sample_count
        j = self.m_sample_index if j is None else j
        if N & (N - 1) == 0:
            return (self._pow2_permutation(j, N, key) + rot) & (N - 1)
        perm = mi.permute_kensler(j, N, key)
        r = dr.mul_hi(rot, mi.UInt32(N))
        return dr.select(perm + r >= N, perm + r - N, perm + r)

    def _keys(self, dim, salt=0):
        """Four 32-bit hashes of (pixel, dimension): one TEA and two cheap mixes."""
        return _hash4(self.m_pixel_seed, dim, salt)

class ARTSampler(GroupedSampler):
    r"""
    .. _sampler-art:

    ART sampler (:monosp:`art`, :monosp:`art_tiled`, :monosp:`art_multiclass`)
    ----------------------------------------------------------------------------

    ART sequences (Ahmed et al. 2017) as a Mitsuba sampler.  The names
    ``art_tiled`` and ``art_multiclass`` preset ``mode``, so that one scene file
    with ``<sampler type="$sampler">`` serves Mitsuba's samplers and every ART mode.

    {parameters}

    What each option builds and why every sample is uniformly distributed (unbiased
    estimates): ``docs/reference/sampler.md``.

    .. tabs::
        .. code-tab:: xml

            <sampler type="art">
                <integer name="sample_count" value="4"/>
                <string name="mode" value="tiled"/>
                <integer name="light_samples" value="16"/>
            </sampler>
    """

    #: Power-of-two sample counts: a nested uniform scramble of the index digits
    #: (half the cost of Kensler's hash, the same MSE in the study).
    _pow2_permutation = staticmethod(_owen_index)
    freezable = False

    def __init__(self, props=None, config=None, mode=None, screen_space=None):
        props = mi.Properties() if props is None else props
        GroupedSampler.__init__(self, props, config or SamplerConfig.from_properties(props, mi.is_spectral, mode,
                                                                        screen_space))
        self.m_window = mi.Vector4u(0)
        self.m_group = mi.Vector4u(0)
        self.m_group_index = mi.UInt32(0)
        self.m_block_code = mi.UInt32(0)
        self.m_group_code = mi.UInt32(0)

    def _state(self):
        return GroupedSampler._state(self) + ("m_window", "m_group", "m_group_index", "m_block_code", "m_group_code")

    def _seed_of(self, pixel):
        """The hash behind every dimension's keys: the pixel's, or with ``screen_space``
        its block's (one sequence per block and dimension)."""
        cfg = self.cfg
        if cfg.screen_space == "none":
            return GroupedSampler._seed_of(self, pixel)
        return self._block_seed(pixel, cfg.screen_levels)

    def _block_seed(self, pixel, K, salt=0):
        """The hash of the 2^K x 2^K block of pixels that holds ``pixel``."""
        w = max(self.cfg.film_width, 1)
        x, y = pixel % w, pixel // w
        return pixel_seed(self._base_hash ^ salt, (y >> K) * ((w + (1 << K) - 1) >> K) + (x >> K))

    def _seed_screen(self):
        """``screen_space``: the film must number the lanes; each lane's Morton code in
        its block of 2^K x 2^K pixels."""
        cfg = self.cfg
        w = self._check_film("art sampler: screen_space")
        px = self._lane_pixel
        x, y = px % max(w, 1), px // max(w, 1)
        mask, gmask = (1 << cfg.screen_levels) - 1, (1 << self._group_levels()) - 1
        self.m_block_code = zsobol.morton(x & mask, y & mask)
        self.m_group_code = zsobol.morton(x & gmask, y & gmask)

    def _group_levels(self):
        """``screen_space`` in mode ``tiled``: the Morton levels ``K_g`` of the blocks
        whose pixels share one window and take consecutive parts of its (0, 2)-sequence
        of ``4^K_g p k`` points, the most that :func:`~art_core.sequence.window_stride`
        precomputes; in mode ``multiclass`` 1 where the table has 4 p classes (2 x 2
        pixels share a window, each pixel p classes of it); else 0 (each pixel its own
        window)."""
        c = self.cfg
        if c.screen_space == "none" or c.mode == "progressive" or c.projections != "nets":
            return 0
        if c.mode == "multiclass":  # a table of 4 p classes: each pixel of 2 x 2 takes p of them
            K = int(c.table.classes == 4 * c.sample_count)
            return K if K and window_stride(c.table, c.table.classes, c.window) else 0
        n, K = _pow2(c.sample_count), 0
        while window_stride(c.table, n << 2 * (K + 1), c.window):
            K += 1
        return K if window_stride(c.table, n << 2 * K, c.window) else 0

    def _chunk(self, key, film=False):
        """``screen_space``: this lane's pixel's chunk in its block's sequence for the
        dimension keyed by ``key`` -- its Morton code, every base-4 digit permuted by a
        hash of the digits above it (Ahmed & Wonka 2020), except that the lowest two take
        one 4 x 4 tile of permutations under every parent, so that every 2 x 2 and 4 x 4
        window of pixels, aligned or not, holds every chunk residue mod 4 and 16:
        :data:`SHARED_PERMUTATIONS`, or in the ``film`` :data:`FILM_PERMUTATIONS` at one
        sample per pixel and none (every digit hashed) at more.  Uniform over the
        block's 4^K chunks.  None without ``screen_space``."""
        if self.cfg.screen_space == "none":
            return None
        tile = (FILM_PERMUTATIONS if self.cfg.sample_count == 1 else ()) if film else SHARED_PERMUTATIONS
        return zsobol.index_code(self.m_block_code, self.cfg.screen_levels, 0, _mix(key ^ _SCREEN_KEY), tile)

    def _seed_group(self):
        if self.cfg.screen_space != "none":
            self._seed_screen()
        if not self.cfg.grouped:
            return
        # Tiled modes, once per pixel: window origin, cell shift and symmetry (m_window);
        # the group's index key, rotation and digital-shift keys (m_group).
        Kg, stride, _, gbits = self._group_plan()
        i = self.cfg.window
        P = -(-self.cfg.table.period // stride) if stride else self.cfg.table.period  # window origins

        def make(seed):
            w0, w1, g0, g1 = _hash4(seed, mi.UInt32(_WINDOW_KEY))
            gx, gy = self._shift_keys(_mix(g0 ^ _GROUP_KEY), _mix(g1 ^ _GROUP_KEY), gbits)
            # window origin in the periodic environment, or which precomputed window (x with
            # the symmetry in its low bits), and the cyclic shift of the cells
            return (mi.Vector4u((w0 >> 8) % P * 8 + (w0 & 7), (w1 >> 8) % P, (w0 >> 3) % i, (w1 >> 3) % i),
                    mi.Vector4u(g0, g1, gx, gy))
        seed_of = (lambda px: self._block_seed(px, Kg, _GROUP_KEY)) if Kg else None
        self.m_window, self.m_group = self._per_pixel(make, seed_of)
        self._group_index()

    def _group_index(self):
        """The sequence index every window tile gives pixel sample j (one map per group)."""
        self.m_group_index = self._scrambled_index(self.m_group.x, self.m_group.y, self.m_group_code)
        Kg = self._group_plan()[0]
        if Kg:  # the pixel's chunk of its block's window sequence
            chunk = zsobol.index_code(self.m_group_code, Kg, 0, _mix(self.m_group.x ^ _SCREEN_KEY),
                                      SHARED_PERMUTATIONS)
            self.m_group_index = chunk * _pow2(self.cfg.sample_count) + self.m_group_index

    def advance(self):
        GroupedSampler.advance(self)
        if self.cfg.grouped:
            self._group_index()

    def _windowed(self):
        """The stride of the window origins when the group reads its window as one
        scrambled (0, 2)-sequence (:func:`art_core.sequence.window_sequences_np`; in mode
        ``multiclass`` of the tiles' classes) with the net projections, where
        :func:`~art_core.sequence.window_stride` finds one; else None."""
        c = self.cfg
        if c.mode == "progressive" or c.projections != "nets":
            return None
        if c.mode == "multiclass" and self._group_count() != c.table.classes:
            return None  # a 4 p-class table whose windows do not fit: each pixel's first p classes
        return window_stride(c.table, self._group_count(), c.window)

    def _group_count(self):
        """Samples per window cell of the sequence the group reads: the pixel's
        ``sample_count`` rounded up to a power of two, times its block's 4^K_g pixels."""
        return _pow2(self.cfg.sample_count) << 2 * self._group_levels()

    def _shift_bits(self):
        """Digits a window tile's sample keeps below its cell's: uniform over the
        periodic environment (multiclass: over it and the symmetries, for every
        class; window sequences: over the windows)."""
        stride = self._windowed()
        if stride:
            b, r, n = self.cfg.window.bit_length() - 1, self._index_range(), self._group_count()
            if r and self._group_levels():  # the pixel's chunk is uniform too: every entry
                r = n
            classes = self.cfg.mode == "multiclass"
            return window_uniform_bits(self.cfg.table, n, self.cfg.window, r, stride, classes) - b if r else 0
        return uniform_bits(self.cfg.table, self._index_range(), environment=True,
                            per_class=self.cfg.mode == "multiclass", projections=self.cfg.projections,
                            count=_pow2(self.cfg.sample_count))

    def _group_plan(self):
        """The light group's constants for this sample count, computed once per (table,
        count, options) and cached: ``(levels, stride, count, bits)`` -- the Morton levels
        K_g of the pixel blocks that share a window (:meth:`_group_levels`), the stride of
        the precomputed window sequences or None (:meth:`_windowed`), the samples per
        window cell (:meth:`_group_count`) and the digits uniform below which the shift
        acts (:meth:`_shift_bits`)."""
        c = self.cfg
        key = (c.table, c.sample_count, c.index_scramble, c.projections, c.screen_space, c.mode, c.window)
        if getattr(self, "_group_plan_key", None) != key:
            plan = (self._group_levels(), self._windowed(), self._group_count(), self._shift_bits())
            self._group_plan_key, self._group_plan_value = key, plan
        return self._group_plan_value

    def _index_range(self):
        c = self.cfg
        return {"permute": c.sample_count, "xor": _pow2(c.sample_count), "none": 0}[c.index_scramble]

    def _scrambled_index(self, key, rot, code=None):
        """Pixel sample j's index in its sequence (with ``screen_space`` in its pixel's chunk,
        the keys mixed with the pixel's Morton ``code``, default its block's: every pixel
        of a block orders its chunk its own way)."""
        mode = self.cfg.index_scramble
        if self.cfg.screen_space != "none":
            code = self.m_block_code if code is None else code
            key, rot = _mix(key ^ (code * 0x9E3779B9)), _mix(rot ^ (code * 0x85EBCA6B))
        if mode == "permute":
            return self._index(key, rot)
        if mode == "xor":
            return self.m_sample_index ^ (key & (_pow2(self.cfg.sample_count) - 1))
        return self.m_sample_index

    def _shift_keys(self, kx, ky, bits):
        """The digital-shift keys of one sequence (both axes), masked to the digits
        below ``bits``; zero when randomization is off."""
        if self.cfg.randomize == "none":
            return mi.UInt32(0), mi.UInt32(0)
        mask = (0xFFFFFFFF >> bits) if bits < 32 else 0
        return kx & mask, ky & mask

    def next_1d(self, active=True):
        dim = self._next_dimension("1d")
        h0, h1, h2, h3 = self._keys(dim, _SALT_1D)
        if self.cfg.strata:  # N not a power of two: stratum pi(j) of N, jittered
            N, c = self.cfg.sample_count, self._index(h1, h2)
            if self.cfg.orthogonal:  # the cell of an array column pair, read as the N strata
                s = self.cfg.strata[0]
                oc = self._orthogonal_cell(dim, h2, s)
                c = dr.select((dim == 0) | (dim > self.cfg.paired_dimensions), c, (oc % s) * s + oc // s)
            jitter = self._jitter(h0, c)
            if N % 2:  # odd N: every offset in one random quarter, so frac(4u) fills the N strata too
                jitter = (mi.Float(h3 >> 30) + jitter) * 0.25
            return _in_cell(mi.Float(c), jitter, N)
        j = self._scrambled_index(h1, h2)
        if self.cfg.screen_space != "none":  # the pixel's chunk of one Owen-scrambled van der Corput
            j = self._chunk(h0) * self.cfg.sample_count + j  # sequence per block
            return ld.to_unit(ld.owen(dr.brev(j), h0), mi.Float)
        return ld.to_unit(fold_stratified(j, (self.cfg.sample_count - 1).bit_length(), h0, h3), mi.Float)

    def next_2d(self, active=True):
        dim = self._next_dimension("2d")
        p = self._next_point(dim)
        if self.cfg.split_strata and not self.cfg.strata:  # (multi-jittered sets: in _multijittered)
            p = self._split_lattice(p, dim)
        return p

    def _next_point(self, dim):
        cfg = self.cfg
        # a group of one light sample is one cell: where the progressive dimension pairs its
        # cells with the film's (orthogonal arrays) or has its own set (counts that are not
        # powers of two; screen_space: the block sequence), it takes that dimension
        one_cell = cfg.light_samples == 1 and cfg.mode == "tiled" and (
            cfg.strata or cfg.net_orthogonal or cfg.screen_space != "none")
        if not cfg.grouped or one_cell:
            return self._progressive(dim)
        q = self._group_position(dim)
        if q is None:  # outside the light group (known while tracing)
            return self._progressive(dim)
        if isinstance(q, int):  # inside it, at emitter sample q
            return self._group_point(q)
        in_group = q < cfg.light_samples  # not known (a recorded loop): both, selected
        p, g = self._progressive(dim), self._group_point(dr.select(in_group, q, 0))
        return mi.Point2f(dr.select(in_group, g.x, p.x), dr.select(in_group, g.y, p.y))

    def _in_light_group(self, dim):
        """Whether ``dim`` is in the light group: a bool where the dimension is known
        while tracing, else a mask."""
        a, k = self.cfg.light_dimension, max(self.cfg.light_samples, 1)
        if self._known is not None:
            return a <= self._known < a + k
        return (dim >= a) & (dim < a + k)

    def _split_offset(self, dim):
        """The light group's lattice offset u in [0, 1) (``emitter_count``): a TEA of the
        pixel's seed and the salted dimension (in the grouped modes the group's first),
        independent of the keys that place the samples."""
        cfg = self.cfg
        key = mi.UInt32(cfg.light_dimension) if cfg.grouped and cfg.light_samples > 1 else dim
        return mi.Float(self._keys(key, _SPLIT)[0] >> 8) * (2.0**-24)

    def _split_lattice(self, p, dim):
        """Emitter selection (``emitter_count``): in the light group, x's offset inside
        each of its M strata is one u per pixel, (floor(M x) + u) / M, so that Mitsuba's
        map x -> n x mod 1 keeps the set a lattice (:func:`art_core.samples.split_strata`).
        Uniform: the stratum is (x is), and u is uniform and independent of it.  M is a
        power of two here: floor(M x) is exact."""
        mask = self._in_light_group(dim)
        if mask is False:
            return p
        M = self.cfg.split_strata
        x = _in_cell(dr.floor(p.x * M), self._split_offset(dim), M)
        return mi.Point2f(x if mask is True else dr.select(mask, x, p.x), p.y)

    def _progressive(self, dim):
        """Dimension ``dim`` of the pixel as its own randomized ART sequence."""
        cfg = self.cfg
        if cfg.strata:
            return self._multijittered(dim)
        known = self._known  # the dimension, where known while tracing (else None)
        # the film's own spaced flips, and the light variant's after it (a dimension not
        # known while tracing is inside a recorded loop: never the film's)
        table = cfg.progressive_table if known == 0 else cfg.light_table
        n, depth, bits, _ = self._plan(table)
        # h0: tile, shift and scramble; h1: symmetry (3 bits) and index key; h2: index
        # rotation and x shift; h3: y shift and scramble (Burley's hash mixes each again)
        h0, h1, h2, h3 = self._keys(dim)
        chunk = self._chunk(h0, film=known == 0)
        # dimensions 1 .. paired_dimensions take an orthogonal-array cell over the film's
        paired = cfg.net_orthogonal and known != 0 and (known is None or known <= cfg.paired_dimensions)
        kx, ky = self._shift_keys(h2 ^ h0, h3, bits)
        if paired:
            # the tile's sample in the orthogonal-array cell, read from its cell-ordered prefix
            X, Y = self._in_net_cell(h0, self._net_orthogonal_cell(dim, h1, h2, h3, n, depth, bits), n, bits,
                                     chunk, table)
        if not paired or known is None:
            # the shift replaces every digit below `bits` <= 16: 16 stored digits suffice
            Xj, Yj = self._fixed(h0, self._scrambled_index(h1 >> 3, h2), n, depth, bits, chunk, table)
            if paired:
                own = (dim == 0) | (dim > cfg.paired_dimensions)
                X, Y = dr.select(own, Xj, X), dr.select(own, Yj, Y)
            else:
                X, Y = Xj, Yj
        if cfg.net_orthogonal and known == 0:  # later dimensions read the film's cell from here
            m = (n.bit_length() - 1) // 2
            self._film_chunk = None
            self._film_cell = (*_cell_after_symmetry(X, Y, h1 & 7, m),
                               dr.mul_hi(_mix(h0 ^ _OA_PAIR), mi.UInt32((1 << m) - 1)))
        p = to_unit(X, Y, h1 & 7, kx, ky, self._scramble(bits, h0, h3))
        return mi.Point2f(p.x, p.y)

    def _plan(self, table=None):
        """The constants of a progressive dimension of ``table`` (default: the film's) for
        this sample count, computed once per (table, count, options) and cached: ``(n,
        depth, bits, strata)`` -- the prefix (the power of two >= ``sample_count``), the
        unrolled levels of Algorithm 2, the digits already uniform (below them the shift and
        scramble act) and the log2 of the set's 1D strata (with ``screen_space``: of the
        block's sequence of n 4^K samples)."""
        cfg = self.cfg
        table = cfg.progressive_table if table is None else table
        key = (table, cfg.sample_count, cfg.index_scramble, cfg.projections, cfg.screen_space)
        plans = self.__dict__.setdefault("_plans", {})
        if key not in plans:
            n = _pow2(cfg.sample_count)
            if cfg.screen_space == "none":
                bits = uniform_bits(table, self._index_range(), projections=cfg.projections, count=n)
                strata = n.bit_length() - 1
            else:
                bits = screen_uniform_bits(table, n)
                strata = n.bit_length() - 1 + 2 * cfg.screen_levels
            plans[key] = (n, depth_for(table, n), bits, strata)
        return plans[key]

    def _fixed(self, h0, j, n, depth, bits, chunk=None, table=None):
        """The 32-bit digits (before the symmetry) of sample ``j < n`` of the tile keyed
        by ``h0``: of its n-prefix in ``table`` (default: the film's), or with
        ``screen_space`` sample ``chunk * n + j`` of its block's sequence
        (:func:`art_core.screen.screen_prefix_np`)."""
        cfg = self.cfg
        table = cfg.progressive_table if table is None else table
        if chunk is None:
            return sample_fixed(table, h0 % table.size, j, depth=depth, check=False,
                                digits=self._digits(bits), count=n, projections=cfg.projections)
        return self._screen_read(h0, chunk * n + j, n, bits, cells=False)

    def _screen_read(self, h0, entry, n, bits, cells):
        """Entry ``entry`` of the block sequence (or, with ``cells``, of its cell-ordered
        chunks) of the screen tile keyed by ``h0``."""
        table, digits = self.cfg.progressive_table, self._digits(bits)
        pre = device_screen(DeviceTable.get(table, mi.UInt32), n, digits, cells)
        j = (h0 % len(screen_tiles(table))) * (n << 2 * self.cfg.screen_levels) + entry
        if digits == 16:
            v = dr.gather(mi.UInt32, pre, j)
            return v << 16, v & 0xFFFF0000
        return gather_pair(pre, j)

    def _net_cell(self, h0, h1, j, n, depth, bits):
        """The final s x s cell (after the symmetry; the shift and scramble act below
        it) of index ``j`` of the tile and symmetry keyed by ``h0``, ``h1``: (cx, cy)."""
        X, Y = self._fixed(h0, j, n, depth, bits, self._chunk(h0, film=True))
        return _cell_after_symmetry(X, Y, h1 & 7, (n.bit_length() - 1) // 2)

    def _in_net_cell(self, h0, cell, n, bits, chunk=None, table=None):
        """The 32-bit digits of the sample of the tile keyed by ``h0`` in its own cell
        ``cell = cy * s + cx`` (a net has one): one gather from ``table``'s prefix in cell
        order (with ``screen_space``, of the pixel's chunk of the block's sequence)."""
        cfg = self.cfg
        table = cfg.progressive_table if table is None else table
        if chunk is not None:
            return self._screen_read(h0, chunk * n + cell, n, bits, cells=True)
        digits = self._digits(bits)
        pre = _cell_prefix(table, n, digits, cfg.projections)
        j = (h0 % table.size) * n + cell
        if digits == 16:
            v = dr.gather(mi.UInt32, pre, j)
            return v << 16, v & 0xFFFF0000
        return gather_pair(pre, j)

    def _net_orthogonal_cell(self, dim, h1, h2, h3, n, depth, bits):
        """The tile's own cell ``cy * s + cx`` of dimension ``dim`` >= 1 for N = 4^m: the
        one whose final cell is (pi(a + l1 b) + u, pi'(a + l2 b) + v) over GF(2^m), (a, b) the
        film's cell -- two columns of the orthogonal array OA(s^2, s + 1, s, 2) (Bose),
        l1 != l2 nonzero, a disjoint pair to each of dimensions 1 .. (s - 1) / 2 from a
        random start per pixel.
        Uniform: the XOR shifts u, v make the cell uniform and independent of the tile
        and symmetry, and a net's cells are a bijection of its indices."""
        m = (n.bit_length() - 1) // 2
        s = 1 << m
        if self._film_cell is not None:  # the film's cell and start, from its draw in this trace
            a, b, start = self._film_cell
        else:  # drawn again
            f0, f1, f2, _ = self._keys(mi.UInt32(0))
            a, b = self._net_cell(f0, f1, self._scrambled_index(f1 >> 3, f2), n, depth, bits)
            start = dr.mul_hi(_mix(f0 ^ _OA_PAIR), mi.UInt32(s - 1))
        t = (dim - 1 + start) % (s - 1)
        products = dr.gather(mi.UInt32, _gf_pair_table(m), t * s + b)  # l1 b | l2 b << 16
        if self.cfg.screen_space != "none":  # each pixel of the block pairs its dimensions its own way
            h2, h3 = _mix(h2 ^ (self.m_block_code * 0x9E3779B9)), _mix(h3 ^ (self.m_block_code * 0x85EBCA6B))
        u, v = _mix(h2 ^ _OA_X) >> (32 - m), _mix(h3 ^ _OA_Y) >> (32 - m)
        # the column values permuted per (pixel, dimension), then XOR-shifted (as above)
        # (s a power of two: Kensler's hash is a bijection of the m bits, no cycle walking)
        fx, fy = a ^ (products & 0xFFFF), a ^ (products >> 16)
        if "oa_permutation" not in self.cfg.ablate:
            fx, fy = _permute_pow2(fx, s, _mix(h2 ^ _OA_PERM_X)), _permute_pow2(fy, s, _mix(h3 ^ _OA_PERM_Y))
        fx, fy = fx ^ u, fy ^ v
        # undo this dimension's symmetry (mirror, then swap) to the tile's own cell
        sym = h1 & 7
        gx = fx ^ dr.select((sym & 1) != 0, mi.UInt32(s - 1), mi.UInt32(0))
        gy = fy ^ dr.select((sym & 2) != 0, mi.UInt32(s - 1), mi.UInt32(0))
        swap = (sym & 4) != 0
        cx, cy = dr.select(swap, gy, gx), dr.select(swap, gx, gy)
        return cy * s + cx

    def _multijittered(self, dim):
        """Dimension ``dim`` for N = s t samples, N not a power of two: a correlated
        multi-jittered set (Kensler 2013, "Correlated Multi-Jittered Sampling") whose
        sub-strata permutations come from a random window of the ART lattice
        (:func:`art_core.sequence.window_strata_np`).  Pixel sample j takes cell
        pi(j) = (cx, cy) of the s x t cells, x-sub-stratum rho_x[cy] + tau_x (mod t) of its
        column and y-sub-stratum rho_y[cx] + tau_y (mod s) of its row, jittered within the
        1/N x 1/N sub-cell, then a symmetry of the square.  Uniform: the cell is uniform
        (pi(j) is), the rotations tau make the sub-strata uniform and independent of it,
        the jitter the position within them; every symmetry maps strata onto strata."""
        cfg = self.cfg
        (s, t, stride), N = cfg.strata, cfg.sample_count
        h0, h1, h2, h3 = self._keys(dim)
        c = self._index(h1 >> 3, h2)
        if cfg.orthogonal:
            c = dr.select((dim == 0) | (dim > cfg.paired_dimensions), c, self._orthogonal_cell(dim, h2, s))
        cy = c // s
        cx = c - cy * s
        F = device_strata(DeviceTable.get(cfg.progressive_table, mi.UInt32), s, t, stride)
        W = dr.width(F) // (s + t)  # the windows kept (window_strata_np)
        w = (h0 % W) * (s + t)
        a, b = dr.gather(mi.UInt32, F, w + cy), dr.gather(mi.UInt32, F, w + t + cx)
        tx, ty, dx, dy = self._strata_randomization(h0, h3, c, s, t)
        a, b = _add_mod(a, tx, t), _add_mod(b, ty, s)
        gx, gy = cx * t + a, cy * s + b  # the 1D strata of N, one sample each
        sym = h1 & 7
        if s == t:
            swap = (sym & 4) != 0
            gx, gy, dx, dy = (dr.select(swap, gy, gx), dr.select(swap, gx, gy),
                              dr.select(swap, dy, dx), dr.select(swap, dx, dy))
        gx = dr.select((sym & 1) != 0, N - 1 - gx, gx)
        gy = dr.select((sym & 2) != 0, N - 1 - gy, gy)
        mask = self._in_light_group(dim) if cfg.split_strata else False
        if cfg.randomize != "none" and "stratum_offsets" not in cfg.ablate:
            # the offsets inside the 1D strata: sub-stratum sigma(g) + r of N (the strata's
            # radical-inverse order, uniformly rotated per axis), as a net's ranked offsets
            sigma = _offset_order(N)
            if mask is not True:  # (x's is replaced by the emitter lattice's in the light group)
                ix = _add_mod(dr.gather(mi.UInt32, sigma, gx), dr.mul_hi(_mix(h2 ^ _OFFSET_X), mi.UInt32(N)), N)
                dx = (mi.Float(ix) + dr.minimum(dx, float(ONE_MINUS))) * (1.0 / N)
            iy = _add_mod(dr.gather(mi.UInt32, sigma, gy), dr.mul_hi(_mix(h2 ^ _OFFSET_Y), mi.UInt32(N)), N)
            dy = (mi.Float(iy) + dr.minimum(dy, float(ONE_MINUS))) * (1.0 / N)
        if mask is not False:  # a light dimension's lattice offset (see _split_lattice)
            dx = self._split_offset(dim) if mask is True else dr.select(mask, self._split_offset(dim), dx)
        return mi.Point2f(_in_cell(mi.Float(gx), dx, N), _in_cell(mi.Float(gy), dy, N))

    def _orthogonal_cell(self, dim, key, s):
        """The cell ``cy * s + cx`` of pixel sample j in dimension ``dim`` >= 1 when N = s^2,
        s an odd prime: two columns of the Bose orthogonal array OA(s^2, s + 1, s, 2) over
        the film's cell (a, b) (Jarosz et al. 2019, "Orthogonal Array Sampling for Monte
        Carlo Rendering"), their values permuted per pixel and dimension:
        cx = pi(a + l b) + u, cy = pi'(a + (l + 1) b) + v (mod s), l = 2k + 1 for the k-th
        of the (s - 1) / 2 disjoint column pairs, one to each of dimensions 1 .. (s - 1) / 2
        from a random start per pixel (later ones pair at random: see ``paired_dimensions``).
        So film x and y are stratified jointly (s x s) with each coordinate of those
        dimensions, and those dimensions with each other (s >= 5).
        Uniform: the film's cell is, and the shifts u, v (uniform per pixel and dimension)
        make (cx, cy) uniform and independent of it."""
        f0, f1, f2, _ = self._keys(mi.UInt32(0))
        c0 = self._index(f1 >> 3, f2)  # the film's cell, as _multijittered gives it
        b = c0 // s
        a = c0 - b * s
        q = (s - 1) // 2
        k = (dim - 1 + dr.mul_hi(_mix(f0 ^ _OA_PAIR), mi.UInt32(q))) % q
        lam = 2 * k + 1
        u, v = dr.mul_hi(_mix(key ^ _OA_X), mi.UInt32(s)), dr.mul_hi(_mix(key ^ _OA_Y), mi.UInt32(s))
        # the column values permuted per (pixel, dimension), then shifted: a linear array
        # lines film and light strata up along lines, as a penumbra's edge does
        cx, cy = (a + lam * b) % s, (a + (lam + 1) * b) % s
        if "oa_permutation" not in self.cfg.ablate:
            cx = mi.permute_kensler(cx, s, _mix(key ^ _OA_PERM_X))
            cy = mi.permute_kensler(cy, s, _mix(key ^ _OA_PERM_Y))
        cx, cy = _add_mod(cx, u, s), _add_mod(cy, v, s)
        return cy * s + cx

    def _strata_randomization(self, h0, h3, c, s, t):
        """The rotations (tau_x mod t, tau_y mod s) of the sub-strata and the jitter of
        one multi-jittered sample; none with ``randomize='none'`` (the set as it is,
        offsets centred: finite, biased)."""
        if self.cfg.randomize == "none":
            return mi.UInt32(0), mi.UInt32(0), mi.Float(0.5), mi.Float(0.5)
        return (dr.mul_hi(h3, mi.UInt32(t)), dr.mul_hi(_mix(h3 ^ _STRATA_Y), mi.UInt32(s)),
                self._jitter(h0, c), self._jitter(h0 ^ _STRATA_Y, c))

    @staticmethod
    def _jitter(key, c):
        """A uniform offset in [0, 1) per sample: a hash of the sequence's key and cell."""
        return mi.Float(_mix(_mix(key ^ _JITTER) + c) >> 8) * (2.0**-24)

    def _digits(self, bits):
        """Table digits the retrieval must deliver: 16 when the digital shift
        randomizes everything below ``bits <= 16`` (half the memory traffic)."""
        return 16 if self.cfg.randomize != "none" and bits <= 16 else 32

    def _scramble(self, uniform, kx, ky):
        """With ``randomize='owen'``: the nested scramble of every digit from ``uniform +
        3`` down, both axes, seeded from the sequence's keys (else None).  It keeps every
        stratum, and below the strata it draws each point's finer digits apart, so that
        consumers that rescale (``frac(2^k x)``, ``frac(n x)``) see no two samples of a
        set alike; a digital shift alone would repeat the table's self-similar digits."""
        first = uniform + SHARED_SHIFT_DIGITS
        if self.cfg.randomize != "owen" or first >= 32:
            return None
        sx, sy = _mix(kx ^ _OWEN_X), _mix(ky ^ _OWEN_Y)
        return lambda X, Y: (ld.owen_digits(X, first, 32, sx), ld.owen_digits(Y, first, 32, sy))

    def _group_point(self, q):
        """Emitter sample ``q`` (a Python int or a UInt32) of the pixel's light group:
        cell (q mod i, q div i) of its i x i window, cyclically shifted per pixel (the
        random shift of which dimension takes which cell keeps every dimension uniform on
        its own).  One index map and one digital shift for the whole group: pixel sample
        j takes the same sample of every cell, and the group moves as one set."""
        i = self.cfg.window
        _, _, sx, sy = self.m_window
        wx, wy = _add_mod(q % i, sx, i), _add_mod(q // i, sy, i)
        _, stride, n, bits = self._group_plan()
        if stride:
            return self._window_sequence_point(wx, wy, stride, n, bits)
        return self._window_tile_point(wx, wy, bits)

    def _window_sequence_point(self, wx, wy, stride, n, gbits):
        """Cell ``(wx, wy)``'s sample of the pixel's precomputed window sequence (the
        window's digits lead: its 1D strata are 2^(m + 2b)), then the symmetry and the
        shift; with ``screen_space`` the sequence serves the block's pixels, one chunk each."""
        cfg, table, i = self.cfg, self.cfg.table, self.cfg.window
        ox, oy, _, _ = self.m_window
        b = i.bit_length() - 1
        Q = -(-table.period // stride)
        j = (((oy * Q + (ox >> 3)) * n + self._sequence_chunk()) * i + wy) * i + wx
        windows = device_windows(DeviceTable.get(table, mi.UInt32), n, i, stride, cfg.mode == "multiclass")
        X, Y = gather_pair(windows, j)
        g = self.m_group
        p = to_unit(X, Y, ox & 7, g.z >> b, g.w >> b, self._scramble(b + gbits, g.x, g.y))
        return mi.Point2f(p.x, p.y)

    def _sequence_chunk(self):
        """The chunk of the window sequence (k points, one per cell) that pixel sample j's
        light group reads.  Where the film's N = 4^m samples are a net (16 ... 1024), the
        hashed Morton code of the film's cell (a, b) (Ahmed & Wonka's order, within the
        pixel): the samples of every aligned 2^l x 2^l block of film cells read an aligned
        run of 4^l chunks, a net of 4^l k points, so film and light are stratified jointly.
        Uniform: the film's cell is, and the hashed code is a bijection of the cells.
        Elsewhere (and with ``screen_space``) the permuted index j."""
        cfg = self.cfg
        if not cfg.net_orthogonal or cfg.screen_space != "none":
            return self.m_group_index
        if self._film_chunk is not None:  # computed at this trace's first light draw
            return self._film_chunk
        n, depth, bits, _ = self._plan()
        if self._film_cell is not None:  # the film's cell, from its draw in this trace
            a, b, _ = self._film_cell
        else:  # drawn again
            f0, f1, f2, _ = self._keys(mi.UInt32(0))
            a, b = self._net_cell(f0, f1, self._scrambled_index(f1 >> 3, f2), n, depth, bits)
        m = (n.bit_length() - 1) // 2
        chunk = zsobol.index_code(zsobol.morton(a, b), m, 0, _mix(self.m_group.x ^ _FILM_ORDER_KEY))
        if self._film_cell is not None:
            self._film_chunk = chunk
        return chunk

    def _window_tile_point(self, wx, wy, gbits):
        """Cell ``(wx, wy)``'s tile of the window cut from the periodic environment (for
        i <= 2 rho + 1 its columns and rows are factors of T: a window of the aperiodic
        lattice): the tile's sample j (tiled) or class j's point (multi-class), then the
        window's symmetry on the cell and the point within it, after the shift."""
        cfg, table, i = self.cfg, self.cfg.table, self.cfg.window
        ox, oy, _, _ = self.m_window
        dev = DeviceTable.get(table, mi.UInt32)
        n = _pow2(cfg.sample_count)
        b = i.bit_length() - 1    # the window's cells: 2^b
        sym_w, g = ox & 7, self.m_group
        ids = dev.periodic(table.period + i)
        wtile = dr.gather(mi.UInt32, ids, oy + wy) * table.m + dr.gather(mi.UInt32, ids, (ox >> 3) + wx)
        if cfg.mode == "tiled":
            X, Y = sample_fixed(table, wtile, self.m_group_index, depth=depth_for(table, n), check=False,
                                digits=self._digits(gbits), count=n, projections=cfg.projections)
        else:
            X, Y = device_fixed(dev, wtile, dr.minimum(self.m_sample_index, table.classes - 1), cfg.projections)
        if i == 1 << b:  # i = 2^b: the cell's digits lead the point's, all exact
            if b > 0:
                X, Y = (mi.UInt32(wx) << (32 - b)) | (X >> b), (mi.UInt32(wy) << (32 - b)) | (Y >> b)
            p = to_unit(X, Y, sym_w, g.z >> b, g.w >> b, self._scramble(b + gbits, g.x, g.y))
            return mi.Point2f(p.x, p.y)
        local = to_unit(X, Y, sym_w, g.z, g.w, self._scramble(gbits, g.x, g.y))
        # otherwise (c + local) / i in float, clamped into the cell (rounding must not cross its edge)
        cx, cy = apply_symmetry(mi.Float(wx), mi.Float(wy), sym_w, extent=float(i - 1))
        return mi.Point2f(_in_cell(cx, local.x, i), _in_cell(cy, local.y, i))

    def to_string(self):
        c = self.cfg
        return (f"ARTSampler[\n  sample_count = {c.sample_count},\n  mode = {c.mode},\n"
                f"  table = {c.table!r},\n  light_samples = {c.light_samples},\n"
                f"  light_dimension = {c.light_dimension},\n  randomize = {c.randomize},\n"
                f"  screen_space = {c.screen_space},\n  seed = {c.seed}\n]")

# the parameter table, from its one source (mitsuba_art.parameters)
ARTSampler.__doc__ = (ARTSampler.__doc__ or "").replace("    {parameters}", rst_table())


def _add_mod(a, b, i):
    """``(a + b) mod i`` for ``a, b < i``."""
    c = a + b
    return dr.select(c >= i, c - i, c)

def _in_cell(c, local, i):
    """``(c + local) / i`` for cell ``c`` of ``i``, kept below the cell's upper edge."""
    g = (c + dr.minimum(local, float(ONE_MINUS))) / i
    return dr.minimum(dr.minimum(g, below((c + 1.0) / i)), float(ONE_MINUS))

class LDGroupedSampler(GroupedSampler):
    r"""
    .. _sampler-ld_grouped:

    Grouped low-discrepancy sampler (:monosp:`ld_grouped`)
    -------------------------------------------------------

    The low-discrepancy yardstick for *p* × *k* shadow samples (the (0,2)-sequence
    sampler with 2D sample arrays that the ART paper's §5.1 compares against):
    per pixel one Owen-scrambled (0,2)-sequence -- the first two Sobol
    dimensions with hash-based nested uniform scrambling (Burley 2020) -- of
    *p·k* points for the light group; pixel sample *j* takes points
    *j·k* … *j·k+k−1* in the *k* light dimensions, so each pixel sample's *k*
    points and the pixel's whole set are (0, m, 2)-nets for power-of-two
    counts.  Every other dimension is its own scrambled (0,2)-sequence with
    the pixel samples permuted (as ``ldsampler``).  Every sample is uniform
    (Owen scrambling, or a uniform digital shift with ``scramble=xor``).

    .. pluginparameters::

     * - sample_count
       - |int|
       - Pixel samples per pixel (default: 4).
     * - seed
       - |int|
       - Seed offset (default: 0).
     * - light_samples
       - |int|
       - *k* (default: 0 = auto, from the ``direct`` integrator by
         ``mitsuba_art.load_file``/``check_scene``).
     * - light_dimension
       - |int|
       - First dimension of the light group, 1..4 (default: auto as for ``art``).
     * - scramble
       - |string|
       - ``owen`` (default): nested uniform scrambling; ``xor``: a random
         digital shift per pixel (the plain grouped (0,2) sampler).
     * - samples_per_pass
       - |int|
       - As for ``art``.
    """

    def __init__(self, props=None, config=None, scramble=None):
        props = mi.Properties() if props is None else props
        GroupedSampler.__init__(self, props, config or LDConfig.from_properties(props, mi.is_spectral, scramble))
        self.m_group = mi.Vector2u(0)

    def _state(self):
        return GroupedSampler._state(self) + ("m_group",)

    def _seed_group(self):
        # the scramble seeds of the pixel's light-group sequence
        self.m_group, = self._per_pixel(lambda seed: (mi.Vector2u(*_hash4(seed, mi.UInt32(_GROUP_KEY))[:2]),))

    def _point(self, n, seed_x, seed_y, nbits):
        if self.cfg.scramble == "owen":
            bx, by = ld.owen(ld.sobol_bits(n, 0), seed_x), ld.owen(ld.sobol_bits(n, 1, nbits), seed_y)
        else:
            bx, by = ld.sobol_bits(n, 0) ^ seed_x, ld.sobol_bits(n, 1, nbits) ^ seed_y
        return ld.to_unit(bx, mi.Float), ld.to_unit(by, mi.Float)

    def next_1d(self, active=True):
        dim = self._next_dimension("1d")
        h0, h1, h2, _ = self._keys(dim, _SALT_1D)
        b = ld.sobol_bits(self._index(h1, h2), 0)
        return ld.to_unit(ld.owen(b, h0) if self.cfg.scramble == "owen" else b ^ h0, mi.Float)

    def next_2d(self, active=True):
        dim = self._next_dimension("2d")
        cfg = self.cfg
        k = max(1, cfg.light_samples)
        nbits = max(1, (cfg.sample_count * k - 1).bit_length())
        g0, g1 = self.m_group.x, self.m_group.y
        q = self._group_position(dim)
        if isinstance(q, int):  # in the group: point j*k + q of the pixel's sequence
            x, y = self._point(self.m_sample_index * k + q, g0, g1, nbits)
            return mi.Point2f(x, y)
        h0, h1, h2, h3 = self._keys(dim)
        if q is None:  # elsewhere: point pi(j) of the dimension's own sequence
            x, y = self._point(self._index(h1, h2), h0, h3, max(1, (cfg.sample_count - 1).bit_length()))
            return mi.Point2f(x, y)
        in_group = q < cfg.light_samples
        n = dr.select(in_group, self.m_sample_index * k + dr.select(in_group, q, 0), self._index(h1, h2))
        x, y = self._point(n, dr.select(in_group, g0, h0), dr.select(in_group, g1, h3), nbits)
        return mi.Point2f(x, y)

    def to_string(self):
        c = self.cfg
        return (f"LDGroupedSampler[\n  sample_count = {c.sample_count},\n  scramble = {c.scramble},\n"
                f"  light_samples = {c.light_samples},\n  light_dimension = {c.light_dimension},\n"
                f"  seed = {c.seed}\n]")

class ZSobolSampler(GroupedSampler):
    r"""
    .. _sampler-zsobol:

    Z-ordered Sobol sampler (:monosp:`zsobol`)
    -------------------------------------------

    The screen-space yardstick: Ahmed & Wonka 2020 (pbrt-v4's ``ZSobolSampler``),
    see :mod:`mitsuba_art.zsobol`.  Sample *j* of pixel (*x*, *y*) takes the index
    Morton(*x*, *y*) · 2^*m* + *j* (*m* = ceil(log2 ``sample_count``)), its base-4
    digits permuted by hashed permutations nested from the top, in one
    Owen-scrambled (0,2)-sequence per dimension for the whole image: every aligned
    2^*k* × 2^*k* pixel block's samples of a dimension form a (0, 2*k* + *m*, 2)-net
    (power-of-two counts), neighbouring pixels take complementary parts of it, and
    every sample is uniform.  Lanes are numbered ``pixel * samples_per_pass + j``,
    pixels row-major over the film (as Mitsuba's integrators do).

    .. pluginparameters::

     * - sample_count
       - |int|
       - Pixel samples per pixel (default: 4).
     * - seed
       - |int|
       - Seed offset (default: 0).
     * - film_width, film_height
       - |int|
       - The film's crop size (with the border when the film samples it); 0 = unset
         (default), filled from the scene by ``mitsuba_art.load_file``/``check_scene``.
         Rendering with it unset raises.
     * - samples_per_pass
       - |int|
       - As for ``art``.
    """

    def __init__(self, props=None, config=None):
        props = mi.Properties() if props is None else props
        GroupedSampler.__init__(self, props, config or ZSobolConfig.from_properties(props, mi.is_spectral))
        self.m_code = mi.UInt32(0)
        self.m_seed_hash = mi.UInt32(0)
        self.m_permutations = mi.UInt32(zsobol.PERMUTATIONS)  # a member: an input of frozen functions

    def _state(self):
        return GroupedSampler._state(self) + ("m_code", "m_seed_hash")

    def _seed_group(self):
        cfg = self.cfg
        w, h = self._check_film("zsobol sampler"), cfg.film_height
        self._bits = zsobol.index_bits(max(w, 1), max(h, 1), cfg.sample_count)
        px = self._lane_pixel
        self.m_code = zsobol.morton(px % max(w, 1), px // max(w, 1)) << self._bits[1]
        self.m_seed_hash = mi.UInt32(self._base_hash)

    def _index(self, dim):
        """The permuted sequence index of this lane's sample in dimension ``dim``, and the
        dimension's key."""
        key = zsobol.dimension_key(self.m_seed_hash, dim)
        return zsobol.index_code(self.m_code | self.m_sample_index, *self._bits, key, perms=self.m_permutations), key

    def next_1d(self, active=True):
        n, key = self._index(self._next_dimension("1d"))
        return zsobol.point(n, key, 0, mi.Float, dim2=False)

    def next_2d(self, active=True):
        n, key = self._index(self._next_dimension("2d"))
        levels, m = self._bits
        return mi.Point2f(*zsobol.point(n, key, 2 * levels + m, mi.Float))

    def to_string(self):
        c = self.cfg
        return (f"ZSobolSampler[\n  sample_count = {c.sample_count},\n  film = {c.film_width} x "
                f"{c.film_height},\n  seed = {c.seed}\n]")



def make_classes(mi, dr):
    """``{'art': ARTSampler, 'ld_grouped': LDGroupedSampler, 'zsobol': ZSobolSampler}`` for the
    current variant: each class above with this variant's ``mi.Sampler`` as its base."""
    def bind(cls, base):  # the class's own namespace on this variant's base (nanobind takes one base)
        return type(cls.__name__, (base,), {k: v for k, v in vars(cls).items() if k not in ("__dict__", "__weakref__")})
    grouped = bind(GroupedSampler, mi.Sampler)
    return {"art": bind(ARTSampler, grouped), "ld_grouped": bind(LDGroupedSampler, grouped),
            "zsobol": bind(ZSobolSampler, grouped)}
