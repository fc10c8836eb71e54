"""Rendering: the scenes loaded with a sampler and budget, the cached references and the
visibility image that marks the penumbra."""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from ..exr import read_exr, write_exr
from .config import StudyConfig


def _load(cfg, sampler, p, k, table=None):
    import mitsuba_art
    old = mitsuba_art.set_default_table(table)
    try:
        return mitsuba_art.load_file(cfg.scene, sampler=sampler, spp=p, light_samples=k, res=cfg.res)
    finally:
        mitsuba_art.set_default_table(old)


def _integrator(cfg):
    """The integrator that overrides the scene file's (``path``), or None (``direct``)."""
    import mitsuba as mi
    if cfg.integrator == "direct":
        return None
    return mi.load_dict({"type": "path", "max_depth": cfg.max_depth})


def render(scene, seed, integrator=None):
    import drjit as dr
    import mitsuba as mi
    t = time.perf_counter()
    img = mi.render(scene, seed=seed, integrator=integrator)
    dr.eval(img)
    dr.sync_thread()
    return np.array(img, dtype=np.float32), time.perf_counter() - t


def _cache_path(cfg, kind, meta):
    key = hashlib.sha256(json.dumps(meta, sort_keys=True).encode()).hexdigest()[:16]
    return Path(cfg.cache) / f"{Path(cfg.scene).stem}_{kind}_{cfg.res}_{key}.exr"


def _cached(path, meta):
    """The cached image at ``path`` if its parameters are ``meta``; None if there is none,
    or if the file is unreadable (a truncated or garbage file is rendered anew)."""
    if path.is_file():
        try:
            img, stored = read_exr(path)
        except Exception as e:  # OpenEXR raises plain exceptions on damaged files
            import warnings
            warnings.warn(f"cached image {path} is unreadable ({e}); rendering it again")
            return None
        if {k: stored.get(k) for k in meta} == meta:
            return img, stored
    return None


def scene_files(path, params=None):
    """Every file a Mitsuba XML scene loads, as ``{path: sha256}``: the scene, the files it
    ``<include>``s (recursively), and every ``filename`` parameter (meshes, textures,
    emitters' images), each resolved as Mitsuba does (relative to the including file's
    folder, then the scene's); ``$name`` values from ``params`` and the ``<default>``
    elements of the file and those that include it.  A file that cannot be found is listed as ``"missing"``."""
    import xml.etree.ElementTree as ET
    top = Path(path).resolve()
    params = {k: str(v) for k, v in (params or {}).items()}
    out = {}

    def visit(file, inherited):
        key = str(file)
        if key in out:
            return
        if not file.is_file():
            out[key] = "missing"
            return
        out[key] = _sha(file)
        try:
            root = ET.parse(file).getroot()
        except (ET.ParseError, UnicodeDecodeError):
            return  # a mesh or texture, or Mitsuba's own error at load time
        values = {d.get("name"): d.get("value") for d in root.iter("default")} | inherited | params
        for e in root.iter():
            ref = e.get("filename") if e.tag == "include" else (e.get("value") if e.get("name") == "filename"
                                                               else None)
            if not ref:
                continue
            if ref.startswith("$"):
                ref = values.get(ref[1:], ref)
            cands = [file.parent / ref, top.parent / ref]
            visit(next((c.resolve() for c in cands if c.is_file()), cands[0].resolve()), values)

    visit(top, {})
    return out


def _scene_meta(cfg, res=None):
    import mitsuba as mi
    files = scene_files(cfg.scene, {"res": res or cfg.res})
    digest = hashlib.sha256(json.dumps(sorted(files.items())).encode()).hexdigest()
    return {"scene": str(Path(cfg.scene).resolve()), "scene_sha256": digest, "res": res or cfg.res,
            "variant": cfg.variant, "mitsuba": mi.__version__}


REFERENCE_SEED = 1_000_003  # reference pass i renders with seed REFERENCE_SEED + i


def reference(cfg: StudyConfig, progress=None):
    """The cached reference image of ``cfg.scene`` and its metadata (rendered if the
    cache has no file whose parameters match)."""
    meta = dict(_scene_meta(cfg), sampler=cfg.ref_sampler, spp=cfg.ref_spp, light_samples=cfg.ref_light_samples,
                passes=cfg.ref_passes, integrator=cfg.integrator,
                **({"max_depth": cfg.max_depth} if cfg.integrator != "direct" else {}))
    path = _cache_path(cfg, "reference", meta)
    hit = _cached(path, meta)
    if hit is not None:
        return hit[0], hit[1], path, True
    scene = _load(cfg, cfg.ref_sampler, cfg.ref_spp, cfg.ref_light_samples)
    integrator = _integrator(cfg)
    halves = [[], []]
    it = range(cfg.ref_passes)
    if progress:
        it = progress(it, desc=f"reference {Path(cfg.scene).stem} ({cfg.ref_passes} passes)", leave=False)
    for i in it:
        img, _ = render(scene, seed=REFERENCE_SEED + i, integrator=integrator)
        halves[i % 2].append(img)
    img = np.mean(halves[0] + halves[1], 0)
    if halves[1]:
        # two equal halves: Var(mean of all) = E[(a - b)^2] / 4
        a, b = np.mean(halves[0], 0), np.mean(halves[1], 0)
        noise = float(np.mean((a - b) ** 2) / 4)
    else:
        noise = float("nan")
    stored = dict(meta, noise_mse=noise, samples_per_pixel=cfg.ref_spp * cfg.ref_light_samples * cfg.ref_passes,
                  seeds=[REFERENCE_SEED + i for i in range(cfg.ref_passes)])
    write_exr(path, img, stored)
    return img, stored, path, False


def _visibility_integrator():
    """``art_visibility``: per pixel sample, the fraction of ``emitter_samples`` shadow
    rays from the first hit that reach the light (R) and the fraction of emitter
    samples that face it (G), so that a pixel's partial visibility is R / G."""
    import drjit as dr
    import mitsuba as mi

    class Visibility(mi.SamplingIntegrator):
        def __init__(self, props):
            super().__init__(props)
            self.k = props.get("emitter_samples", 16)

        def sample(self, scene, sampler, ray, medium=None, active=True):
            si = scene.ray_intersect(ray, active)
            valid = si.is_valid()
            seen, facing = mi.Float(0), mi.Float(0)
            for _ in range(self.k):
                ds, w = scene.sample_emitter_direction(si, sampler.next_2d(), False, valid)
                lit = valid & (ds.pdf > 0) & (dr.max(w) > 0)
                blocked = scene.ray_test(si.spawn_ray_to(ds.p), lit)
                seen += dr.select(lit & ~blocked, 1.0, 0.0)
                facing += dr.select(lit, 1.0, 0.0)
            return mi.Color3f(seen / self.k, facing / self.k, 0.0), valid, []

    mi.register_integrator("art_visibility", lambda props: Visibility(props))


def penumbra_mask(vis):
    """Pixels whose light is partly visible: ``0.02 < R/G < 0.98`` of a visibility image."""
    v = vis[..., 0] / np.maximum(vis[..., 1], 1e-9)
    return (vis[..., 1] > 0) & (v > 0.02) & (v < 0.98)


def visibility(cfg: StudyConfig, progress=None):
    """The cached visibility image of ``cfg.scene`` (R: shadow rays that reach the light,
    G: emitter samples facing the point) and the penumbra mask (:func:`penumbra_mask`)."""
    import mitsuba as mi
    meta = dict(_scene_meta(cfg), kind="visibility", spp=cfg.visibility_spp, light_samples=16)
    path = _cache_path(cfg, "visibility", meta)
    hit = _cached(path, meta)
    if hit is None:
        # geometry alone: in a spectral variant the pass runs in its RGB twin
        variant = mi.variant()
        mi.set_variant(variant.replace("spectral", "rgb"))
        try:
            _visibility_integrator()
            scene = _load(cfg, "independent", cfg.visibility_spp, 16)
            integ = mi.load_dict({"type": "art_visibility", "emitter_samples": 16})
            img = np.array(mi.render(scene, integrator=integ, seed=7), dtype=np.float32)
        finally:
            mi.set_variant(variant)
        write_exr(path, img, meta)
    else:
        img = hit[0]
    Path(cfg.out).mkdir(parents=True, exist_ok=True)
    write_exr(Path(cfg.out) / "visibility.exr", img, meta)
    return penumbra_mask(img)


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
