"""The ``art`` sampler: ART sequences as a Mitsuba 3 sampler plugin.

Registered from Python (``mi.register_sampler``) for every JIT variant; see
:func:`register`.  The class is created per variant because ``mi.Sampler`` is a
different type in each.
"""

from __future__ import annotations

import math

import art_core
from art_core.table import TableError, load_table, tables

MODES = ("progressive", "tiled", "multiclass")
#: How the pixel sample index j maps to the sequence index of each dimension.
SCRAMBLES = ("permute", "xor", "none")

#: Table used when a sampler names none (set with ``mitsuba_art.set_default_table``).
_DEFAULTS = {"table": None}

#: Extra per-pixel hash input for the window origin and symmetry of tiled modes.
_WINDOW_KEY = 0x7A11ED5


class SamplerConfig:
    """The validated parameters of one ``art`` sampler (plain Python, no JIT state)."""

    def __init__(self, sample_count, seed=0, table=None, mode="progressive", light_samples=1,
                 light_dimension=-1, samples_per_pass=0, index_scramble="permute", spectral=False):
        def integer(name, value, lo, hi=None):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"art sampler: '{name}' must be an integer, got {value!r}")
            if value < lo or (hi is not None and value > hi):
                rng = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
                raise ValueError(f"art sampler: '{name}' must be {rng}, got {value}")
            return value

        self.sample_count = integer("sample_count", sample_count, 1, 2**31)
        self.seed = integer("seed", seed, 0, 2**32 - 1)
        if mode not in MODES:
            raise ValueError(f"art sampler: unknown 'mode' {mode!r}; accepted values: {', '.join(MODES)}")
        self.mode = mode
        if index_scramble not in SCRAMBLES:
            raise ValueError(f"art sampler: unknown 'index_scramble' {index_scramble!r}; accepted values: "
                             f"{', '.join(SCRAMBLES)}")
        self.index_scramble = index_scramble
        try:
            self.table = load_table(table)
        except TableError as e:
            raise ValueError(f"art sampler: parameter 'table': {e} (shipped tables: {tables()})") from None
        self.set_light_samples(integer("light_samples", light_samples, 0, 1 << 16))
        # Pinhole sensor: dimension 0 is the film position; spectral variants draw a
        # wavelength (1D) before the emitter samples (notes §3).
        self.light_dimension_auto = light_dimension == -1
        self.light_dimension = (1 + (1 if spectral else 0) if self.light_dimension_auto
                                else integer("light_dimension", light_dimension, 1))
        # 0 = one pass of sample_count (Mitsuba's default), following set_sample_count
        self.samples_per_pass_auto = integer("samples_per_pass", samples_per_pass, 0) == 0
        self.samples_per_pass = samples_per_pass or self.sample_count
        self.check_sample_count(self.sample_count)

    def set_light_samples(self, k):
        """k light samples per pixel sample; 0 = 'auto', taken from the scene's
        ``direct`` integrator by ``mitsuba_art.check_scene``/``load_file``."""
        self.light_samples, self.window = k, math.isqrt(k)
        if self.mode != "progressive" and self.window ** 2 != k:
            raise ValueError(f"art sampler: mode '{self.mode}' needs a square 'light_samples' "
                             f"(1, 4, 9, 16, 25, ...: an i x i window of tiles; 0 = auto), got {k}")

    def check_sample_count(self, spp):
        if self.mode == "multiclass" and spp != self.table.classes:
            raise ValueError(
                f"art sampler: mode 'multiclass' takes one pixel sample per class: 'sample_count' must be "
                f"{self.table.classes} for table {self.table.name!r}, got {spp}")
        if spp % self.samples_per_pass:
            raise ValueError(f"art sampler: 'sample_count' ({spp}) must be a multiple of "
                             f"'samples_per_pass' ({self.samples_per_pass})")

    @classmethod
    def from_properties(cls, props, spectral, mode=None):
        """Parse Mitsuba properties; ``mode`` presets the mode (the ``art_tiled`` and
        ``art_multiclass`` plugin names), whose light count then defaults to auto."""
        known = {"sample_count": 4, "seed": 0, "table": _DEFAULTS["table"], "mode": mode or "progressive",
                 "light_samples": 0 if mode else 1, "light_dimension": -1, "samples_per_pass": 0,
                 "index_scramble": "permute"}
        values = {k: (props.get(k) if k in props else d) for k, d in known.items()}
        unknown = [k for k in props.keys() if k not in known and not k.startswith("_")]
        if unknown:
            raise ValueError(f"art sampler: unknown parameter(s) {unknown}; accepted: {sorted(known)}")
        if mode and values["mode"] != mode:
            raise ValueError(f"art sampler: plugin 'art_{mode}' has mode '{mode}', got mode={values['mode']!r}")
        return cls(spectral=spectral, **values)


def make_class(mi, dr):
    """The ``ARTSampler`` class for the current Mitsuba variant."""
    from art_core.lattice import cell_ids
    from art_core.sequence import DeviceTable, depth_for, finish_point, sample

    class ARTSampler(mi.Sampler):
        r"""
        .. _sampler-art:

        ART sampler (:monosp:`art`, :monosp:`art_tiled`, :monosp:`art_multiclass`)
        ----------------------------------------------------------------------------

        The names ``art_tiled`` and ``art_multiclass`` preset ``mode``, so that one
        scene file with ``<sampler type="$sampler">`` serves Mitsuba's samplers and
        every ART mode.

        .. pluginparameters::

         * - sample_count
           - |int|
           - Pixel samples per pixel (default: 4).
         * - seed
           - |int|
           - Seed offset (default: 0).  The same seed gives bit-identical images.
         * - table
           - |string|
           - A shipped table name (``art_core.tables()``, the default first) or the
             path of an ART table file.
         * - mode
           - |string|
           - ``progressive`` (default): every (pixel, dimension) is its own ART
             sequence -- a random tile and symmetry from a hash of the seed -- and
             pixel sample *j* is sample *j* of it.
             ``tiled`` (paper §5.1, Fig. 5d): the ``light_samples`` = *k* = *i*²
             emitter samples of pixel sample *j* come from an *i* × *i* window of
             the ART lattice (random per pixel), sample *j* of each tile,
             scaled into the unit square: each pixel sample gets one point per tile
             and the pixel's *p·k* shadow samples are one blue-noise set.
             ``multiclass`` (Fig. 5e): as ``tiled`` with a multi-class table, pixel
             sample *j* taking class *j*'s point in each tile; ``sample_count``
             must equal the table's class count.
         * - light_samples
           - |int|
           - *k*, the ``emitter_samples`` of the ``direct`` integrator; a square in
             the tiled modes.  0 = auto: taken from the integrator by
             ``mitsuba_art.load_file``/``check_scene`` (default: 1 for ``art``,
             auto for ``art_tiled`` and ``art_multiclass``).
         * - light_dimension
           - |int|
           - Index of the first dimension of the light group (default: 1 in RGB
             variants, 2 in spectral ones, for a pinhole sensor; a thin-lens sensor
             adds one).  Dimensions outside the group behave as in progressive mode.
         * - index_scramble
           - |string|
           - How pixel sample *j* picks its sample in each dimension's sequence:
             ``permute`` (default) a random permutation of 0..``sample_count``-1
             per (pixel, dimension) -- the padding Mitsuba's samplers use, so that
             dimensions pair up independently while each keeps its whole ART set;
             ``xor`` a random digital shift; ``none`` sample *j* itself (then every
             prefix of a pixel's samples is progressive, but dimensions correlate).
             The light group of the tiled modes shares one permutation, so every
             pixel sample still takes the same sample of every window tile.
         * - samples_per_pass
           - |int|
           - Must equal the integrator's ``samples_per_pass`` when that (deprecated)
             option splits the render into passes (default: ``sample_count``).
             Mitsuba does not tell Python samplers its pass size.

        1D requests (``next_1d``) get a base-2 radical inverse of the sample index
        with a random digital scramble per (pixel, dimension): every power-of-two
        prefix of a pixel's samples is stratified.

        .. tabs::
            .. code-tab:: xml

                <sampler type="art">
                    <integer name="sample_count" value="4"/>
                    <string name="mode" value="tiled"/>
                    <integer name="light_samples" value="16"/>
                </sampler>
        """

        def __init__(self, props=None, config=None, mode=None):
            props = mi.Properties() if props is None else props
            super().__init__(props)
            self.cfg = config or SamplerConfig.from_properties(props, mi.is_spectral, mode)
            super().set_sample_count(self.cfg.sample_count)
            self._pass = 0
            self._seeded = False
            self.m_pixel_seed = mi.UInt32(0)
            self.m_window = mi.Vector2u(0)
            self.m_lane_sample = mi.UInt32(0)
            self.m_sample_index = mi.UInt32(0)
            self.m_dimension = mi.UInt32(0)

        # -- sample-count and seeding ------------------------------------------------
        def set_sample_count(self, spp):
            spp = int(spp)
            if self.cfg.samples_per_pass_auto:
                self.cfg.samples_per_pass = spp  # mi.render(scene, spp=N): one pass of N
            self.cfg.check_sample_count(spp)
            self.cfg.sample_count = spp
            super().set_sample_count(spp)

        def seed(self, seed, wavefront_size=2**32 - 1):
            super().seed(seed, wavefront_size)
            W = self.wavefront_size()
            spw = self.cfg.samples_per_pass  # lane = pixel * spw + sample within the pass
            lane = dr.arange(mi.UInt32, W)
            base = mi.UInt32(self.cfg.seed) + mi.UInt32(seed)
            dr.make_opaque(base)
            # One hash per pixel; per-dimension hashes derive from it.
            self.m_pixel_seed = mi.sample_tea_32(base, lane // spw)[0]
            # Tiled modes: per-pixel window origin, cell shift and symmetry.
            self.m_window = mi.Vector2u(mi.sample_tea_32(self.m_pixel_seed, mi.UInt32(_WINDOW_KEY)))
            self.m_lane_sample = lane % spw
            self._pass = 0
            self.m_sample_index = mi.UInt32(self.m_lane_sample)
            self.m_dimension = dr.opaque(mi.UInt32, 0)
            self._seeded = True

        # (Calling a base method through super() re-enters the Python override once
        # via the trampoline; seed and set_sample_count are idempotent, advance and
        # schedule_state do not call the base, whose counters this sampler never reads.)
        def advance(self):
            self._pass += 1
            self.m_sample_index = self.m_lane_sample + dr.opaque(mi.UInt32, self._pass * self.cfg.samples_per_pass)
            self.m_dimension = dr.opaque(mi.UInt32, 0)

        def schedule_state(self):
            dr.schedule(self.m_pixel_seed, self.m_window, self.m_lane_sample, self.m_sample_index,
                        self.m_dimension)

        def _next_dimension(self):
            if not self._seeded:
                raise RuntimeError("art sampler: seed() must be called before drawing samples")
            if self._pass * self.cfg.samples_per_pass >= self.cfg.sample_count:
                raise RuntimeError(
                    f"art sampler: pass {self._pass} runs past sample_count={self.cfg.sample_count}; if the "
                    f"integrator renders in passes (its 'samples_per_pass', or Mitsuba's own split when "
                    f"pixels x spp exceeds 2^32), give the sampler the same 'samples_per_pass'")
            dim = self.m_dimension
            self.m_dimension = dim + 1
            return dim

        # -- samples --------------------------------------------------------------
        def _index(self, key):
            """Sequence index of pixel sample j in one dimension (or light group).

            ``permute``: a random permutation of 0..sample_count-1 per key (Kensler),
            the padding Mitsuba's own samplers use, so that dimensions pair up
            independently while each keeps its whole set of samples; ``xor``: a
            random digital shift of j (keeps aligned blocks of r^(2L) samples
            stratified); ``none``: j itself.
            """
            j = self.m_sample_index
            mode = self.cfg.index_scramble
            if mode == "permute":
                return mi.permute_kensler(j, self.cfg.sample_count, key)
            if mode == "xor":
                return j ^ (key & (_pow2(self.cfg.sample_count) - 1))
            return j

        def next_1d(self, active=True):
            dim = self._next_dimension()
            h0, h1 = mi.sample_tea_32(self.m_pixel_seed, dim ^ 0x5BD1E995)
            return mi.radical_inverse_2(self._index(h1), h0)

        def next_2d(self, active=True):
            dim = self._next_dimension()
            cfg = self.cfg
            table = cfg.table
            h0, h1 = mi.sample_tea_32(self.m_pixel_seed, dim)
            tile = h0 % table.size
            sym = h1 & 7
            depth = depth_for(table, _pow2(cfg.sample_count))  # unrolled levels: all indices used
            j = self._index(h1 >> 3)
            if cfg.mode == "progressive":
                p = sample(table, tile, j, sym, depth=depth)
                return mi.Point2f(p.x, p.y)
            # Light group: emitter sample q of the window, cell (q mod i, q div i).
            if cfg.light_samples == 0:
                raise RuntimeError("art sampler: 'light_samples' is auto (0) and was never resolved: load the "
                                   "scene with mitsuba_art.load_file() or call mitsuba_art.check_scene(scene), "
                                   "or set light_samples to the direct integrator's emitter_samples")
            i = cfg.window
            q = dim - cfg.light_dimension          # wraps to a huge value below the group
            in_group = q < cfg.light_samples
            q = dr.select(in_group, q, 0)
            w0, w1 = self.m_window.x, self.m_window.y
            # A random cyclic shift per pixel of which dimension takes which window
            # cell keeps every dimension uniform on its own (e.g. under `path`).
            wx, wy = (q % i + (w0 >> 3)) % i, (q // i + (w1 >> 3)) % i
            # The window is cut from the periodic environment: for i <= 2*rho+1 its
            # columns and rows are factors of T, i.e. a window of the aperiodic lattice.
            wtile = cell_ids(table, (w0 >> 8) + wx, (w1 >> 8) + wy, periodic=True)
            # One index map for the whole group: pixel sample j takes the same sample of every tile.
            j = dr.select(in_group, self._index(w0 ^ w1), j)
            if cfg.mode == "tiled":
                s = sample(table, dr.select(in_group, wtile, tile), j,
                           dr.select(in_group, 0, sym), depth=depth)
            else:  # multiclass: class j's point of the window tile, level 0
                dev = DeviceTable.get(table, mi.UInt32)
                sx, sy = dev.point(wtile, dr.minimum(self.m_sample_index, table.classes - 1))
                s = sample(table, tile, j, sym, depth=depth)
                s = type(s)(dr.select(in_group, sx, s.x), dr.select(in_group, sy, s.y))
            g = finish_point((mi.Float(wx) + s.x) / i, (mi.Float(wy) + s.y) / i, w0 & 7)
            return mi.Point2f(dr.select(in_group, g.x, s.x), dr.select(in_group, g.y, s.y))

        # -- copies ---------------------------------------------------------------
        def _copy(self, with_state):
            other = ARTSampler(config=_copy_config(self.cfg))
            if with_state and self._seeded:
                mi.Sampler.seed(other, 0, self.wavefront_size())
                other.m_pixel_seed = mi.UInt32(self.m_pixel_seed)
                other.m_window = mi.Vector2u(self.m_window)
                other.m_lane_sample = mi.UInt32(self.m_lane_sample)
                other.m_sample_index = mi.UInt32(self.m_sample_index)
                other.m_dimension = mi.UInt32(self.m_dimension)
                other._pass, other._seeded = self._pass, True
            return other

        def clone(self):
            return self._copy(True)

        def fork(self):
            return self._copy(False)

        def to_string(self):
            c = self.cfg
            return (f"ARTSampler[\n  sample_count = {c.sample_count},\n  mode = {c.mode},\n"
                    f"  table = {c.table!r},\n  light_samples = {c.light_samples},\n"
                    f"  light_dimension = {c.light_dimension},\n  seed = {c.seed}\n]")

        def __repr__(self):
            return self.to_string()

    return ARTSampler


def _pow2(n):
    """Smallest power of two >= n."""
    return 1 << max(0, int(n) - 1).bit_length()


def _copy_config(cfg):
    new = SamplerConfig.__new__(SamplerConfig)
    new.__dict__.update(cfg.__dict__)
    return new
