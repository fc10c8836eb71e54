"""The generalization study: ``art`` against every Mitsuba built-in on the scene corpus.

The corpus (``scenes/corpus.json``) is split once into a *tuning* half, where designs are
measured while they are made, and a *validation* half, which judges a design already
made.  Each scene is rendered in its settings -- ``direct`` (one emitter sample per pixel
sample), ``path`` and ``spectral`` (``llvm_ad_spectral``) -- at every count p x 1 of
``COUNTS``, ``seeds`` times per sampler.  A cell's MSE is against a cached reference
(``independent``), less the reference's own noise; its standard error is over the seeds.
The headline ratio of a cell is ``art``'s MSE over the best built-in's that renders the
same count (a sampler that rounds the count, checked with ``sample_count()``, is left out
of that cell).  With ``ablations`` the ``art`` sampler is also rendered with each public
mechanism switched to its alternative (:data:`ABLATIONS`).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .exr import read_exr, write_exr
from .study import check_readme, check_writable, error_stats, render, scene_files, write_results
from .study.config import serves
from .study.metrics import perceptual_stats

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT / "scenes" / "corpus.json"
HALVES = ("tuning", "validation")
SETTINGS = ("direct", "path", "spectral")
COUNTS = (1, 4, 9, 16, 25, 49, 64)
BUILTINS = ("independent", "stratified", "multijitter", "orthogonal", "ldsampler")
#: The screen-space samplers, judged by their perceptual error ``pmse1`` (the mean square of
#: the error image after a Gaussian of sigma 1 pixel) against ``zsobol``.
SCREEN = ("zsobol", "art_keys", "sobol_keys", "art_screen")
#: The ``art`` sampler with one mechanism switched: plugin name -> parameters it sets.
ABLATIONS = {
    "art_randomize_digits": {"randomize": "digits"},        # a digital shift below the strata, no Owen digits
    "art_index_xor": {"index_scramble": "xor"},             # the index digitally shifted, not permuted
    "art_index_none": {"index_scramble": "none"},           # the table's own order
    "art_projections_rooks": {"projections": "rooks"},      # N-rooks sets instead of nets
    "art_projections_table": {"projections": "table"},      # the table's own points
    # the research switch ``_ablate`` (mitsuba_art.config.ABLATABLE): mechanisms without a parameter
    "art_no_light_flips": {"_ablate": "light_flips"},        # later dimensions read the film's flips
    "art_no_oa_permutation": {"_ablate": "oa_permutation"},  # the orthogonal array's columns unpermuted
    "art_no_stratum_offsets": {"_ablate": "stratum_offsets"},  # multi-jittered offsets plainly jittered
}
VARIANT = {"direct": "llvm_ad_rgb", "path": "llvm_ad_rgb", "spectral": "llvm_ad_spectral"}
REFERENCE_SEED = 1 << 20


@dataclasses.dataclass(frozen=True)
class Entry:
    """One scene of the corpus in one setting."""

    half: str
    scene: Path
    setting: str

    @property
    def name(self) -> str:
        return f"{self.scene.stem}/{self.setting}"


def load_corpus(path: Path = CORPUS) -> list[Entry]:
    """The corpus's entries, checked: every half named, every scene a file, every setting known."""
    data = json.loads(Path(path).read_text())
    entries = []
    for half in HALVES:
        if half not in data:
            raise ValueError(f"{path}: no {half!r} half (a corpus has {', '.join(HALVES)})")
        for scene, settings in data[half].items():
            file = Path(path).parent / scene
            if not file.is_file():
                raise ValueError(f"{path}: scene {scene!r} of the {half} half does not exist")
            for s in settings:
                if s not in SETTINGS:
                    raise ValueError(f"{path}: scene {scene!r}: unknown setting {s!r}; accepted: {', '.join(SETTINGS)}")
                entries.append(Entry(half, file, s))
    return entries


@dataclasses.dataclass
class CorpusConfig:
    """What :func:`run` renders."""

    halves: tuple = HALVES
    settings: tuple = SETTINGS
    counts: tuple = COUNTS
    samplers: tuple = ("art",) + BUILTINS
    ablations: bool = False
    scenes: tuple = ()          # scene stems to keep (empty: all)
    res: int = 64
    seeds: int = 16
    max_depth: int = 5          # path on a scene whose file has the direct integrator
    ref_spp: int = 1024
    ref_passes: int = 8
    out: str = "results/generalize"
    cache: str = "results/references"

    def __post_init__(self):
        for name, values, accepted in (("halves", self.halves, HALVES), ("settings", self.settings, SETTINGS),
                                       ("samplers", self.samplers, ("art",) + BUILTINS + SCREEN + tuple(ABLATIONS))):
            bad = [v for v in values if v not in accepted] or ([] if values else ["(none)"])
            if bad:
                raise ValueError(f"{name}: unknown {bad}; accepted: {', '.join(accepted)}")
        for name, v, lo in (("res", self.res, 8), ("seeds", self.seeds, 2), ("ref_spp", self.ref_spp, 1),
                            ("ref_passes", self.ref_passes, 2), ("max_depth", self.max_depth, 2)):
            if not isinstance(v, int) or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
        if not self.counts or any(not isinstance(c, int) or not 1 <= c <= 1024 for c in self.counts):
            raise ValueError(f"counts must be integers in 1..1024, got {self.counts!r}")
        check_writable(self.out, "out")
        check_writable(self.cache, "cache")

    def entries(self) -> list[Entry]:
        keep = [e for e in load_corpus() if e.half in self.halves and e.setting in self.settings
                and (not self.scenes or e.scene.stem in self.scenes)]
        if not keep:
            raise ValueError(f"no corpus entry has a half in {self.halves}, a setting in {self.settings} and a scene "
                             f"in {self.scenes or 'the corpus'}")
        return keep

    def all_samplers(self) -> tuple:
        return self.samplers + (tuple(ABLATIONS) if self.ablations else ())


@dataclasses.dataclass
class Cell:
    """One sampler at one count on one corpus entry."""

    half: str
    scene: str
    setting: str
    sampler: str
    count: int
    mse: float
    mse_stderr: float
    bias2: float
    bias2_stderr: float
    seconds: float
    pmse1: float = math.nan
    pmse1_stderr: float = math.nan


# ---------------------------------------------------------------------------------
# rendering
# ---------------------------------------------------------------------------------

def _declared(scene: Path) -> set:
    """The parameters (``<default name=...>``) a scene file declares."""
    return {d.get("name") for d in ET.parse(scene).getroot().iter("default")}


def register_ablations() -> None:
    """The :data:`ABLATIONS` as plugins of the current variant."""
    import mitsuba as mi

    import mitsuba_art
    mitsuba_art.register()
    art = type(mi.load_dict({"type": "art"}))  # the class the plugin registered for this variant
    for name, options in ABLATIONS.items():
        def make(props, options=options):
            for k, v in options.items():
                props[k] = v
            return art(props)
        mi.register_sampler(name, make)


def load(entry: Entry, sampler: str, spp: int, res: int):
    """The entry's scene with ``sampler`` at ``spp`` (one emitter sample under ``direct``)."""
    import mitsuba_art
    params = {"sampler": sampler, "spp": spp, "res": res}
    if "light_samples" in _declared(entry.scene):
        params["light_samples"] = 1
    return mitsuba_art.load_file(entry.scene, **params)


def integrator(entry: Entry, scene, max_depth: int):
    """``path`` for a path entry whose file has another integrator; else None (the file's)."""
    import mitsuba as mi
    if entry.setting == "path" and scene.integrator().class_name() != "PathIntegrator":
        return mi.load_dict({"type": "path", "max_depth": max_depth})
    return None


def reference_path(cfg: CorpusConfig, entry: Entry) -> Path:
    """Where the entry's reference is cached: one file per scene, setting, resolution,
    reference budget and path depth (the scene files are checked from its metadata)."""
    key = f"{entry.scene.stem}_{entry.setting}_{cfg.res}_{cfg.ref_spp}x{cfg.ref_passes}_d{cfg.max_depth}"
    return Path(cfg.cache) / "corpus" / f"{key}.exr"


def reference(cfg: CorpusConfig, entry: Entry):
    """The cached reference image of the entry and the variance of its mean (noise)."""
    path = reference_path(cfg, entry)
    files = {str(Path(k).relative_to(ROOT)) if Path(k).is_relative_to(ROOT) else k: v
             for k, v in scene_files(entry.scene).items()}
    if path.is_file():
        img, meta = read_exr(path)
        if meta.get("files") == files:
            return img, meta["noise"]
    scene = load(entry, "independent", cfg.ref_spp, cfg.res)
    integ = integrator(entry, scene, cfg.max_depth)
    imgs = np.array([render(scene, REFERENCE_SEED + i, integ)[0] for i in range(cfg.ref_passes)], dtype=np.float64)
    img = imgs.mean(0)
    noise = float(imgs.var(0, ddof=1).mean() / cfg.ref_passes)
    write_exr(path, img.astype(np.float32), {"files": files, "noise": noise, "spp": cfg.ref_spp * cfg.ref_passes})
    return img, noise


def rendered_count(entry: Entry, sampler: str, count: int, res: int) -> int:
    """The count ``sampler`` renders when asked for ``count`` (0: it refuses the count)."""
    import warnings
    if not serves(sampler, count):
        return 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = load(entry, sampler, count, res)
    return int(scene.sensors()[0].sampler().sample_count())


def render_cell(cfg: CorpusConfig, entry: Entry, sampler: str, count: int, ref, noise) -> Cell | None:
    """The cell's statistics over ``cfg.seeds`` renders; None if the sampler rounds the count."""
    import time

    import mitsuba as mi
    level = mi.log_level()
    mi.set_log_level(mi.LogLevel.Error)   # the built-ins' rounding warnings (the cell is left out)
    try:
        if rendered_count(entry, sampler, count, cfg.res) != count:
            return None
        scene = load(entry, sampler, count, cfg.res)
    finally:
        mi.set_log_level(level)
    integ = integrator(entry, scene, cfg.max_depth)
    t = time.perf_counter()
    imgs = [render(scene, seed, integ)[0] for seed in range(cfg.seeds)]
    seconds = time.perf_counter() - t
    s = error_stats(imgs, ref, noise)
    p = perceptual_stats(imgs, ref, sigmas=(1,))
    return Cell(entry.half, entry.scene.stem, entry.setting, sampler, count, s["mse_corrected"], s["mse_stderr"],
                s["bias2"], s["bias2_stderr"], seconds, p["pmse1"], p["pmse1_stderr"])


def code_digest() -> str:
    """A hash of the sampler's code (``art_core``, ``plugin``) and of the shipped tables: an
    entry's cells are reused only while it is unchanged."""
    import hashlib
    h = hashlib.sha256()
    for folder in ("art_core", "plugin"):
        for f in sorted((ROOT / folder).rglob("*")):
            if f.suffix in (".py", ".npz", ".json") and f.is_file():
                h.update(f.relative_to(ROOT).as_posix().encode() + f.read_bytes())
    return h.hexdigest()[:16]


def _entry_cells(cfg: CorpusConfig, entry: Entry, key: dict, bar=None) -> list[Cell]:
    """The entry's cells: from ``out/cells/`` when rendered with the same ``key``, else rendered
    (and stored there, so that an interrupted study resumes where it stopped)."""
    import mitsuba as mi
    path = Path(cfg.out) / "cells" / f"{entry.scene.stem}_{entry.setting}.json"
    jobs = len(cfg.all_samplers()) * len(cfg.counts)
    if path.is_file():
        stored = json.loads(path.read_text())
        if stored.get("key") == key:
            if bar:
                bar.update(jobs)
            return [Cell(**c) for c in stored["cells"]]
    mi.set_variant(VARIANT[entry.setting])
    register_ablations()
    ref, noise = reference(cfg, entry)
    cells = []
    for sampler in cfg.all_samplers():
        for count in cfg.counts:
            cell = render_cell(cfg, entry, sampler, count, ref, noise)
            if cell is not None:
                cells.append(cell)
            if bar:
                bar.update(1)
                bar.set_postfix_str(f"{entry.name} {sampler} {count}")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"key": key, "cells": [dataclasses.asdict(c) for c in cells]}))
    return cells


def run(cfg: CorpusConfig, progress=None) -> list[Cell]:
    """Every cell of the configuration, entry by entry (``progress``: a tqdm-like wrapper)."""
    entries = cfg.entries()
    bar = progress(total=len(entries) * len(cfg.all_samplers()) * len(cfg.counts), desc="corpus cells") \
        if progress else None
    key = dict(code=code_digest(), res=cfg.res, seeds=cfg.seeds, counts=list(cfg.counts),
               samplers=list(cfg.all_samplers()), max_depth=cfg.max_depth, ref=[cfg.ref_spp, cfg.ref_passes])
    cells = []
    for entry in entries:
        key["files"] = {k: v for k, v in scene_files(entry.scene).items()}
        cells += _entry_cells(cfg, entry, key, bar)
    if bar:
        bar.close()
    return cells


# ---------------------------------------------------------------------------------
# statistics and report
# ---------------------------------------------------------------------------------

@dataclasses.dataclass
class Ratio:
    """A sampler's MSE over another's in one cell, with the standard error of the ratio."""

    half: str
    scene: str
    setting: str
    count: int
    sampler: str
    against: str
    ratio: float
    stderr: float

    @property
    def loses(self) -> bool:
        """Above 1 by more than two standard errors."""
        return self.ratio - 2 * self.stderr > 1.0


def _ratio(a: Cell, b: Cell) -> tuple[float, float]:
    r = a.mse / b.mse
    return r, r * math.hypot(a.mse_stderr / a.mse, b.mse_stderr / b.mse)


def ratios(cells: list[Cell], sampler: str = "art", against: str = "best") -> list[Ratio]:
    """``sampler`` over the best built-in rendering the same count (``against='best'``) or
    over the named sampler, per (entry, count)."""
    groups: dict = {}
    for c in cells:
        groups.setdefault((c.half, c.scene, c.setting, c.count), {})[c.sampler] = c
    out = []
    for (half, scene, setting, count), g in groups.items():
        if sampler not in g:
            continue
        peers = [g[s] for s in BUILTINS if s in g] if against == "best" else [g[against]] if against in g else []
        if not peers:
            continue
        best = min(peers, key=lambda c: c.mse)
        r, se = _ratio(g[sampler], best)
        out.append(Ratio(half, scene, setting, count, sampler, best.sampler, r, se))
    return out


def geomean(values) -> float:
    v = [x for x in values if x > 0 and math.isfinite(x)]
    return float(math.exp(np.mean(np.log(v)))) if v else float("nan")


def summary(rs: list[Ratio]) -> dict:
    """Per half: the geometric mean, per setting and per count, the cells that lose."""
    out = {}
    for half in HALVES:
        h = [r for r in rs if r.half == half]
        if not h:
            continue
        out[half] = {"geomean": geomean(r.ratio for r in h), "cells": len(h),
                     "by_setting": {s: geomean(r.ratio for r in h if r.setting == s) for s in SETTINGS
                                    if any(r.setting == s for r in h)},
                     "by_count": {c: geomean(r.ratio for r in h if r.count == c)
                                  for c in sorted({r.count for r in h})},
                     "losses": [f"{r.scene}/{r.setting} at {r.count}: {r.ratio:.3f} ± {r.stderr:.3f} "
                                f"(vs {r.against})" for r in h if r.loses]}
    return out


def ratio_table(rs: list[Ratio], half: str) -> str:
    """Markdown: one row per entry, one column per count, ``ratio (best built-in)``."""
    h = [r for r in rs if r.half == half]
    counts = sorted({r.count for r in h})
    rows = sorted({(r.scene, r.setting) for r in h})
    cell = {(r.scene, r.setting, r.count): r for r in h}
    lines = ["| scene / setting | " + " | ".join(f"{c} spp" for c in counts) + " |",
             "|---|" + "---|" * len(counts)]
    for scene, setting in rows:
        vals = []
        for c in counts:
            r = cell.get((scene, setting, c))
            vals.append("—" if r is None else f"{'**' if r.loses else ''}{r.ratio:.2f}{'**' if r.loses else ''} "
                                              f"({r.against[:5]})")
        lines.append(f"| {scene} / {setting} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def ablation_table(cells: list[Cell], half: str) -> str:
    """Markdown: per ablation, its MSE over the default ``art``'s, geometric mean per setting and count."""
    lines = ["| mechanism switched | setting | " + " | ".join(f"{c} spp" for c in COUNTS) + " | all |",
             "|---|---|" + "---|" * (len(COUNTS) + 1)]
    for name, options in ABLATIONS.items():
        rs = [r for r in ratios(cells, name, "art") if r.half == half]
        if not rs:
            continue
        label = ", ".join(f"{k}={v}" for k, v in options.items())
        for setting in SETTINGS:
            s = [r for r in rs if r.setting == setting]
            if s:
                by = [geomean(r.ratio for r in s if r.count == c) for c in COUNTS]
                lines.append(f"| {label} | {setting} | " + " | ".join("—" if math.isnan(v) else f"{v:.2f}" for v in by)
                             + f" | {geomean(r.ratio for r in s):.2f} |")
    return "\n".join(lines)


def screen_rows(cells: list[Cell]) -> list[dict]:
    """Per (entry, count) with ``zsobol``: each screen-space sampler's ``pmse1`` over
    ``zsobol``'s and over ``sobol_keys``'s, and its MSE over ``art``'s (ratios and their
    standard errors)."""
    groups: dict = {}
    for c in cells:
        groups.setdefault((c.half, c.scene, c.setting, c.count), {})[c.sampler] = c
    rows = []
    for (half, scene, setting, count), g in sorted(groups.items()):
        for name in ("art_keys", "sobol_keys", "art_screen"):
            if name not in g or "zsobol" not in g:
                continue
            a, row = g[name], {"half": half, "scene": scene, "setting": setting, "count": count, "sampler": name}
            pairs = (("pmse1_vs_zsobol", "zsobol", "pmse1"), ("pmse1_vs_sobol_keys", "sobol_keys", "pmse1"),
                     ("mse_vs_art", "art", "mse"))
            for key, other, attr in pairs:
                b = g.get(other)
                if b is None or other == name:
                    continue
                r = getattr(a, attr) / getattr(b, attr)
                row[key] = r
                row[key + "_stderr"] = r * math.hypot(getattr(a, attr + "_stderr") / getattr(a, attr),
                                                      getattr(b, attr + "_stderr") / getattr(b, attr))
            rows.append(row)
    return rows


def screen_table(rows: list[dict], half: str, name: str = "art_keys") -> str:
    """Markdown: per entry and count, ``pmse1 ÷ zsobol / ÷ sobol_keys / MSE ÷ art``, and
    the geometric means per count."""
    h = [r for r in rows if r["half"] == half and r["sampler"] == name]
    counts = sorted({r["count"] for r in h})
    cell = {(r["scene"], r["setting"], r["count"]): r for r in h}
    fmt = lambda r, k: f"{r[k]:.2f}" if k in r else "—"  # noqa: E731
    lines = ["| scene / setting | " + " | ".join(f"{c} spp" for c in counts) + " |", "|---|" + "---|" * len(counts)]
    for scene, setting in sorted({(r["scene"], r["setting"]) for r in h}):
        vals = [("—" if (r := cell.get((scene, setting, c))) is None else
                 f"{fmt(r, 'pmse1_vs_zsobol')} / {fmt(r, 'pmse1_vs_sobol_keys')} / {fmt(r, 'mse_vs_art')}")
                for c in counts]
        lines.append(f"| {scene} / {setting} | " + " | ".join(vals) + " |")
    means = [" / ".join(f"{geomean(r[k] for r in h if r['count'] == c and k in r):.2f}"
                        for k in ("pmse1_vs_zsobol", "pmse1_vs_sobol_keys", "mse_vs_art")) for c in counts]
    lines.append("| **geometric mean** | " + " | ".join(means) + " |")
    return "\n".join(lines)


def markdown(cells: list[Cell]) -> str:
    rs = ratios(cells)
    s = summary(rs)
    parts = ["# Generalization study: `art` on the scene corpus", "",
             "MSE of `art` ÷ the best Mitsuba built-in rendering the same count (which one in brackets), "
             "p × 1 samples; **bold**: above 1 by more than two standard errors.", ""]
    for half in ("validation", "tuning"):
        if half not in s:
            continue
        v = s[half]
        parts += [f"## {half.capitalize()} half", "",
                  f"Geometric mean over {v['cells']} cells: **{v['geomean']:.3f}**; by setting: "
                  + ", ".join(f"{k} {x:.3f}" for k, x in v["by_setting"].items()) + "; by count: "
                  + ", ".join(f"{k} spp {x:.3f}" for k, x in v["by_count"].items()) + ".", "",
                  ratio_table(rs, half), "",
                  "Cells that lose: " + ("; ".join(v["losses"]) if v["losses"] else "none") + ".", ""]
        if any(c.sampler in ABLATIONS for c in cells):
            parts += [f"### Ablation ({half}): MSE with the mechanism switched ÷ the default `art`'s", "",
                      ablation_table(cells, half), ""]
    srows = screen_rows(cells)
    for half in ("validation", "tuning"):
        for name in ("art_keys", "art_screen"):
            if any(r["half"] == half and r["sampler"] == name for r in srows):
                parts += [f"## Screen-space error ({half} half): `{name}`", "",
                          "`pmse1` (the error image after a Gaussian of sigma 1 pixel, mean square) ÷ `zsobol`'s / "
                          "÷ `sobol_keys`'s (the same keys over Owen-Sobol nets) / MSE ÷ `art`'s, p × 1 samples.",
                          "", screen_table(srows, half, name), ""]
    return "\n".join(parts)


def write(cfg: CorpusConfig, cells: list[Cell]) -> Path:
    """``cells.csv``, ``ratios.csv``, ``summary.json`` and ``summary.md`` in ``cfg.out``."""
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, rows in (("cells.csv", cells), ("ratios.csv", ratios(cells))):
        with open(out / name, "w", newline="") as f:
            fields = [f.name for f in dataclasses.fields(rows[0])] if rows else []
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            w.writerows(dataclasses.asdict(r) for r in rows)
    srows = screen_rows(cells)
    if srows:
        fields = sorted({k for r in srows for k in r}, key=lambda k: (k not in srows[0], k))
        with open(out / "screen.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            w.writerows(srows)
    config = {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(cfg).items()}
    (out / "summary.json").write_text(json.dumps({"config": config, "summary": summary(ratios(cells))}, indent=1))
    md = markdown(cells)
    (out / "summary.md").write_text(md)
    plot_ratios(ratios(cells), out / "summary.png")
    return out / "summary.md"


def plot_ratios(rs: list[Ratio], path: Path) -> Path | None:
    """One panel per half: each entry's ratio to the best built-in against the count (log
    scales), coloured by setting; the geometric mean over the half in black."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    colours = {"direct": "#1f77b4", "path": "#d62728", "spectral": "#2ca02c"}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    if not rs:  # no built-in rendered: nothing to plot
        plt.close(fig)
        return None
    for ax, half in zip(axes, ("validation", "tuning")):
        h = [r for r in rs if r.half == half]
        if not h:
            ax.set_visible(False)
            continue
        for scene, setting in sorted({(r.scene, r.setting) for r in h}):
            pts = sorted((r.count, r.ratio) for r in h if (r.scene, r.setting) == (scene, setting))
            ax.plot(*zip(*pts), "-o", ms=3, lw=1, alpha=0.6, color=colours[setting])
        counts = sorted({r.count for r in h})
        ax.plot(counts, [geomean(r.ratio for r in h if r.count == c) for c in counts], "-k", lw=2.5,
                label="geometric mean")
        for setting, c in colours.items():
            ax.plot([], [], color=c, label=setting)
        ax.axhline(1.0, color="0.4", lw=0.8, ls="--")
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_title(f"{half} half: art ÷ best built-in at the same count", fontsize=9)
        ax.set_xlabel("pixel samples (p × 1)")
        ax.grid(True, which="both", alpha=0.25)
    axes[0].set_ylabel("MSE ratio")
    next(a for a in axes if a.get_visible()).legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


README_MARKERS = ("<!-- corpus:begin -->", "<!-- corpus:end -->")

#: The heading of a half's ablation table in the summary (:func:`markdown`).
ABLATION_HEADING = "### Ablation ("
CARRIED = "_Carried over from the last run with the ablations (this run had none)._"


def carry_ablations(new: str, old: str) -> str:
    """The summary ``new``, with ``old``'s ablation sections kept where ``new`` has none
    (a run without ``--ablations`` must not erase the last ablation study): each goes at
    the end of its half's section, marked as carried over."""
    if ABLATION_HEADING in new or ABLATION_HEADING not in old:
        return new

    def sections(text):  # heading line -> its section (up to the next heading of level <= 3)
        out, head = {}, None
        for line in text.splitlines():
            if line.startswith(("## ", "### ")):
                head = line
                out[head] = []
            elif head is not None:
                out[head].append(line)
        return out
    kept = {h: body for h, body in sections(old).items() if h.startswith(ABLATION_HEADING)}
    lines, half = [], None
    for line in new.splitlines() + ["## end"]:
        if line.startswith("## ") and half is not None:
            for h, body in kept.items():
                if h.startswith(f"{ABLATION_HEADING}{half})"):
                    lines += [h, "", CARRIED] + [b for b in body if b != CARRIED]
            half = None
        if line.startswith("## ") and line.endswith(" half"):
            half = line[3:-5].lower()
        lines.append(line)
    return "\n".join(lines[:-1]) + "\n"


def update_readme(readme, cells: list[Cell], summary_md: Path, image_dir: str = "docs") -> None:
    """The corpus study's headline: the validation half's geometric mean into the README
    (between :data:`README_MARKERS`), its table and plot into ``docs/results.md``
    (:func:`~softshadow.study.write_results`); the whole summary goes to
    ``docs/corpus_results.md`` (keeping its ablation tables when this run has none:
    :func:`carry_ablations`)."""
    readme = Path(readme)
    check_readme(readme, image_dir, README_MARKERS)
    rs = ratios(cells)
    s = summary(rs).get("validation")
    if s is None:
        raise ValueError("the README's headline is the validation half's: run the study with it")
    docs = readme.parent / image_dir
    results = docs / "corpus_results.md"
    results.write_text(carry_ablations(summary_md.read_text(), results.read_text() if results.is_file() else ""))
    import shutil
    shutil.copyfile(summary_md.with_name("summary.png"), docs / "corpus_ratios.png")
    by_setting = ", ".join(f"{k} {v:.3f}" for k, v in s["by_setting"].items())
    headline = (f"On the **validation half** of the scene corpus (`scenes/corpus.json`, held out of the design "
                f"loop), `art`'s MSE ÷ the best Mitsuba built-in rendering the same count has a geometric mean of "
                f"**{s['geomean']:.3f}** over {s['cells']} cells ({by_setting}); {len(s['losses'])} cells lose "
                f"beyond two standard errors.  Per scene and count: [{image_dir}/results.md]"
                f"({image_dir}/results.md).")
    block = (ratio_table(rs, "validation")
             + "\n\n![art over the best built-in, per scene and count](corpus_ratios.png)"
             + "\n\nBoth halves, the losses and the ablation: [corpus_results.md](corpus_results.md); what they "
               "mean: [corpus.md](corpus.md).")
    write_results(readme, README_MARKERS, block, headline, image_dir)
