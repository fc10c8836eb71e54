"""Validated parameters of the plugin's samplers (plain Python, no JIT state)."""

from __future__ import annotations

import math
from typing import Literal

from art_core.flips import light_table
from art_core.samples import (
    AUTO_PROJECTIONS,
    RANDOMIZE,
    STRATA_LIMIT,
    Plan,
    paired_dimensions,
    split_strata,
)
from art_core.samples import INDEX_SCRAMBLES as SCRAMBLES
from art_core.screen import SCREEN_POINTS, screen_levels
from art_core.sequence import PROJECTIONS as CORE_PROJECTIONS
from art_core.sequence import window_stride
from art_core.table import TableError, load_table, tables
from art_core.validate import integer

__all__ = ["Mode", "ScreenSpace", "Projections", "IndexScramble", "Randomize", "LDScramble",
           "MODES", "SCRAMBLES", "RANDOMIZE", "PROJECTIONS", "AUTO_PROJECTIONS", "STRATA_LIMIT", "LD_SCRAMBLES",
           "SCREEN_SPACE", "GroupConfig", "SamplerConfig", "LDConfig", "multiclass_table"]

#: The option types (each tuple below lists its values, for the error messages).
Mode = Literal["progressive", "tiled", "multiclass"]
ScreenSpace = Literal["none", "morton", "keys"]
Projections = Literal["auto", "table", "rooks", "nets"]
IndexScramble = Literal["permute", "xor", "none"]
Randomize = Literal["owen", "digits", "none"]
LDScramble = Literal["owen", "xor"]

MODES = ("progressive", "tiled", "multiclass")
#: How pixels relate: each its own randomization; consecutive chunks of one ART sequence
#: per block of pixels, in a randomized Morton order (Ahmed & Wonka 2020); or each its
#: own set with a digital shift from an optimized key texture (Heitz et al. 2019).
SCREEN_SPACE = ("none", "morton", "keys")
#: What a pixel's N samples of a dimension are made: a net, N-rooks, or the table's own.
PROJECTIONS = ("auto",) + CORE_PROJECTIONS
#: Scrambling of the ``ld_grouped`` (0,2)-sequences.
LD_SCRAMBLES = ("owen", "xor")
#: Film position, aperture, time, wavelength: at most four dimensions precede the
#: emitter samples of a Mitsuba sensor.
MAX_LIGHT_DIMENSION = 4

#: Table used when an ``art`` sampler names none (``mitsuba_art.set_default_table``).
_DEFAULTS: dict = {"table": None}


def multiclass_table(classes: int) -> str:
    """The shipped multi-class table with ``classes`` classes (``ValueError`` listing
    the multi-class tables when none has that many)."""
    mc: dict[int, str] = {}
    for name in tables():
        t = load_table(name)
        if t.classes > 1:
            mc.setdefault(t.classes, name)
    if classes not in mc:
        listing = ", ".join(f"{n} ({c} classes)" for c, n in sorted(mc.items()))
        raise ValueError(f"art sampler: mode 'multiclass' takes one pixel sample per class, and no shipped "
                         f"multi-class table has {classes} classes: set 'sample_count' to the class count "
                         f"of one of {listing}, or give a multi-class 'table' file")
    return mc[classes]


class GroupConfig:
    """Parameters every sampler of this package shares: counts, seed, the light group
    (``light_samples`` consecutive 2D dimensions from ``light_dimension``) and passes."""

    plugin = "art"
    grouped = True
    mode: str  # each sampler's own (SamplerConfig: its parameter)

    def __init__(self, sample_count: int, seed: int = 0, light_samples: int = 1, light_dimension: int = -1,
                 samples_per_pass: int = 0, spectral: bool = False) -> None:
        who = f"{self.plugin} sampler"
        self.sample_count = integer("sample_count", sample_count, 1, 2**31, who=who)
        self.seed = integer("seed", seed, 0, 2**32 - 1, who=who)
        self.light_dimension_auto = light_dimension == -1
        # Pinhole sensor: dimension 0 is the film position; spectral variants draw a
        # wavelength (1D) before the emitter samples.
        self.light_dimension = (1 + int(bool(spectral)) if self.light_dimension_auto else
                                integer("light_dimension", light_dimension, 1, MAX_LIGHT_DIMENSION, who=who,
                                        why="at most film, aperture, time and wavelength precede the "
                                            "emitter samples; -1 = auto"))
        # 0 = one pass of sample_count (Mitsuba's default), following set_sample_count
        self.samples_per_pass_auto = integer("samples_per_pass", samples_per_pass, 0, who=who) == 0
        self.samples_per_pass = samples_per_pass or self.sample_count
        self.films: dict = {}  # pixel count -> (width, height, sensor), registered by check_scene
        self.set_light_samples(integer("light_samples", light_samples, 0, 1 << 16, who=who))

    def set_light_samples(self, k):
        """k light samples per pixel sample; 0 = 'auto', taken from the scene's
        ``direct`` integrator by ``mitsuba_art.check_scene``/``load_file``."""
        self.light_samples, self.window_side = k, math.isqrt(k)

    def check_sample_count(self, spp):
        if spp < 1:
            raise ValueError(f"{self.plugin} sampler: 'sample_count' must be >= 1, got {spp}")
        if spp % self.samples_per_pass:
            raise ValueError(f"{self.plugin} sampler: 'sample_count' ({spp}) must be a multiple of "
                             f"'samples_per_pass' ({self.samples_per_pass})")

    def add_film(self, width, height, sensor=0):
        """Register sensor ``sensor``'s film (``check_scene``): a sampler that sensors share
        (Mitsuba shares one sampler between sensors with equal sampler parameters) takes,
        at each ``seed``, the film whose pixel count the wavefront has.  Two films of equal
        pixel count and different shapes cannot be told apart: ``ValueError``."""
        films = self.films
        w, h = int(width), int(height)
        other = films.get(w * h)
        if other is not None and other[:2] != (w, h):
            raise ValueError(f"{self.plugin} sampler: sensors {other[2]} and {sensor} share one sampler but their "
                             f"films are {other[0]} x {other[1]} and {w} x {h} pixels, which a wavefront cannot tell "
                             f"apart: give each sensor its own sampler (e.g. a different 'seed')")
        films[w * h] = (w, h, sensor)

    def film_for(self, pixels):
        """The registered film of ``pixels`` pixels, as ``(width, height)``, or None."""
        f = self.films.get(pixels)
        return None if f is None else f[:2]

    def copy(self):
        new = type(self).__new__(type(self))
        new.__dict__.update(self.__dict__)
        return new

    @classmethod
    def parse(cls, props, known, fixed=None):
        """Values of the ``known`` parameters (name -> default) from Mitsuba properties."""
        values = {k: (props.get(k) if k in props else d) for k, d in known.items()}
        unknown = [k for k in props.keys() if k not in known and not k.startswith("_")]
        if unknown:
            raise ValueError(f"{cls.plugin} sampler: unknown parameter(s) {unknown}; accepted: {sorted(known)}")
        return values


class SamplerConfig(GroupConfig):
    """The validated parameters of one ``art`` sampler."""

    def __init__(self, sample_count: int, seed: int = 0, table: str | None = None, mode: Mode = "progressive",
                 light_samples: int = 1, light_dimension: int = -1, samples_per_pass: int = 0,
                 index_scramble: IndexScramble = "permute", randomize: Randomize = "owen",
                 projections: Projections = "auto", screen_space: ScreenSpace = "none", film_width: int = 0,
                 film_height: int = 0, emitter_count: int = 0, spectral: bool = False) -> None:
        if mode not in MODES:
            raise ValueError(f"art sampler: unknown 'mode' {mode!r}; accepted values: {', '.join(MODES)}")
        self.mode = mode
        self.grouped = mode != "progressive"
        for name, value, accepted in (("index_scramble", index_scramble, SCRAMBLES),
                                      ("randomize", randomize, RANDOMIZE), ("projections", projections, PROJECTIONS)):
            if value not in accepted:
                raise ValueError(f"art sampler: unknown '{name}' {value!r}; accepted values: {', '.join(accepted)}")
        self.index_scramble, self.randomize, self.projections_option = index_scramble, randomize, projections
        if screen_space not in SCREEN_SPACE:
            raise ValueError(f"art sampler: unknown 'screen_space' {screen_space!r}; accepted values: "
                             f"{', '.join(SCREEN_SPACE)}")
        self.screen_space = screen_space
        self.screen_blocks = screen_space == "morton"   # pixels share block sequences
        why = "the film's (crop) size in pixels; 0 = unset, filled by mitsuba_art.load_file/check_scene"
        self.set_film(integer("film_width", film_width, 0, 1 << 16, who="art sampler", why=why),
                      integer("film_height", film_height, 0, 1 << 16, who="art sampler", why=why))
        self.film_explicit = (self.film_width, self.film_height) if self.film_width else None
        # 0 = auto: the scene's, set by mitsuba_art.load_file/check_scene (unset: taken as 1)
        self.emitter_count = integer("emitter_count", emitter_count, 0, 1 << 20, who="art sampler",
                                     why="the emitters the integrator picks from uniformly; 0 = auto")
        super().__init__(sample_count, seed, light_samples, light_dimension, samples_per_pass, spectral)
        # mode 'multiclass' without a table: the shipped one whose classes match sample_count
        self.table_auto = mode == "multiclass" and table is None
        if self.table_auto:
            table = self._multiclass_for(self.sample_count)
        try:
            self.table = load_table(table)
        except TableError as e:
            raise ValueError(f"art sampler: parameter 'table': {e} (shipped tables: {tables()})") from None
        if mode != "multiclass" and self.table.classes > 1:
            raise ValueError(f"art sampler: parameter 'table': {self.table.name!r} is a multi-class table "
                             f"({self.table.classes} classes), which mode {mode!r} cannot use: set "
                             f"mode='multiclass' (plugin 'art_multiclass'), or a single-class table "
                             f"({[n for n in tables() if load_table(n).classes == 1]})")
        if mode == "multiclass" and self.table.classes < 2:
            raise ValueError(f"art sampler: mode 'multiclass' needs a multi-class table; {self.table.name!r} has "
                             f"one class (shipped multi-class tables: "
                             f"{[n for n in tables() if load_table(n).classes > 1]})")
        # Dimensions outside the light group are progressive ART sequences: of the table itself,
        # or, in mode 'multiclass', of the shipped default (single-class) table.
        if mode == "multiclass":
            fallback = load_table(_DEFAULTS["table"])          # mitsuba_art.set_default_table, if single-class
            self.progressive_table = fallback if fallback.classes == 1 else load_table(None)
        else:
            self.progressive_table = self.table
        # the dimensions after the film's: the table's light flips where shipped (not with
        # screen_space, whose block sequences are the film's too)
        self.light_table = self.progressive_table if self.screen_blocks else light_table(self.progressive_table)
        self.ablate: frozenset = frozenset()
        self.check_sample_count(self.sample_count)

    def set_light_samples(self, k):
        super().set_light_samples(k)
        if self.mode != "progressive" and self.window_side ** 2 != k:
            raise ValueError(f"art sampler: mode '{self.mode}' needs a square 'light_samples' "
                             f"(1, 4, 9, 16, 25, ...: an i x i window of tiles; 0 = auto), got {k}")
        if getattr(self, "table_auto", False) and self.screen_blocks:
            self.table = load_table(self._multiclass_for(self.sample_count))  # the windows now known

    def _multiclass_for(self, spp):
        """The shipped multi-class table for ``spp`` pixel samples: with ``screen_space`` the
        one of 4 ``spp`` classes where shipped and its windows of 4 ``spp`` k points are
        precomputed (2 x 2 pixels share a window's classes), else that of ``spp``."""
        if self.screen_blocks and self.window_side >= 2:
            try:
                name = multiclass_table(4 * spp)
            except ValueError:
                name = None
            if name and window_stride(load_table(name), 4 * spp, self.window_side):
                return name
        return multiclass_table(spp)

    def check_sample_count(self, spp):
        super().check_sample_count(spp)  # >= 1 and a multiple of samples_per_pass, first
        blocks = self.table.classes // spp if self.mode == "multiclass" and self.table.classes % spp == 0 else 0
        shared = blocks in (1, 4) and (blocks == 1 or self.screen_blocks)
        if self.mode == "multiclass" and not shared:
            if self.table_auto:
                self.table = load_table(self._multiclass_for(spp))
            else:
                raise ValueError(
                    f"art sampler: mode 'multiclass' takes one pixel sample per class: 'sample_count' must be "
                    f"{self.table.classes} for table {self.table.name!r}, got {spp}")
        # what the progressive dimensions read: one plan, the NumPy engine's and references' too
        used = (self.table,) if self.mode == "tiled" else ()
        try:
            self.plan = Plan.make(self.progressive_table, spp, self.projections_option, self.randomize,
                                  self.index_scramble, who="art sampler", fit=used)
        except TableError as e:
            raise ValueError(f"art sampler: table {self.progressive_table.name!r}: {e}") from None
        self.projections = self.plan.projections
        if self.projections == "nets":
            # read (and checksum) the spaced-nets files now, not at the first render
            from art_core.flips import net_flips
            for t in {self.progressive_table, self.table, self.light_table}:
                try:
                    net_flips(t)
                except TableError as e:
                    raise ValueError(f"art sampler: table {t.name!r}: {e}") from None
        # counts that are not powers of two: multi-jittered sets (strata); N = s^2, s an odd
        # prime: later dimensions' cells are columns of a Bose orthogonal array over the
        # film's; N = 4^m >= 16 with nets: over GF(2^m) (the constructions' docstrings)
        self.strata, self.orthogonal = self.plan.strata, self.plan.orthogonal
        self.net_orthogonal = self.plan.net_orthogonal
        if self.screen_blocks:
            if spp & (spp - 1) or self.projections != "nets":
                raise ValueError(f"art sampler: screen_space={self.screen_space!r} needs a power-of-two "
                                 f"'sample_count' up to {SCREEN_POINTS // 4} with the net projections (pixels "
                                 f"share one precomputed (0, 2)-sequence), got sample_count={spp}, "
                                 f"projections={self.projections!r}: use screen_space='none'")
            self.screen_levels = screen_levels(spp)
        if self.screen_space == "keys":
            from art_core.screen_keys import KEY_COUNTS, load_keys
            if self.mode != "progressive" or spp not in KEY_COUNTS or self.randomize == "none":
                raise ValueError(f"art sampler: screen_space='keys' needs mode 'progressive', a 'sample_count' in "
                                 f"{', '.join(map(str, KEY_COUNTS))} (one key texture each) and randomize 'owen' or "
                                 f"'digits', got mode={self.mode!r}, sample_count={spp}, randomize={self.randomize!r}")
            try:  # read (and checksum) the texture now, not at the first render
                keys = load_keys("art", spp)
            except TableError as e:
                raise ValueError(f"art sampler: screen_space='keys': {e}") from None
            built = keys.provenance.get("table")
            if keys.provenance.get("table_checksum") != self.progressive_table.checksum() or self.projections != "nets":
                raise ValueError(f"art sampler: screen_space='keys': the key textures shift a tile of table "
                                 f"{built!r} with the net projections; got table={self.progressive_table.name!r}, "
                                 f"projections={self.projections!r}")

    @property
    def paired_dimensions(self):
        """Dimensions 1 .. this take orthogonal-array cells over the film's: the disjoint
        column pairs, or the light group if it is longer (:func:`~art_core.samples.paired_dimensions`)."""
        return paired_dimensions(self.sample_count, self.orthogonal, self.net_orthogonal,
                                 self.light_dimension + max(self.light_samples, 1) - 1)

    @property
    def index_range(self) -> int:
        """The indices pixel sample j's scrambled index ranges over: ``sample_count``
        (``permute``), the power of two above it (``xor``) or 0 (``none``: fixed)."""
        n = 1 << max(0, self.sample_count - 1).bit_length()
        return {"permute": self.sample_count, "xor": n, "none": 0}[self.index_scramble]

    @property
    def group_levels(self) -> int:
        """``screen_space`` in the grouped modes: the Morton levels ``K_g`` of the blocks
        of pixels that share one window sequence, each pixel a chunk of it -- in mode
        ``tiled`` the most whose ``4^K_g`` pixels' ``p k`` points
        :func:`~art_core.sequence.window_stride` precomputes, in mode ``multiclass`` 1
        where the table has 4 p classes (2 x 2 pixels share a window); else 0 (each pixel
        its own window)."""
        if not self.screen_blocks or self.mode == "progressive" or self.projections != "nets":
            return 0
        if self.mode == "multiclass":
            K = int(self.table.classes == 4 * self.sample_count)
            return K if K and window_stride(self.table, self.table.classes, self.window_side) else 0
        n, K = 1 << max(0, self.sample_count - 1).bit_length(), 0
        while window_stride(self.table, n << 2 * (K + 1), self.window_side):
            K += 1
        return K if window_stride(self.table, n << 2 * K, self.window_side) else 0

    @property
    def split_strata(self):
        """M > 0 where the light group's x offsets form a lattice over its M strata, the
        same offset for the pixel's samples (:func:`art_core.samples.split_strata`): with
        several emitters, a randomized set, per-pixel randomization, and in the grouped
        modes with k > 1 light samples a power-of-two p k (the pixel's group is one net)."""
        if self.emitter_count < 2 or self.randomize == "none" or self.screen_blocks:
            return 0
        if self.grouped and self.light_samples > 1:
            M = self.sample_count * self.light_samples
            return M if M & (M - 1) == 0 and M % self.emitter_count else 0
        if self.mode == "multiclass" or self.light_samples > 1:
            # a multi-class tile's class points are not 1D-stratified; k > 1 progressive
            # dimensions were measured better with their jittered offsets
            return 0
        return split_strata(self.sample_count, bool(self.strata), self.emitter_count)

    def set_film(self, width, height):
        """The film size whose pixels the lanes number row-major (0, 0: unset), which
        ``screen_space`` needs."""
        if (width == 0) != (height == 0):
            raise ValueError(f"art sampler: set both 'film_width' and 'film_height', got {width} x {height}")
        self.film_width, self.film_height = int(width), int(height)

    @classmethod
    def from_properties(cls, props, spectral, mode=None, screen_space=None):
        """Parse Mitsuba properties; ``mode`` presets the mode (the ``art_tiled`` and
        ``art_multiclass`` plugin names), whose light count then defaults to auto, and
        ``screen_space`` the pixel order (the ``art_screen`` and ``art_keys`` plugin names)."""
        known = {"sample_count": 4, "seed": 0, "table": _DEFAULTS["table"], "mode": mode or "progressive",
                 "light_samples": 0, "light_dimension": -1, "samples_per_pass": 0,
                 "index_scramble": "permute", "randomize": "owen", "projections": "auto",
                 "screen_space": screen_space or "none", "film_width": 0, "film_height": 0,
                 "emitter_count": 0}
        if mode == "multiclass" and "table" not in props:
            known["table"] = None  # the multi-class table matching sample_count
        values = cls.parse(props, known)
        ablate = props.get("_ablate", "")
        if mode and values["mode"] != mode:
            raise ValueError(f"art sampler: plugin 'art_{mode}' has mode '{mode}', got mode={values['mode']!r}")
        if screen_space and values["screen_space"] != screen_space:
            suffix = {"morton": "_screen"}.get(screen_space, "_" + screen_space)
            raise ValueError(f"art sampler: the '{suffix}' plugins have screen_space '{screen_space}', got "
                             f"screen_space={values['screen_space']!r}")
        cfg = cls(spectral=spectral, **values)
        cfg.set_ablate(ablate)
        return cfg

    def set_ablate(self, names: str) -> None:
        """Research switch (the ``_ablate`` property, comma-separated): turn mechanisms off
        to measure what they bring (``scripts/generalize.py --ablations``); not for renders."""
        self.ablate = frozenset(n.strip() for n in str(names).split(",") if n.strip())
        bad = sorted(self.ablate - set(ABLATABLE))
        if bad:
            raise ValueError(f"art sampler: unknown '_ablate' {bad}; accepted values: {', '.join(ABLATABLE)}")
        if "light_flips" in self.ablate:  # the dimensions after the film's read the film's flips
            self.light_table = self.progressive_table


#: Mechanisms ``_ablate`` can switch off: the light dimensions' own spaced flips, the
#: per-(pixel, dimension) permutation of the orthogonal array's column values, and the
#: multi-jittered strata's offsets in radical-inverse order (plain jitter instead).
ABLATABLE = ("light_flips", "oa_permutation", "stratum_offsets")


class LDConfig(GroupConfig):
    """The validated parameters of one ``ld_grouped`` sampler."""

    plugin = "ld_grouped"
    mode = "grouped"

    def __init__(self, sample_count: int, seed: int = 0, light_samples: int = 0, light_dimension: int = -1,
                 samples_per_pass: int = 0, scramble: LDScramble = "owen", spectral: bool = False) -> None:
        if scramble not in LD_SCRAMBLES:
            raise ValueError(f"ld_grouped sampler: unknown 'scramble' {scramble!r}; accepted values: "
                             f"{', '.join(LD_SCRAMBLES)}")
        self.scramble = scramble
        super().__init__(sample_count, seed, light_samples, light_dimension, samples_per_pass, spectral)
        self.check_sample_count(self.sample_count)
        if self.sample_count * max(1, self.light_samples) > 2**24:
            raise ValueError(f"ld_grouped sampler: sample_count x light_samples must be <= 2^24, got "
                             f"{self.sample_count} x {self.light_samples}")

    @classmethod
    def from_properties(cls, props, spectral, scramble=None):
        """``scramble`` presets the scramble (the ``ld_grouped_xor`` plugin name)."""
        known = {"sample_count": 4, "seed": 0, "light_samples": 0, "light_dimension": -1,
                 "samples_per_pass": 0, "scramble": scramble or "owen"}
        values = cls.parse(props, known)
        if scramble and values["scramble"] != scramble:
            raise ValueError(f"ld_grouped sampler: plugin 'ld_grouped_{scramble}' has scramble '{scramble}', got "
                             f"scramble={values['scramble']!r}")
        return cls(spectral=spectral, **values)


class ZSobolConfig(GroupConfig):
    """The validated parameters of one ``zsobol`` sampler: every dimension on its own
    (no light group), and the film size that numbers the lanes' pixels."""

    plugin = "zsobol"
    mode = "progressive"
    grouped = False

    def __init__(self, sample_count: int, seed: int = 0, film_width: int = 0, film_height: int = 0,
                 samples_per_pass: int = 0, spectral: bool = False) -> None:
        who = f"{self.plugin} sampler"
        super().__init__(sample_count, seed, 1, -1, samples_per_pass, spectral)
        why = "the film's (crop) size in pixels; 0 = unset, filled by mitsuba_art.load_file/check_scene"
        self.set_film(integer("film_width", film_width, 0, 1 << 16, who=who, why=why),
                      integer("film_height", film_height, 0, 1 << 16, who=who, why=why))
        self.film_explicit = (self.film_width, self.film_height) if self.film_width else None
        self.check_sample_count(self.sample_count)

    def set_film(self, width, height):
        """The film size whose pixels the lanes number row-major (0, 0: unset)."""
        from .zsobol import index_bits
        if (width == 0) != (height == 0):
            raise ValueError(f"zsobol sampler: set both 'film_width' and 'film_height', got {width} x {height}")
        self.film_width, self.film_height = int(width), int(height)
        index_bits(self.film_width, self.film_height, self.sample_count)

    def check_sample_count(self, spp):
        super().check_sample_count(spp)
        from .zsobol import index_bits
        index_bits(getattr(self, "film_width", 0), getattr(self, "film_height", 0), spp)

    @classmethod
    def from_properties(cls, props, spectral):
        known = {"sample_count": 4, "seed": 0, "film_width": 0, "film_height": 0, "samples_per_pass": 0}
        return cls(spectral=spectral, **cls.parse(props, known))


class SobolKeysConfig(ZSobolConfig):
    """The validated parameters of one ``sobol_keys`` sampler: a count with a key texture,
    and the film size that numbers the lanes' pixels."""

    plugin = "sobol_keys"

    def set_film(self, width, height):
        if (width == 0) != (height == 0):
            raise ValueError(f"sobol_keys sampler: set both 'film_width' and 'film_height', got {width} x {height}")
        self.film_width, self.film_height = int(width), int(height)

    def check_sample_count(self, spp):
        GroupConfig.check_sample_count(self, spp)
        from art_core.screen_keys import KEY_COUNTS, load_keys
        if spp not in KEY_COUNTS:
            raise ValueError(f"sobol_keys sampler: 'sample_count' must be one of {', '.join(map(str, KEY_COUNTS))} "
                             f"(one key texture each), got {spp}")
        try:
            load_keys("sobol", spp)
        except TableError as e:
            raise ValueError(f"sobol_keys sampler: {e}") from None
