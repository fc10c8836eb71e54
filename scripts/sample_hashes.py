#!/usr/bin/env python3
"""SHA-256 hashes of what every registered sampler delivers, in every mode and count regime.

Each entry draws a fixed sequence of 2D and 1D samples (the film, the light group, a BSDF-like
1D and 2D, a later dimension) over a small film in two passes, and hashes the float32
values; with ``--renders`` also a 32 x 32 render of ``scenes/bars.xml`` per
entry that sets the sampler's type alone.  A
refactoring that must not change the samples compares these before and after::

    python scripts/sample_hashes.py --out results/hashes_before.json [--renders]
    python scripts/sample_hashes.py --check tests/data/sample_hashes.json

``tests/test_hashes.py`` checks the sample hashes against ``tests/data/sample_hashes.json``
(``--write`` updates it after an intended change of the samples).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import checkout  # noqa: F401  (this checkout's art_core and mitsuba_art, not an installed copy)

#: (name, sampler dict, sample_count, light_samples): every plugin, mode and count regime.
ENTRIES: list[tuple[str, dict, int, int]] = [
    *[(f"art@{p}", {"type": "art"}, p, 1) for p in (1, 2, 4, 8, 9, 12, 16, 25, 64, 256)],
    ("art@4 xor", {"type": "art", "index_scramble": "xor"}, 4, 1),
    ("art@4 none", {"type": "art", "index_scramble": "none"}, 4, 1),
    ("art@16 digits", {"type": "art", "randomize": "digits"}, 16, 1),
    ("art@16 unrandomized", {"type": "art", "randomize": "none"}, 16, 1),
    ("art@16 table", {"type": "art", "projections": "table"}, 16, 1),
    ("art@16 rooks", {"type": "art", "projections": "rooks"}, 16, 1),
    ("art@4 2x2", {"type": "art", "table": "art64_2x2"}, 4, 1),
    ("art@16 emitters", {"type": "art", "emitter_count": 3}, 16, 1),
    ("art@4 k4", {"type": "art"}, 4, 4),
    *[(f"art_tiled@{p}x{k}", {"type": "art_tiled"}, p, k) for p, k in ((4, 4), (16, 4), (1, 16), (9, 4),
                                                                      (3, 16), (4, 9), (64, 16), (16, 1))],
    ("art_tiled@4x4 emitters", {"type": "art_tiled", "emitter_count": 3}, 4, 4),
    *[(f"art_multiclass@{p}x{k}", {"type": "art_multiclass"}, p, k) for p, k in ((2, 4), (4, 4), (16, 4),
                                                                                (4, 9))],
    *[(f"art_screen@{p}", {"type": "art_screen"}, p, 1) for p in (1, 2, 4, 16, 64)],
    *[(f"art_tiled_screen@{p}x{k}", {"type": "art_tiled_screen"}, p, k) for p, k in ((4, 4), (16, 4), (64, 16))],
    ("art_multiclass_screen@4x4", {"type": "art_multiclass_screen"}, 4, 4),
    *[(f"ld_grouped@{p}x{k}", {"type": "ld_grouped"}, p, k) for p, k in ((4, 4), (9, 4), (16, 1))],
    ("ld_grouped_xor@4x4", {"type": "ld_grouped_xor"}, 4, 4),
    *[(f"zsobol@{p}", {"type": "zsobol"}, p, 1) for p in (1, 4, 12)],
    *[(f"art_keys@{p}", {"type": "art_keys"}, p, 1) for p in (1, 2, 16, 64)],
    ("art_keys@4 digits", {"type": "art_keys", "randomize": "digits"}, 4, 1),
    *[(f"sobol_keys@{p}", {"type": "sobol_keys"}, p, 1) for p in (1, 8)],
]

W, H = 8, 4


def sample_hash(desc: dict, p: int, k: int, seed: int = 5) -> str:
    """The hash of two passes' draws: film, ``k`` light, 1D, 2D, 1D, 2D."""
    import drjit as dr
    import mitsuba as mi
    import numpy as np
    d = dict(desc, sample_count=p)
    if desc["type"] != "zsobol" and desc["type"].startswith(("art", "ld")):
        d["light_samples"] = k
    if "screen" in desc["type"] or desc["type"] in ("zsobol", "art_keys", "sobol_keys"):
        d.update(film_width=W, film_height=H)
    spp_pass = max(1, p // 2) if p % 2 == 0 and desc["type"].startswith("art") and p > 1 else p
    s = mi.load_dict(dict(d, samples_per_pass=spp_pass) if spp_pass != p else d)
    h = hashlib.sha256()
    for _pass in range(p // spp_pass):
        if _pass == 0:
            s.seed(seed, W * H * spp_pass)
        else:
            s.advance()
        for kind in ["2d"] * (1 + k) + ["1d", "2d", "1d", "2d"]:
            v = s.next_1d() if kind == "1d" else s.next_2d()
            arrays = [v] if kind == "1d" else [v.x, v.y]
            dr.eval(*arrays)
            for a in arrays:
                h.update(np.asarray(a.numpy(), dtype=np.float32).tobytes())
    return h.hexdigest()


def render_hash(desc: dict, p: int, k: int) -> str:
    import mitsuba as mi
    import numpy as np

    import mitsuba_art
    scene = mitsuba_art.load_file(str(checkout.ROOT / "scenes" / "bars.xml"), sampler=desc["type"], spp=p,
                                  light_samples=k, res=32)
    img = np.asarray(mi.render(scene, seed=3), dtype=np.float32)
    return hashlib.sha256(img.tobytes()).hexdigest()


def hashes(renders: bool = False) -> dict:
    import mitsuba as mi
    mi.set_variant("llvm_ad_rgb")
    import mitsuba_art  # noqa: F401
    out = {name: sample_hash(desc, p, k) for name, desc, p, k in ENTRIES}
    if renders:
        out.update({f"render {name}": render_hash(desc, p, k) for name, desc, p, k in ENTRIES
                    if len(desc) == 1})  # the scene sets the sampler's type alone
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="write the hashes to this JSON file")
    ap.add_argument("--check", type=Path, default=None, help="compare with this JSON file (exit 1 on a difference)")
    ap.add_argument("--renders", action="store_true", help="also hash a 32 x 32 render per entry")
    a = ap.parse_args(argv)
    got = hashes(a.renders)
    if a.out:
        a.out.parent.mkdir(parents=True, exist_ok=True)
        a.out.write_text(json.dumps(got, indent=1) + "\n")
        print(f"wrote {a.out}")
    if a.check:
        want = json.loads(a.check.read_text())
        bad = sorted(n for n in want if got.get(n) != want[n])
        print(f"{len(want) - len(bad)} of {len(want)} hashes equal" + (f"; differ: {bad}" if bad else ""))
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    sys.exit(checkout.run(main))
