"""Mitsuba 3 plugin package of the ART sampler (import name ``mitsuba_art``).

Importing it makes sure Dr.Jit uses a working libLLVM (see ``art_core._llvm``)
and, when Mitsuba's current variant is an ``llvm_*`` one, refuses with a clear
message instead of letting a broken system LLVM abort the process.
"""

import art_core  # noqa: F401  (configures DRJIT_LIBLLVM_PATH if still possible)
from art_core._llvm import llvm_status, require_working_llvm

__all__ = ["llvm_status", "require_working_llvm", "check_variant"]


def check_variant(variant=None):
    """Raise ``RuntimeError`` if ``variant`` (default: Mitsuba's current one) is an
    ``llvm_*`` variant and Dr.Jit's LLVM is unusable."""
    import mitsuba as mi
    variant = variant or mi.variant()
    if variant and variant.startswith("llvm_"):
        require_working_llvm()
    return variant
