"""Argument checks the scripts share: every bad value is refused before any work starts,
with one line that names the option and what it accepts (``argparse``'s ``error``)."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def writable_folder(folder, option: str) -> str | None:
    """Why ``folder`` cannot be made (or written) as an output folder, or None.  Nothing is
    left behind: the nearest existing ancestor takes a probe folder, removed at once."""
    p = Path(folder).absolute()
    while not p.exists():
        p = p.parent
    if not p.is_dir():
        return f"{option} {str(folder)!r} cannot be made: {str(p)!r} is a file"
    if not os.access(p, os.W_OK | os.X_OK):
        return f"{option} {str(folder)!r} is not writable ({str(p)!r} is read-only)"
    try:
        tempfile.TemporaryDirectory(dir=p).cleanup()
    except OSError as e:
        return f"{option} {str(folder)!r} cannot be made in {str(p)!r}: {e.strerror}"
    return None


def writable_file(path, option: str) -> str | None:
    """Why ``path`` cannot be written as an output file, or None."""
    p = Path(path)
    if p.is_dir():
        return f"{option} {str(path)!r} is a folder, not a file name"
    return writable_folder(p.parent, f"{option}'s folder")


def check(ap, *problems) -> None:
    """``ap.error`` with the first of ``problems`` that is not None."""
    for p in problems:
        if p:
            ap.error(p)


def at_least(value, lo, option: str) -> str | None:
    return None if value >= lo else f"{option} must be >= {lo}, got {value}"


def in_range(value, lo, hi, option: str, why: str = "") -> str | None:
    note = f" ({why})" if why else ""
    return None if lo <= value <= hi else f"{option} must be in [{lo}, {hi}]{note}, got {value}"
