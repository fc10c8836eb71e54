"""The base of the package's samplers: seeding, passes, copies and the checks of what the
integrator draws (the light group: ``light_samples`` consecutive 2D dimensions from
``light_dimension``, the emitter samples of the ``direct`` integrator)."""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import drjit as dr
import mitsuba as mi
import numpy as np

from art_core.samples import pixel_seed, seed_hash
from art_core.scramble import kensler_pow2

from .common import hash4

if TYPE_CHECKING:  # the classes are bound to each variant's mi.Sampler at registration (make_classes)
    _Sampler = mi.Sampler
else:
    _Sampler = object


class PixelSampler(_Sampler):
    """What every sampler of this package shares: seeding (one hash per pixel, lanes
    numbered ``pixel * samples_per_pass + j``), passes, copies, the index permutation and
    the light group's bookkeeping -- the checks of what the integrator draws."""

    def __init__(self, props: mi.Properties, config) -> None:
        mi.Sampler.__init__(self, props)
        self.cfg = config
        mi.Sampler.set_sample_count(self, self.cfg.sample_count)
        self._pass = 0
        self._seeded = self._drew = False
        self._ended: tuple | None = None  # (trace, dimension) of the last pass before advance()
        self._known, self._film_cell = None, None  # the dimension drawn, if known while tracing
        self._film_chunk = None  # the light group's chunk, from the film's cell (see LightWindows.chunk)
        self._trace = [0, None]  # trace-time dimension counter, kind of the last draw
        self._dim = 0  # the dimension while it is known at trace time, else None
        self.m_pixel_seed = mi.UInt32(0)
        self.m_lane_sample = mi.UInt32(0)
        self.m_sample_index = mi.UInt32(0)
        self.m_dimension = mi.UInt32(0)

    # -- sample count and seeding --------------------------------------------
    def set_sample_count(self, spp: int) -> None:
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

    def seed(self, seed: int | dr.auto.ad.UInt, wavefront_size: int = 2**32 - 1) -> None:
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
        mi.Sampler.seed(self, cast(dr.auto.ad.UInt, seed), W)  # (an int: Mitsuba converts it)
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
        self._film_cell = self._film_chunk = None  # the film's cells, traced with its draw (see ProgressiveNets.point)
        self.__dict__["_pixel_keys"] = {}  # per-pixel keys of this seed (see _keys)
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
    def advance(self) -> None:
        self._ended = (self._trace, self._dim)  # the pass just traced, for _check_trace
        self._pass += 1
        self.m_sample_index = self.m_lane_sample + dr.opaque(mi.UInt32, self._pass * self.cfg.samples_per_pass)
        self.m_dimension = dr.opaque(mi.UInt32, 0)
        self._trace, self._dim = [0, None], 0
        self._film_cell = self._film_chunk = None

    def _state(self) -> tuple[str, ...]:
        return ("m_pixel_seed", "m_lane_sample", "m_sample_index", "m_dimension")

    def schedule_state(self) -> None:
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
            # the seed's hash, which the per-pixel keys and texture offsets derive from
            other._base_hash = self._base_hash
            for a in self._state():
                v = getattr(self, a)
                setattr(other, a, type(v)(v))
            other._pass, other._seeded, other._trace, other._dim = self._pass, True, list(self._trace), self._dim
            other._known, other._film_cell, other._film_chunk = self._known, self._film_cell, self._film_chunk
        return other

    def clone(self) -> PixelSampler:
        return self._copy(True)

    def fork(self) -> PixelSampler:
        return self._copy(False)

    def __repr__(self):
        return self.to_string()

    #: The permutation of 0..N-1 for power-of-two N: Kensler's hash without cycle
    #: walking (``ld_grouped``: its dimensions are digital sequences, which a nested
    #: scramble of the index would pair digitally).
    _pow2_permutation = staticmethod(kensler_pow2)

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

    def _keys(self, dim, salt=0, known=None):
        """Four 32-bit hashes of (pixel, dimension): one TEA and two cheap mixes.  Where the
        dimension is ``known`` while tracing and a pixel has several lanes, hashed once per
        pixel and read per lane (the same values)."""
        cache = self.__dict__.get("_pixel_keys")  # (made by seed(); a copy hashes per lane)
        if known is None or cache is None or self.cfg.samples_per_pass < 4:
            return hash4(self.m_pixel_seed, dim, salt)
        if (known, salt) not in cache:
            cache[known, salt] = self._per_pixel(
                lambda seed: (mi.Vector4u(*hash4(seed, dr.opaque(mi.UInt32, known), salt)),), self._seed_of)[0]
        v = cache[known, salt]
        return v.x, v.y, v.z, v.w
