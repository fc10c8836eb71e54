"""Every guard the plugins document, from one list: the values at the limit load, the values
just past it are refused at load with a message that names the parameter and what it
accepts.  One row per guard; a row's ``accept`` and ``refuse`` are parameter overrides of
its plugin's base description."""
import pytest

mi = pytest.importorskip("mitsuba")
import mitsuba_art  # noqa: E402,F401
from art_core.screen_keys import KEY_COUNTS  # noqa: E402


@pytest.fixture(scope="module", autouse=True)
def variant():
    mi.set_variant("llvm_ad_rgb")


def row(name, plugin, accept, refuse, match, **base):
    return pytest.param(dict(type=plugin, **base), accept, refuse, match, id=name)


U32, FILM = 2**32 - 1, 1 << 16
GUARDS = [
    # -- string options: every accepted value loads, an unknown one is refused with the list
    row("art.mode", "art", [{"mode": "progressive"}, {"mode": "tiled", "light_samples": 4},
                            {"mode": "multiclass", "sample_count": 4, "light_samples": 4}],
        [{"mode": "grid"}], "unknown 'mode' 'grid'; accepted values: progressive, tiled, multiclass", sample_count=4),
    row("art.index_scramble", "art", [{"index_scramble": v} for v in ("permute", "xor", "none")],
        [{"index_scramble": "shuffle"}], "accepted values: permute, xor, none", sample_count=4),
    row("art.randomize", "art", [{"randomize": v} for v in ("owen", "digits", "none")],
        [{"randomize": "full"}], "accepted values: owen, digits, none", sample_count=4),
    row("art.projections", "art", [{"projections": v} for v in ("auto", "table", "rooks", "nets")],
        [{"projections": "grid"}], "accepted values: auto, nets, rooks, table", sample_count=16),
    row("art.screen_space", "art", [{"screen_space": v} for v in ("none", "morton", "keys")],
        [{"screen_space": "hilbert"}], "accepted values: none, morton, keys", sample_count=4),
    row("ld_grouped.scramble", "ld_grouped", [{"scramble": "owen"}, {"scramble": "xor"}],
        [{"scramble": "none"}], "unknown 'scramble' 'none'; accepted values: owen, xor", sample_count=4),
    row("art._ablate", "art", [{"_ablate": "light_flips"}], [{"_ablate": "everything"}],
        "unknown '_ablate'", sample_count=4),
    row("art.unknown_parameter", "art", [{}], [{"sample_cout": 4}], r"unknown parameter\(s\) \['sample_cout'\]",
        sample_count=4),
    row("zsobol.unknown_parameter", "zsobol", [{}], [{"light_samples": 4}], r"unknown parameter\(s\)",
        sample_count=4),
    # -- tables
    row("art.table", "art", [{"table": t} for t in ("art64_2x2", "art64_4x4", "art64_4x4_rooks")],
        [{"table": "art64_9x9"}], "parameter 'table'.*shipped tables", sample_count=4),
    row("art.table_classes", "art", [{"table": "art64_4x4"}], [{"table": "art_mc4_n15"}],
        "is a multi-class table .* set mode='multiclass'", sample_count=4),
    row("art_multiclass.table_classes", "art_multiclass", [{"table": "art_mc4_n15"}], [{"table": "art64_4x4"}],
        "mode 'multiclass' needs a multi-class table", sample_count=4, light_samples=4),
    # -- counts
    row("art_multiclass.one_sample_per_class", "art_multiclass", [{"sample_count": 4}],
        [{"sample_count": 1}, {"sample_count": 2}, {"sample_count": 8}],
        "takes one pixel sample per class: 'sample_count' must be 4", table="art_mc4_n15", light_samples=4),
    row("art_tiled.square_light_samples", "art_tiled", [{"light_samples": 4}, {"light_samples": 9}],
        [{"light_samples": 5}, {"light_samples": 8}], "needs a square 'light_samples'", sample_count=4),
    row("art.samples_per_pass", "art", [{"samples_per_pass": 4}, {"samples_per_pass": 8}],
        [{"samples_per_pass": 3}, {"samples_per_pass": 16}], "must be a multiple of 'samples_per_pass'",
        sample_count=8),
    row("art_screen.counts", "art_screen", [{"sample_count": 1}, {"sample_count": 1024}],
        [{"sample_count": 3}, {"sample_count": 2048}], "needs a power-of-two 'sample_count' up to 1024"),
    row("art_keys.counts", "art_keys", [{"sample_count": n} for n in (KEY_COUNTS[0], KEY_COUNTS[-1])],
        [{"sample_count": 3}, {"sample_count": 2 * KEY_COUNTS[-1]}], "a 'sample_count' in 1, 2, 4, 8, 16, 32, 64"),
    row("art_keys.mode", "art", [{"mode": "progressive"}], [{"mode": "tiled", "light_samples": 4}],
        "screen_space='keys' needs mode 'progressive'", screen_space="keys", sample_count=4),
    row("art_keys.table", "art_keys", [{"table": "art64_4x4", "projections": "nets"}, {"projections": "auto"}],
        [{"table": "art64_2x2"}, {"projections": "table"}, {"projections": "rooks"}],
        "the key textures shift a tile of table 'art64_4x4' with the net projections", sample_count=4),
    row("art_keys.randomize", "art_keys", [{"randomize": "owen"}, {"randomize": "digits"}],
        [{"randomize": "none"}], "randomize 'owen' or 'digits'", sample_count=4),
    row("sobol_keys.counts", "sobol_keys", [{"sample_count": KEY_COUNTS[0]}, {"sample_count": KEY_COUNTS[-1]}],
        [{"sample_count": 3}, {"sample_count": 2 * KEY_COUNTS[-1]}], "must be one of 1, 2, 4, 8, 16, 32, 64"),
    row("ld_grouped.points", "ld_grouped", [{"sample_count": 4096, "light_samples": 4096}],
        [{"sample_count": 4096, "light_samples": 4097}], r"sample_count x light_samples must be <= 2\^24"),
    row("zsobol.index_bits", "zsobol", [{"film_width": 4096, "film_height": 4096, "sample_count": 256}],
        [{"film_width": 4096, "film_height": 4096, "sample_count": 512}], "more than 32"),
    # -- plugin names that preset an option
    row("art_tiled.mode", "art_tiled", [{"mode": "tiled"}], [{"mode": "progressive"}],
        "plugin 'art_tiled' has mode 'tiled'", sample_count=4, light_samples=4),
    row("art_screen.screen_space", "art_screen", [{"screen_space": "morton"}], [{"screen_space": "none"}],
        "the '_screen' plugins have screen_space 'morton'", sample_count=4),
    row("art_keys.screen_space", "art_keys", [{"screen_space": "keys"}], [{"screen_space": "morton"}],
        "the '_keys' plugins have screen_space 'keys'", sample_count=4),
    row("ld_grouped_xor.scramble", "ld_grouped_xor", [{"scramble": "xor"}], [{"scramble": "owen"}],
        "plugin 'ld_grouped_xor' has scramble 'xor'", sample_count=4),
    # -- films: both sides or neither
    *[row(f"{p}.film_pair", p, [{"film_width": 8, "film_height": 8}, {}], [{"film_width": 8}, {"film_height": 8}],
          "set both 'film_width' and 'film_height'", sample_count=4) for p in ("art", "zsobol", "sobol_keys")],
]

#: Integer ranges ``[lo, hi]`` of the samplers' parameters: both ends load, one past each is
#: refused by name (``art``'s own in ``test_reliability.py``).
RANGES = [(p, name, lo, hi, extra) for p, name, lo, hi, extra in [
    ("ld_grouped", "seed", 0, U32, {}), ("ld_grouped", "light_dimension", 1, 4, {}),
    ("ld_grouped", "light_samples", 0, 1 << 16, {}),
    ("zsobol", "seed", 0, U32, {}), ("zsobol", "film_width", 1, 1 << 12, {"film_height": 8}),
    ("sobol_keys", "seed", 0, U32, {}), ("sobol_keys", "film_width", 1, FILM, {"film_height": 8}),
    ("art_keys", "seed", 0, U32, {}), ("art_keys", "light_dimension", 1, 4, {}),
]]


@pytest.mark.parametrize("base,accept,refuse,match", GUARDS)
def test_each_guard_accepts_its_limit_and_refuses_past_it(base, accept, refuse, match):
    for over in accept:
        mi.load_dict(dict(base, **over))
    for over in refuse:
        with pytest.raises(Exception, match=match):
            mi.load_dict(dict(base, **over))


@pytest.mark.parametrize("plugin,name,lo,hi,extra", RANGES, ids=[f"{r[0]}.{r[1]}" for r in RANGES])
def test_integer_parameters_at_both_ends(plugin, name, lo, hi, extra):
    base = {"type": plugin, "sample_count": 4, **extra}
    for ok in (lo, hi):
        mi.load_dict(dict(base, **{name: ok}))
    documented = {"seed": (0, U32), "light_dimension": (1, 4), "light_samples": (0, 1 << 16),
                  "film_width": (0, FILM)}[name]
    for bad in (documented[0] - 1, documented[1] + 1):
        with pytest.raises(Exception, match=rf"'{name}' must be in \[{documented[0]}, {documented[1]}\]"):
            mi.load_dict(dict(base, **{name: bad}))
