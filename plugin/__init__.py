"""Mitsuba 3 plugin package of the ART sampler (import name ``mitsuba_art``).

Importing it registers the ``art`` sampler for Mitsuba's current variant and for
every variant set later, so that ``<sampler type="art">`` works in scene XML and
``{'type': 'art'}`` in dictionaries::

    import mitsuba as mi
    import mitsuba_art
    mi.set_variant('llvm_ad_rgb')
    scene = mi.load_file('scenes/bars.xml', sampler='art')

It also makes sure Dr.Jit uses a working libLLVM (``art_core._llvm``): in an
``llvm_*`` variant with an unusable LLVM, loading the sampler raises with what
to install instead of letting LLVM abort the process.  Scalar variants are not
supported (the sampler is vectorized): loading it there raises a clear error.
"""

from __future__ import annotations

import numbers
import os
from typing import TYPE_CHECKING, Any

import art_core  # noqa: F401  (configures DRJIT_LIBLLVM_PATH if still possible)
from art_core._llvm import llvm_status, require_working_llvm

from .config import MODES, GroupConfig, LDConfig, SamplerConfig, ZSobolConfig

if TYPE_CHECKING:
    from art_core.table import Table

__all__ = ["set_default_table", "register", "check_variant", "check_scene", "load_file", "light_dimension",
           "llvm_status", "require_working_llvm", "MODES", "SamplerConfig", "LDConfig",
           "ZSobolConfig", "SAMPLERS", "film_size", "emitter_count"]

#: The plugin names this package registers.
SAMPLERS = ("art", "art_tiled", "art_multiclass", "art_screen", "art_tiled_screen", "art_multiclass_screen",
            "art_keys", "ld_grouped", "ld_grouped_xor", "zsobol", "sobol_keys")

_classes: dict = {}


def set_default_table(table: str | os.PathLike | Table | None = None) -> str | os.PathLike | Table | None:
    """Use ``table`` (a shipped name, a file or a ``Table``; None: the shipped default)
    for every ``art`` sampler that names none, e.g. in scene files shared with
    Mitsuba's samplers.  Returns the previous setting."""
    from art_core.table import load_table

    from .config import _DEFAULTS
    if table is not None:
        load_table(table)  # fail now, not at scene load
    old, _DEFAULTS["table"] = _DEFAULTS["table"], table
    return old


def check_variant(variant: str | None = None, plugin: str = "art") -> str:
    """Raise ``RuntimeError`` if ``variant`` (default: Mitsuba's current one) cannot
    run the ``plugin`` sampler (one of :data:`SAMPLERS`): a scalar variant, or an
    ``llvm_*`` one with a broken LLVM."""
    import mitsuba as mi
    variant = variant or mi.variant()
    if variant is None:
        raise RuntimeError("no Mitsuba variant is set: call mi.set_variant('llvm_ad_rgb') (or a cuda_* one)")
    if variant.startswith("scalar_"):
        raise RuntimeError(f"the {plugin} sampler is vectorized and supports the llvm_* and cuda_* variants, "
                           f"not {variant!r}")
    if variant.startswith("llvm_"):
        require_working_llvm()
    return variant


def register(variant: str | None = None) -> None:
    """Register the ``art`` sampler for the current Mitsuba variant (idempotent)."""
    import drjit as dr
    import mitsuba as mi
    variant = variant or mi.variant()
    if variant is None:
        return

    def classes(plugin):
        check_variant(variant, plugin)
        if variant not in _classes:
            from .sampler import make_classes
            _classes[variant] = make_classes(mi, dr)
        return _classes[variant]

    def art(mode, screen=None):
        suffix = [{"morton": "screen"}.get(screen, screen)] if screen else []
        name = "_".join(["art"] + ([mode] if mode else []) + suffix)
        return lambda props: classes(name)["art"](props, mode=mode, screen_space=screen)

    constructors = {"art": art(None), "art_tiled": art("tiled"), "art_multiclass": art("multiclass"),
                    "art_screen": art(None, "morton"), "art_tiled_screen": art("tiled", "morton"),
                    "art_multiclass_screen": art("multiclass", "morton"), "art_keys": art(None, "keys"),
                    "ld_grouped": lambda props: classes("ld_grouped")["ld_grouped"](props),
                    "ld_grouped_xor": lambda props: classes("ld_grouped_xor")["ld_grouped"](props, scramble="xor"),
                    "zsobol": lambda props: classes("zsobol")["zsobol"](props),
                    "sobol_keys": lambda props: classes("sobol_keys")["sobol_keys"](props)}
    for name in SAMPLERS:
        mi.register_sampler(name, constructors[name])


def _on_variant_change(old, new):
    if new is not None:
        register(new)


def _install():
    import mitsuba as mi
    mi.detail.add_variant_callback(_on_variant_change)
    if mi.variant() is not None:
        register()


_install()


def light_dimension(sensor) -> int:
    """Index of the first dimension after the camera's own for ``sensor`` (Mitsuba 3 order):
    film position (2D), then aperture (2D, thin lens), time (1D, motion blur),
    wavelength (1D, spectral variants)."""
    import mitsuba as mi
    return (1 + int(sensor.needs_aperture_sample()) + int(sensor.shutter_open_time() > 0)
            + int(bool(mi.is_spectral)))


def film_size(sensor) -> tuple[int, int]:
    """The film size whose pixels a wavefront numbers row-major: the crop size, plus the
    reconstruction filter's border on each side when the film samples it (as Mitsuba's
    integrators do)."""
    film = sensor.film()
    w, h = (int(v) for v in film.crop_size())
    if film.sample_border():
        b = int(film.rfilter().border_size())
        w, h = w + 2 * b, h + 2 * b
    return w, h


def emitter_count(scene) -> int:
    """The number of emitters Mitsuba's integrators pick from uniformly with the light
    sample's x (``Scene::sample_emitter``): the scene's emitter count, or 1 where their
    sampling weights differ (the pick is then not periodic in x) or there is one."""
    n = len(scene.emitters())
    if n < 2:
        return 1
    pdf = [float(scene.pdf_emitter(i)[0]) for i in range(n)]
    return n if max(pdf) - min(pdf) <= 1e-6 * max(pdf) else 1


def check_scene(scene, sensor: int = 0):
    """Fit a scene's ``art`` sampler to its integrator and sensor, and check it.

    Sets the film size of a ``zsobol`` sampler and of an ``art`` sampler with
    ``screen_space``; resolves the automatic values (``light_samples=0``: the ``direct``
    integrator's ``emitter_samples``; an unset ``light_dimension``: the
    dimensions this sensor draws first; ``emitter_count=0``: :func:`emitter_count`).
    In the ``tiled`` and ``multiclass`` modes the light group must be exactly the ``emitter_samples`` of a
    ``direct`` integrator: its k samples are averaged, so spreading them over
    one window is unbiased, whereas under ``path`` a group of k > 1 would
    correlate dimensions of one path.  Raises ``ValueError`` naming the
    parameter to change; returns the sampler (or None if it is not ``art``).
    """
    import re
    sensors = scene.sensors()
    if not sensors:
        raise ValueError("check_scene: the scene has no sensor: add a <sensor> (with the sampler) to render it")
    if isinstance(sensor, bool) or not isinstance(sensor, numbers.Integral) or not 0 <= sensor < len(sensors):
        raise ValueError(f"check_scene: 'sensor' must be an index in [0, {len(sensors) - 1}] (the scene has "
                         f"{len(sensors)} sensor(s)), got {sensor!r}")
    camera = sensors[int(sensor)]
    s = camera.sampler()
    cfg = getattr(s, "cfg", None)
    if not isinstance(cfg, GroupConfig):
        return None
    if isinstance(cfg, ZSobolConfig) or (isinstance(cfg, SamplerConfig) and cfg.screen_space != "none"):
        _check_films(cfg, sensors, s, int(sensor))
    if isinstance(cfg, SamplerConfig) and cfg.emitter_count == 0:
        cfg.emitter_count = emitter_count(scene)
    integ = scene.integrator()
    m = re.search(r"emitter_samples = (\d+)", str(integ))
    if not cfg.grouped:  # progressive: the light group (auto: direct's emitter samples, else 1) is paired
        if cfg.light_samples == 0:
            cfg.set_light_samples(int(m.group(1)) if integ.class_name() == "DirectIntegrator" and m else 1)
        if cfg.light_dimension_auto:
            cfg.light_dimension = light_dimension(camera)
        return s
    if cfg.light_samples == 0:
        if integ.class_name() != "DirectIntegrator" or not m:
            raise ValueError(f"{cfg.plugin} sampler: 'light_samples' is auto, which needs a 'direct' "
                             f"integrator, not {integ.class_name()}: set light_samples")
        cfg.set_light_samples(int(m.group(1)))
    if cfg.light_dimension_auto:
        cfg.light_dimension = light_dimension(camera)
    k = cfg.light_samples
    if integ.class_name() != "DirectIntegrator":
        if k > 1:
            raise ValueError(f"{cfg.plugin} sampler: mode '{cfg.mode}' with light_samples={k} supplies the emitter "
                             f"samples of the 'direct' integrator, not of {integ.class_name()}: use mode "
                             f"'progressive' (or light_samples=1)")
        return s
    if m and int(m.group(1)) != k:
        raise ValueError(f"{cfg.plugin} sampler: 'light_samples' ({k}) must equal the direct integrator's "
                         f"emitter_samples ({m.group(1)})")
    expect = light_dimension(camera)
    if cfg.light_dimension != expect:
        raise ValueError(f"{cfg.plugin} sampler: 'light_dimension' is {cfg.light_dimension}, but this sensor draws "
                         f"{expect} dimension(s) before the emitter samples: set light_dimension={expect}")
    return s


def _check_films(cfg, sensors, sampler, selected):
    """The film sizes of every sensor that shares ``sampler`` registered with it (the
    ``selected`` one set); an explicit ``film_width`` x ``film_height`` must be the selected
    sensor's film."""
    for i, camera in enumerate(sensors):
        if i == selected or camera.sampler() is sampler:
            cfg.add_film(*film_size(camera), sensor=i)
    w, h = film_size(sensors[selected])
    if cfg.film_explicit is not None and cfg.film_explicit != (w, h):
        raise ValueError(f"{cfg.plugin} sampler: film_width x film_height is {cfg.film_explicit[0]} x "
                         f"{cfg.film_explicit[1]}, but sensor {selected}'s film is {w} x {h} pixels (with its "
                         f"border): remove both parameters (check_scene fills them) or set them to {w} and {h}")
    cfg.set_film(w, h)


def integrator_samples_per_pass(path: str | os.PathLike, **params) -> int | None:
    """The ``samples_per_pass`` of the scene file's integrator (``$name`` resolved from
    ``params`` and the file's ``<default>`` elements), or None when it has none.

    Mitsuba gives a sampler its pass size through the non-virtual
    ``set_samples_per_wavefront``, which a Python sampler can neither override nor
    read, and integrators do not report the option: only the scene file tells.
    """
    import xml.etree.ElementTree as ET
    root = ET.parse(str(path)).getroot()
    defaults = {d.get("name"): d.get("value") for d in root.iter("default")}
    defaults.update({k: str(v) for k, v in params.items()})
    for integ in root.iter("integrator"):
        for e in integ:
            if e.get("name") == "samples_per_pass":
                v = e.get("value", "")
                return int(defaults.get(v[1:]) or v if v.startswith("$") else v)
    return None


def load_file(path: str | os.PathLike, **params):
    """``mi.load_file`` followed by :func:`check_scene` (resolving automatic values), and
    the sampler's pass size fitted to the integrator's ``samples_per_pass`` if the
    file sets one (an explicit, different sampler value raises ``ValueError``)."""
    import mitsuba as mi
    values: dict[str, Any] = {k: str(v) for k, v in params.items()}
    scene = mi.load_file(str(path), **values)
    s = check_scene(scene)
    spp_pass = integrator_samples_per_pass(path, **params)
    cfg = getattr(s, "cfg", None)
    if spp_pass is not None and isinstance(cfg, GroupConfig):
        if cfg.samples_per_pass_auto:
            cfg.samples_per_pass = spp_pass
            cfg.samples_per_pass_auto = False
            cfg.check_sample_count(cfg.sample_count)
        elif cfg.samples_per_pass != spp_pass:
            raise ValueError(f"{cfg.plugin} sampler: 'samples_per_pass' ({cfg.samples_per_pass}) must equal the "
                             f"integrator's samples_per_pass ({spp_pass}) in {path}")
    return scene
