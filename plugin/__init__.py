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

import art_core  # noqa: F401  (configures DRJIT_LIBLLVM_PATH if still possible)
from art_core._llvm import llvm_status, require_working_llvm

from .sampler import MODES, SamplerConfig

__all__ = ["register", "check_variant", "llvm_status", "require_working_llvm", "MODES", "SamplerConfig"]

_classes = {}


def check_variant(variant=None):
    """Raise ``RuntimeError`` if ``variant`` (default: Mitsuba's current one) cannot
    run the ``art`` sampler: a scalar variant, or an ``llvm_*`` one with a broken LLVM."""
    import mitsuba as mi
    variant = variant or mi.variant()
    if variant is None:
        raise RuntimeError("no Mitsuba variant is set: call mi.set_variant('llvm_ad_rgb') (or a cuda_* one)")
    if variant.startswith("scalar_"):
        raise RuntimeError(f"the art sampler is vectorized and supports the llvm_* and cuda_* variants, "
                           f"not {variant!r}")
    if variant.startswith("llvm_"):
        require_working_llvm()
    return variant


def register(variant=None):
    """Register the ``art`` sampler for the current Mitsuba variant (idempotent)."""
    import drjit as dr
    import mitsuba as mi
    variant = variant or mi.variant()
    if variant is None:
        return

    def construct(props):
        check_variant(variant)
        if variant not in _classes:
            from .sampler import make_class
            _classes[variant] = make_class(mi, dr)
        return _classes[variant](props)

    mi.register_sampler("art", construct)


def _on_variant_change(old, new):
    if new is not None:
        register(new)


def _install():
    import mitsuba as mi
    mi.detail.add_variant_callback(_on_variant_change)
    if mi.variant() is not None:
        register()


_install()
