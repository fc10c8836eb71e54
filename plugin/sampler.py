"""The ``art``, ``ld_grouped`` and ``zsobol`` samplers as Mitsuba 3 sampler plugins.

Registered from Python (``mi.register_sampler``) for every JIT variant; see
``mitsuba_art.register``.  The classes are defined once, here; ``mi.Sampler`` is a
different type in each variant, so :func:`make_classes` gives each of them that
variant's base.

``art`` dispatches each draw to the construction its resolved configuration chose
(:class:`Constructions`): the power-of-two nets (:mod:`mitsuba_art.nets`), the
multi-jittered sets at other counts (:mod:`mitsuba_art.jittered`), the tiled modes'
light windows (:mod:`mitsuba_art.windows`), the screen-space order
(:mod:`mitsuba_art.screen_order`) and the emitter lattice (:mod:`mitsuba_art.emitters`).
The sample of dimension d of pixel p at index i: ``ProgressiveNets.point`` (its keys are
``hash4`` of the pixel's seed and d; the index ``_scrambled_index``), its NumPy oracle
:func:`art_core.samples.delivered_np`.
"""

from __future__ import annotations

import dataclasses

import drjit as dr
import mitsuba as mi

from art_core.device import bits_to_float
from art_core.flips import SHARED_SHIFT_DIGITS
from art_core.samples import OWEN_X, OWEN_Y, SALT_1D
from art_core.scramble import mix

from . import ld, zsobol
from .common import code_mixed, hash4, owen_index, pow2
from .config import LDConfig, SamplerConfig, ZSobolConfig
from .emitters import EmitterLattice
from .jittered import MultiJittered
from .nets import ProgressiveNets
from .parameters import rst_table
from .pixel import PixelSampler
from .screen_keys import ScreenKeys
from .screen_order import FILM_PERMUTATIONS, SHARED_PERMUTATIONS, ScreenOrder
from .windows import LightWindows

__all__ = ["ARTSampler", "LDGroupedSampler", "ZSobolSampler", "Constructions", "make_classes",
           "SHARED_PERMUTATIONS", "FILM_PERMUTATIONS"]


@dataclasses.dataclass(frozen=True)
class Constructions:
    """What an ``art`` sampler's resolved configuration chose, once per configuration:
    each construction owns its constants and device arrays."""

    progressive: ProgressiveNets | MultiJittered   #: every dimension outside the light group
    screen: ScreenOrder | None                     #: the pixels' places in their blocks
    windows: LightWindows | None                   #: the tiled modes' light group
    emitters: EmitterLattice | None                #: the light group's lattice over several emitters
    keys: ScreenKeys | None                        #: the pixels' shifts from a key texture

    @classmethod
    def make(cls, cfg) -> "Constructions":
        screen = ScreenOrder(cfg) if cfg.screen_blocks else None
        keys = ScreenKeys(cfg) if cfg.screen_space == "keys" else None
        emitters = EmitterLattice(cfg) if cfg.split_strata else None
        progressive = MultiJittered(cfg, emitters) if cfg.strata else ProgressiveNets(cfg, screen, keys)
        film = progressive if isinstance(progressive, ProgressiveNets) else None
        return cls(progressive, screen, LightWindows(cfg, film) if cfg.grouped else None, emitters, keys)


class ARTSampler(PixelSampler):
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
    _pow2_permutation = staticmethod(owen_index)
    freezable = False

    def __init__(self, props=None, config=None, mode=None, screen_space=None):
        props = mi.Properties() if props is None else props
        PixelSampler.__init__(self, props, config or SamplerConfig.from_properties(props, mi.is_spectral, mode,
                                                                      screen_space))
        self.m_window = mi.Vector4u(0)      # window origin x (symmetry in its low bits), origin y, cell shift
        self.m_group = mi.Vector4u(0)       # the group's index key, rotation, x and y shift keys
        self.m_group_index = mi.UInt32(0)   # the sequence index every window tile gives sample j
        self.m_block_code = mi.UInt32(0)    # screen space: the pixel's Morton code in its block
        self.m_group_code = mi.UInt32(0)    # ... and in the block that shares its light window
        self.m_texel = mi.UInt32(0)         # screen_space='keys': the pixel's texel (x | y << 7, mod 128)

    def _state(self) -> tuple[str, ...]:
        return PixelSampler._state(self) + ("m_window", "m_group", "m_group_index", "m_block_code", "m_group_code",
                                       "m_texel")

    @property
    def _constructions(self) -> Constructions:
        """The constructions of the resolved configuration (made again when the sample
        count, the light group, the film or the emitters change)."""
        c = self.cfg
        key = (c.sample_count, c.light_samples, c.light_dimension, c.film_width, c.film_height, c.emitter_count,
               c.table, c.projections)
        if self.__dict__.get("_constructions_key") != key:
            self.__dict__["_constructions_value"] = Constructions.make(c)
            self.__dict__["_constructions_key"] = key
        return self.__dict__["_constructions_value"]

    @property
    def _screen(self) -> ScreenOrder | None:
        return self._constructions.screen

    def _seed_of(self, pixel):
        """The hash behind every dimension's keys: the pixel's, or with ``screen_space``
        its block's (one sequence per block and dimension)."""
        if self._screen is None:
            return PixelSampler._seed_of(self, pixel)
        return self._screen.block_seed(self, pixel, self.cfg.screen_levels)

    def _seed_group(self):
        c = self._constructions
        if c.screen:
            c.screen.seed(self)
        if c.keys:
            c.keys.seed(self)
        if c.windows:
            c.windows.seed(self)

    def advance(self) -> None:
        PixelSampler.advance(self)
        if self._constructions.windows:
            self._constructions.windows.index(self)

    # -- the randomization every construction shares ---------------------------
    def _scrambled_index(self, key, rot, code=None):
        """Pixel sample j's index in its sequence (with ``screen_space`` in its pixel's chunk,
        the keys mixed with the pixel's Morton ``code``, default its block's: every pixel
        of a block orders its chunk its own way)."""
        mode = self.cfg.index_scramble
        if self.cfg.screen_blocks:
            code = self.m_block_code if code is None else code
            key, rot = code_mixed(key, code, 0x9E3779B9), code_mixed(rot, code, 0x85EBCA6B)
        if mode == "permute":
            return self._index(key, rot)
        if mode == "xor":
            return self.m_sample_index ^ (key & (pow2(self.cfg.sample_count) - 1))
        return self.m_sample_index

    def _shift_keys(self, kx, ky, bits):
        """The digital-shift keys of one sequence (both axes), masked to the digits
        below ``bits``; zero when randomization is off."""
        if self.cfg.randomize == "none":
            return mi.UInt32(0), mi.UInt32(0)
        mask = (0xFFFFFFFF >> bits) if bits < 32 else 0
        return kx & mask, ky & mask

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
        sx, sy = mix(kx ^ OWEN_X), mix(ky ^ OWEN_Y)
        return lambda X, Y: (ld.owen_digits(X, first, 32, sx), ld.owen_digits(Y, first, 32, sy))

    # -- draws: dispatch to the constructions -----------------------------------
    def next_1d(self, active: bool | dr.auto.ad.Bool = True) -> dr.auto.ad.Float:
        dim = self._next_dimension("1d")
        return self._constructions.progressive.draw_1d(self, dim, self._keys(dim, SALT_1D, known=self._known))

    def next_2d(self, active: bool | dr.auto.ad.Bool = True) -> mi.Point2f:
        dim = self._next_dimension("2d")
        p = self._next_point(dim)
        emitters = self._constructions.emitters
        if emitters and not self.cfg.strata:  # (multi-jittered sets: inside their point)
            p = emitters.apply(self, p, dim)
        return p

    def _next_point(self, dim):
        cfg, c = self.cfg, self._constructions
        # a group of one light sample is one cell: where the progressive dimension pairs its
        # cells with the film's (orthogonal arrays) or has its own set (counts that are not
        # powers of two; screen_space: the block sequence), it takes that dimension
        one_cell = cfg.light_samples == 1 and cfg.mode == "tiled" and (
            cfg.strata or cfg.net_orthogonal or cfg.screen_blocks)
        if not c.windows or one_cell:
            return c.progressive.point(self, dim)
        q = self._group_position(dim)
        if q is None:  # outside the light group (known while tracing)
            return c.progressive.point(self, dim)
        if isinstance(q, int):  # inside it, at emitter sample q
            return c.windows.point(self, q)
        in_group = q < cfg.light_samples  # not known (a recorded loop): both, selected
        p, g = c.progressive.point(self, dim), c.windows.point(self, dr.select(in_group, q, 0))
        return mi.Point2f(dr.select(in_group, g.x, p.x), dr.select(in_group, g.y, p.y))

    def to_string(self) -> str:
        c = self.cfg
        return (f"ARTSampler[\n  sample_count = {c.sample_count},\n  mode = {c.mode},\n"
                f"  table = {c.table!r},\n  light_samples = {c.light_samples},\n"
                f"  light_dimension = {c.light_dimension},\n  randomize = {c.randomize},\n"
                f"  screen_space = {c.screen_space},\n  seed = {c.seed}\n]")


# the parameter table, from its one source (mitsuba_art.parameters)
ARTSampler.__doc__ = (ARTSampler.__doc__ or "").replace("    {parameters}", rst_table())


class LDGroupedSampler(PixelSampler):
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
        PixelSampler.__init__(self, props, config or LDConfig.from_properties(props, mi.is_spectral, scramble))
        self.m_group = mi.Vector2u(0)

    def _state(self) -> tuple[str, ...]:
        return PixelSampler._state(self) + ("m_group",)

    def _seed_group(self):
        # the scramble seeds of the pixel's light-group sequence
        self.m_group, = self._per_pixel(lambda seed: (mi.Vector2u(*hash4(seed, mi.UInt32(ld.GROUP_KEY))[:2]),))

    def _point(self, n, seed_x, seed_y, nbits):
        if self.cfg.scramble == "owen":
            bx, by = ld.owen(ld.sobol_bits(n, 0), seed_x), ld.owen(ld.sobol_bits(n, 1, nbits), seed_y)
        else:
            bx, by = ld.sobol_bits(n, 0) ^ seed_x, ld.sobol_bits(n, 1, nbits) ^ seed_y
        return bits_to_float(bx, mi.Float), bits_to_float(by, mi.Float)

    def next_1d(self, active: bool | dr.auto.ad.Bool = True) -> dr.auto.ad.Float:
        dim = self._next_dimension("1d")
        h0, h1, h2, _ = self._keys(dim, SALT_1D)
        b = ld.sobol_bits(self._index(h1, h2), 0)
        return bits_to_float(ld.owen(b, h0) if self.cfg.scramble == "owen" else b ^ h0, mi.Float)

    def next_2d(self, active: bool | dr.auto.ad.Bool = True) -> mi.Point2f:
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

    def to_string(self) -> str:
        c = self.cfg
        return (f"LDGroupedSampler[\n  sample_count = {c.sample_count},\n  scramble = {c.scramble},\n"
                f"  light_samples = {c.light_samples},\n  light_dimension = {c.light_dimension},\n"
                f"  seed = {c.seed}\n]")

class ZSobolSampler(PixelSampler):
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
        PixelSampler.__init__(self, props, config or ZSobolConfig.from_properties(props, mi.is_spectral))
        self.m_code = mi.UInt32(0)
        self.m_seed_hash = mi.UInt32(0)
        self.m_permutations = mi.UInt32(zsobol.PERMUTATIONS)  # a member: an input of frozen functions

    def _state(self) -> tuple[str, ...]:
        return PixelSampler._state(self) + ("m_code", "m_seed_hash")

    def _seed_group(self):
        cfg = self.cfg
        w, h = self._check_film("zsobol sampler"), cfg.film_height
        self._bits = zsobol.index_bits(max(w, 1), max(h, 1), cfg.sample_count)
        px = self._lane_pixel
        self.m_code = zsobol.morton(px % max(w, 1), px // max(w, 1)) << self._bits[1]
        self.m_seed_hash = mi.UInt32(self._base_hash)

    def _sequence_index(self, dim):
        """The permuted sequence index of this lane's sample in dimension ``dim``, and the
        dimension's key."""
        key = zsobol.dimension_key(self.m_seed_hash, dim)
        return zsobol.index_code(self.m_code | self.m_sample_index, *self._bits, key, perms=self.m_permutations), key

    def next_1d(self, active: bool | dr.auto.ad.Bool = True) -> dr.auto.ad.Float:
        n, key = self._sequence_index(self._next_dimension("1d"))
        return zsobol.point(n, key, 0, mi.Float, dim2=False)

    def next_2d(self, active: bool | dr.auto.ad.Bool = True) -> mi.Point2f:
        n, key = self._sequence_index(self._next_dimension("2d"))
        levels, m = self._bits
        return mi.Point2f(*zsobol.point(n, key, 2 * levels + m, mi.Float))

    def to_string(self) -> str:
        c = self.cfg
        return (f"ZSobolSampler[\n  sample_count = {c.sample_count},\n  film = {c.film_width} x "
                f"{c.film_height},\n  seed = {c.seed}\n]")


def make_classes(mi, dr):
    """``{'art': ARTSampler, 'ld_grouped': LDGroupedSampler, 'zsobol': ZSobolSampler, 'sobol_keys':
    SobolKeysSampler}`` for the
    current variant: each class above with this variant's ``mi.Sampler`` as its base."""
    def bind(cls, base):  # the class's own namespace on this variant's base (nanobind takes one base)
        return type(cls.__name__, (base,), {k: v for k, v in vars(cls).items() if k not in ("__dict__", "__weakref__")})
    pixel = bind(PixelSampler, mi.Sampler)
    from .sobol_keys import SobolKeysSampler
    return {"art": bind(ARTSampler, pixel), "ld_grouped": bind(LDGroupedSampler, pixel),
            "zsobol": bind(ZSobolSampler, pixel), "sobol_keys": bind(SobolKeysSampler, pixel)}
