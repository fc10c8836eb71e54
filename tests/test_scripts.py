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
    offsets are a permutation, far below multijitter's error)."""
    script = _script("table_quality")
    assert script.main(["--table", "art64_4x4", "--N", "4", "16", "--tiles", "32", "--functions", "32",
                        "--out", str(tmp_path), "--no-figures"]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"quality.csv", "quality.json", "quality.md"}
    bars = {b["bar"]: b for b in json.loads((tmp_path / "quality.json").read_text())["art64_4x4"]["bars"]}
    assert len(bars) == 11                                          # 5 per N and the environment's
    for N in (4, 16):
        assert bars[f"every 1D stratum filled at N={N}"]["met"]
        assert bars[f"ramp MSE <= 1.25x multijitter at N={N}"]["value"] < 0.2
