"""One argument check for the whole package: integers with a range, named in the message."""

from __future__ import annotations

import numbers

__all__ = ["integer"]


def integer(name: str, value, lo=None, hi=None, *, who: str = "", why: str = "") -> int:
    """``value`` as an ``int`` if it is an integer (not a bool, not a float) in ``[lo, hi]``.

    Raises ``ValueError`` naming the parameter, the accepted range and the value.

    >>> integer("n", 4, 1)
    4
    >>> integer("n", 2.7, 1)
    Traceback (most recent call last):
    ...
    ValueError: 'n' must be an integer, got 2.7
    """
    prefix = f"{who}: " if who else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{prefix}'{name}' must be an integer, got {value!r}")
    value = int(value)
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        rng = (f">= {lo}" if hi is None else f"<= {hi}" if lo is None else f"in [{lo}, {hi}]")
        note = f" ({why})" if why else ""
        raise ValueError(f"{prefix}'{name}' must be {rng}{note}, got {value}")
    return value
