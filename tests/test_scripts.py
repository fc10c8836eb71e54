"""The table scripts: argument checks and the point-set report, end to end on small configurations."""
import importlib.util
import json
from pathlib import Path

import pytest


def _script(name):
    path = Path(__file__).resolve().parents[1] / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(f"{name}_script", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_build_script_refuses_reuse_outside_a_nets_build(capsys):
    script = _script("build_tables")
    for argv in (["--reuse"], ["--nets", "--reuse", "--check"]):
        with pytest.raises(SystemExit):
            script.main(argv)
        assert "--reuse goes with --nets and without --check" in capsys.readouterr().err


def test_table_quality_reports_the_point_set_bars(tmp_path):
    """The report script end to end on a small configuration: its files, and the bars that
    hold by construction for the sampler's sets (every 1D stratum filled; ramps, whose
    offsets are a permutation, far below multijitter's error); the screen-space row's sets
    are nets, as a pixel's chunk of its block's sequence is."""
    import numpy as np
    from helpers import nets

    from art_core import load_table
    script = _script("table_quality")
    for N in (4, 16, 64):
        sets = script.screen_chunks(load_table(), N, 32, np.random.default_rng(N))
        assert sets.shape == (32, N, 2) and nets(sets, N.bit_length() - 1)
    assert script.main(["--table", "art64_4x4", "--N", "4", "16", "--tiles", "32", "--functions", "32",
                        "--out", str(tmp_path), "--no-figures"]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"quality.csv", "quality.json", "quality.md"}
    bars = {b["bar"]: b for b in json.loads((tmp_path / "quality.json").read_text())["art64_4x4"]["bars"]}
    assert len(bars) == 11                                          # 5 per N and the environment's
    for N in (4, 16):
        assert bars[f"every 1D stratum filled at N={N}"]["met"]
        assert bars[f"ramp MSE <= 1.25x multijitter at N={N}"]["value"] < 0.2
    rows = json.loads((tmp_path / "quality.json").read_text())["art64_4x4"]["rows"]
    assert sorted(r["N"] for r in rows if r["sampler"] == script.SCREEN_ROW) == [4, 16]


def test_screen_tile_search_ranks_every_tile_and_its_model_is_exact_at_the_limits(tmp_path):
    """The tile search end to end on a small configuration: one row per tile (36 up to the
    XOR) and model; the sampler's tile is one of them; and the model's error is that of
    the points it draws (a half-plane that covers the square has none); a sample count it
    has no block size for is refused."""
    import csv

    import numpy as np

    from mitsuba_art.sampler import SHARED_PERMUTATIONS
    script = _script("screen_tile")
    assert script.main(["--spp", "1", "--trials", "2", "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader(open(tmp_path / "tiles.csv")))
    assert len(rows) == 36 * len(script.MODELS)
    assert all(float(r["pmse1_vs_hashed"]) > 0 for r in rows)
    ours = tuple("".join(str(p >> 2 * d & 3) for d in range(4)) for p in SHARED_PERMUTATIONS)
    assert ours in {(r["p0"], r["p1"]) for r in rows}
    model = script.Model(1, 30.0, 0.0)
    model.t[:] = 2.0                                             # every half-plane covers the square
    model.area = np.ones_like(model.area)
    assert model.pmse1(None, 1, 0) == 0.0
    with pytest.raises(SystemExit):
        script.main(["--spp", "2", "--out", str(tmp_path)])


def test_argument_ranges_are_inclusive():
    """Both bounds of a documented range are accepted; one past either is refused by name."""
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
    from argcheck import in_range
    assert in_range(10, 10, 26, "--lanes") is None and in_range(26, 10, 26, "--lanes") is None
    assert "--lanes must be in [10, 26]" in in_range(27, 10, 26, "--lanes")
    assert "--lanes" in in_range(9, 10, 26, "--lanes")
    from argcheck import at_least
    assert at_least(1, 1, "--seeds") is None and "--seeds must be >= 1, got 0" in at_least(0, 1, "--seeds")


@pytest.mark.parametrize("extra", [["--name", "art64_2x2"], ["--nets"], ["--seed", "3"], ["--iterations", "2"]])
def test_build_script_builds_the_key_textures_alone(extra, capsys, monkeypatch):
    """``--keys`` builds the recorded textures: it combines with none of the table options."""
    from art_core import screen_keys

    def refuse(*a, **k):
        raise AssertionError("--keys with a table option went on to build")
    monkeypatch.setattr(screen_keys, "build_keys", refuse)
    script = _script("build_tables")
    with pytest.raises(SystemExit):
        script.main(["--keys", *extra])
    assert "--keys builds the recorded textures" in capsys.readouterr().err


@pytest.mark.parametrize("argv,match", [(["--keys", "--key-counts", "3"], "--key-counts takes counts of 1, 2, 4"),
                                        (["--keys", "--key-counts", "4,x"], "--key-counts takes counts of"),
                                        (["--key-counts", "4"], "--key-counts and --key-base go with --keys"),
                                        (["--key-base", "art"], "--key-counts and --key-base go with --keys")])
def test_build_script_refuses_key_filters_it_cannot_use(argv, match, capsys, monkeypatch):
    from art_core import screen_keys

    def refuse(*a, **k):
        raise AssertionError("a refused --key-* option went on to build")
    monkeypatch.setattr(screen_keys, "build_keys", refuse)
    with pytest.raises(SystemExit):
        _script("build_tables").main(argv)
    assert match in capsys.readouterr().err


def test_build_script_key_filters_build_only_what_they_name(tmp_path, monkeypatch):
    """``--key-base sobol --key-counts 2`` builds that one pool, and the report keeps the rows
    of the others."""
    from art_core import screen_keys
    built = []
    real = screen_keys.build_keys
    monkeypatch.setattr(screen_keys, "build_keys", lambda base, count, progress=False: built.append((base, count))
                        or real(base, count, pool=1, trials=1, integrands=2, rounds=1))
    (tmp_path / "keys.json").write_text('[{"base": "art", "count": 4, "kept": true}]')
    assert _script("build_tables").main(["--keys", "--key-base", "sobol", "--key-counts", "2", "--out", str(tmp_path),
                                         "--report", str(tmp_path), "--no-progress"]) == 0
    assert built == [("sobol", 2)] and (tmp_path / "keys" / "sobol_n2.npz").is_file()
    import json
    rows = json.loads((tmp_path / "keys.json").read_text())
    assert {(r["base"], r["count"]) for r in rows} == {("art", 4), ("sobol", 2)}
