"""Screen-space key textures: per-pixel digital shifts optimized across pixels.

Every pixel keeps a set of the sampler's own construction; only its digital shift is
chosen across pixels, so that neighbouring pixels' integration errors anticorrelate and
the error of an image is blue noise (Heitz, Belcour, Ostromoukhov, Coeurjolly, Iehl 2019,
"A Low-Discrepancy Sampler that Distributes Monte Carlo Errors as a Blue Noise in Screen
Space"; Belcour & Heitz 2021: one key set per sample count).

**The construction.**  Per dimension ``d`` and render seed, the image shares one tile
(or Sobol scramble) and symmetry -- the set's shape -- and one uniform 32-digit shift
``delta_d`` per axis; pixel ``p`` XORs its set with ``texel(p + o_d) << (32 - KEY_DIGITS)``
and ``delta_d``, ``o_d`` a uniform toroidal offset into the 128 x 128 texture, and its
digits from ``KEY_DIGITS`` down are drawn apart per pixel (a nested scramble).

**Uniform.**  ``delta_d`` is uniform and independent of everything else, so every
sample is uniform whatever the texture holds; the ``delta_d`` of different dimensions
are independent, so a sample's dimensions are jointly uniform.  A pixel's set is
marginally the sampler's set under a uniform digital shift of every digit: its texel is
uniform over the texture, a permutation of all ``4^KEY_DIGITS`` values.

**The texture** (:func:`build_keys`) minimizes ``sum_{p != q} W(p - q) <e_p, e_q>``
over the assignment of the ``2^14`` shifts to texels, ``e_p`` the errors of the
pixel's set on training integrands (heavisides, Gaussians and soft-shadow-like
visibility of discs and bars) under random shapes and ``delta``, and ``W`` the Gaussian
of sigma sqrt 2 -- the Gaussian of sigma 1 convolved with itself, so that the energy is
the expected ``pmse1`` (the mean square of the error image after a Gaussian of sigma 1).
Greedy swaps of texel pairs keep the permutation.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from .table import TABLE_DIR, TableError, read_npz, write_npz

__all__ = ["SIDE", "KEY_DIGITS", "KEY_COUNTS", "SHIPPED_KEYS", "KeyTexture", "build_keys", "load_keys",
           "key_sets_np", "training_integrands", "energy", "KEYS_DIR"]

#: Texels per side of a key texture (its offset wraps around).
SIDE = 128
#: Leading binary digits per axis a texel sets (``2 * KEY_DIGITS`` bits: one texel each).
KEY_DIGITS = 7
#: The sample counts with a key texture.
KEY_COUNTS = (1, 2, 4, 8, 16, 32, 64)
KEYS_DIR = TABLE_DIR / "keys"
KEYS_FORMAT = "art-keys-1"
#: The recorded build of every shipped texture: base set -> (seed, shape trials,
#: integrands per trial, greedy rounds); the base ``"art"`` is the default table's.
SHIPPED_KEYS = {"art": dict(seed=20261224, trials=8, integrands=16, rounds=1500),
                "sobol": dict(seed=20261225, trials=8, integrands=16, rounds=1500)}
_M32 = np.uint64(0xFFFFFFFF)


@dataclasses.dataclass(eq=False)
class KeyTexture:
    """One count's texture: ``texture[y, x]`` the shift ``kx | ky << KEY_DIGITS``."""

    base: str
    count: int
    texture: np.ndarray
    provenance: dict

    def _meta(self) -> dict:
        return {"format": KEYS_FORMAT, "base": self.base, "count": self.count, "side": SIDE,
                "key_digits": KEY_DIGITS, "provenance": self.provenance}

    def checksum(self) -> str:
        """SHA-256 over the texture and the metadata."""
        h = hashlib.sha256(np.ascontiguousarray(self.texture, dtype="<u2").tobytes())
        h.update(json.dumps(self._meta(), sort_keys=True).encode())
        return h.hexdigest()

    def problems(self) -> list[str]:
        """What makes the texture unusable: the wrong shape, or not a permutation."""
        t = np.asarray(self.texture)
        if t.shape != (SIDE, SIDE):
            return [f"texture shape {t.shape}, expected {(SIDE, SIDE)}"]
        if not np.array_equal(np.sort(t.ravel().astype(np.int64)), np.arange(SIDE * SIDE)):
            return ["texture is not a permutation of 0 .. 2^14 - 1 (its shifts would not be uniform)"]
        return []

    def save(self, path) -> Path:
        """Write a byte-reproducible ``.npz`` file."""
        meta = dict(self._meta(), checksum=self.checksum())
        return write_npz(path, {"texture": self.texture.astype(np.uint16), "meta": np.array(json.dumps(meta, sort_keys=True))})


def keys_path(base: str, count: int) -> Path:
    """The shipped file of ``base``'s texture for ``count`` samples."""
    return KEYS_DIR / f"{base}_n{count}.npz"


_LOADED: dict = {}


def load_keys(base: str, count: int, path=None) -> KeyTexture:
    """The shipped key texture of ``base`` (``'art'`` or ``'sobol'``) for ``count`` samples
    (one of :data:`KEY_COUNTS`), checked against its checksum and as a permutation.

    >>> load_keys("art", 4).texture.shape
    (128, 128)
    """
    if base not in SHIPPED_KEYS:
        raise ValueError(f"key textures: unknown base {base!r}; accepted values: {', '.join(SHIPPED_KEYS)}")
    if count not in KEY_COUNTS:
        raise ValueError(f"key textures: no texture for sample_count={count}; accepted values: "
                         f"{', '.join(map(str, KEY_COUNTS))}")
    path = Path(path) if path is not None else keys_path(base, count)
    if path in _LOADED:
        return _LOADED[path]
    entries = read_npz(path, "key texture file")
    try:
        meta = json.loads(str(entries["meta"].ravel()[0]))
        kt = KeyTexture(meta["base"], int(meta["count"]), entries["texture"].astype(np.uint16), meta["provenance"])
    except (KeyError, TypeError, ValueError) as e:
        raise TableError(f"key texture file {path}: unreadable metadata ({e})") from None
    if meta.get("format") != KEYS_FORMAT or (kt.base, kt.count) != (base, count):
        raise TableError(f"key texture file {path} holds {meta.get('format')!r} {kt.base!r} n={kt.count}, expected "
                         f"{KEYS_FORMAT!r} {base!r} n={count}")
    if kt.checksum() != meta.get("checksum"):
        raise TableError(f"key texture file {path}: checksum mismatch (stored {meta.get('checksum')}, content "
                         f"{kt.checksum()}): the file is corrupt or was edited")
    if kt.problems():
        raise TableError(f"key texture file {path}: " + "; ".join(kt.problems()))
    _LOADED[path] = kt
    return kt


# ---------------------------------------------------------------------------------
# the sets of a texture's pixels (NumPy)
# ---------------------------------------------------------------------------------

def _owen_below(V, first: int, seeds) -> np.ndarray:
    from .scramble import owen_digits_np
    return owen_digits_np(V, first, 32, seeds[:, None]).astype(np.uint64)


def key_sets_np(base: str, count: int, shifts, shape, rng) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` points (``(P, count)`` x and y in [0, 1)) of pixels with texel values
    ``shifts`` (``P`` ints) under one image-wide ``shape``: ``(tile, symmetry, dx, dy)`` of
    the default table (base ``'art'``, its net prefix) or ``(seed_x, seed_y, dx, dy)`` of
    an Owen-scrambled Sobol net (``'sobol'``); digits from ``KEY_DIGITS`` down drawn per
    pixel from ``rng``."""
    shifts = np.asarray(shifts, dtype=np.int64)
    P = len(shifts)
    a, b, dx, dy = shape
    if base == "art":
        from .samples import Plan
        from .sequence import prefix_np
        from .table import load_table
        table = load_table(None)
        plan = Plan.make(table, count)
        pre = prefix_np(table, count, plan.projections)[a, :count].astype(np.uint64)
        X, Y = (pre[:, 1], pre[:, 0]) if b & 4 else (pre[:, 0], pre[:, 1])
        X, Y = X ^ (_M32 if b & 1 else np.uint64(0)), Y ^ (_M32 if b & 2 else np.uint64(0))
    else:
        from .scramble import owen_np
        from .sequence import sobol_np
        i = np.arange(count, dtype=np.uint64)
        X = owen_np(sobol_np(i, 0).astype(np.uint64), np.uint64(a)).astype(np.uint64)
        Y = owen_np(sobol_np(i, 1).astype(np.uint64), np.uint64(b)).astype(np.uint64)
    top = np.uint64(32 - KEY_DIGITS)
    X = X[None, :] ^ ((shifts & ((1 << KEY_DIGITS) - 1)).astype(np.uint64) << top)[:, None] ^ np.uint64(dx)
    Y = Y[None, :] ^ ((shifts >> KEY_DIGITS).astype(np.uint64) << top)[:, None] ^ np.uint64(dy)
    X = _owen_below(X, KEY_DIGITS, rng.integers(0, 2**32, P, dtype=np.uint64))
    Y = _owen_below(Y, KEY_DIGITS, rng.integers(0, 2**32, P, dtype=np.uint64))
    return (X >> np.uint64(8)) * 2.0**-24, (Y >> np.uint64(8)) * 2.0**-24


def random_shape(base: str, rng) -> tuple:
    """One image-wide shape of :func:`key_sets_np`, uniform."""
    from .table import load_table
    first = int(rng.integers(0, load_table(None).size)) if base == "art" else int(rng.integers(0, 2**32))
    return first, int(rng.integers(0, 8 if base == "art" else 2**32)), int(rng.integers(0, 2**32)), \
        int(rng.integers(0, 2**32))


@dataclasses.dataclass(frozen=True)
class Integrands:
    """Training integrands over [0, 1)^2: ``kind`` 0 a heaviside (the half plane
    ``(x - c) . (cos t, sin t) > 0``), 1 a Gaussian of width ``s`` at ``c``, 2 a disc
    occluder of radius ``s`` (visibility: 0 inside), 3 a bar occluder of half width ``s``
    through ``c`` at angle ``t``; ``reference`` their integrals (a 1024^2 midpoint grid)."""

    kind: np.ndarray
    c: np.ndarray
    t: np.ndarray
    s: np.ndarray
    reference: np.ndarray

    def __call__(self, x, y) -> np.ndarray:
        """The integrands at points ``x, y`` (any shape ``S``): ``S + (F,)``."""
        x, y = np.asarray(x)[..., None], np.asarray(y)[..., None]
        u, v = x - self.c[:, 0], y - self.c[:, 1]
        along = u * np.cos(self.t) + v * np.sin(self.t)
        r2 = u * u + v * v
        return np.select([self.kind == 0, self.kind == 1, self.kind == 2],
                         [(along > 0).astype(float), np.exp(-r2 / (2 * self.s**2)), (r2 > self.s**2).astype(float)],
                         (np.abs(along) > self.s).astype(float))

    def errors(self, x, y) -> np.ndarray:
        """The error of each pixel's estimate: ``x, y`` ``(P, n)`` -> ``(P, F)``."""
        return self(x, y).mean(axis=1) - self.reference


def training_integrands(count: int, rng) -> Integrands:
    """``count`` random integrands, the four kinds in turn."""
    kind = np.arange(count) % 4
    c = rng.uniform(0.15, 0.85, (count, 2))
    t = rng.uniform(0, 2 * np.pi, count)
    s = np.where(kind == 1, rng.uniform(0.08, 0.3, count), np.where(kind == 2, rng.uniform(0.1, 0.35, count),
                                                                      rng.uniform(0.03, 0.15, count)))
    f = Integrands(kind, c, t, s, np.zeros(count))
    g = (np.arange(1024) + 0.5) / 1024
    ref = np.mean([f(g, np.full(1024, yy)).mean(axis=0) for yy in g], axis=0)
    return dataclasses.replace(f, reference=ref)


# ---------------------------------------------------------------------------------
# the optimization
# ---------------------------------------------------------------------------------

def _weights(sigma: float = np.sqrt(2.0)) -> np.ndarray:
    """The toroidal Gaussian ``W`` of the energy (zero at the origin), as its FFT."""
    d = np.minimum(np.arange(SIDE), SIDE - np.arange(SIDE))
    g = np.exp(-d**2 / (2 * sigma**2))
    W = np.outer(g, g)
    W /= W.sum()
    W[0, 0] = 0.0
    return np.fft.rfft2(W)


def _field(img, Wf) -> np.ndarray:
    """``sum_q W(p - q) img[q]`` per texel (toroidal), ``img`` ``(SIDE, SIDE, F)``."""
    return np.fft.irfft2(np.fft.rfft2(img, axes=(0, 1)) * Wf[..., None], s=(SIDE, SIDE), axes=(0, 1))


def energy(texture, features) -> float:
    """``sum_{p != q} W(p - q) <e_p, e_q>`` of a texture (``features[v]``: the errors of shift v)."""
    img = features[np.asarray(texture, dtype=np.int64)]
    return float(np.sum(img * _field(img, _weights())))


def conditional_errors(base: str, count: int, trials: int, integrands: int, rng, progress: bool = False):
    """The errors of every shift under ``trials`` random shapes, ``integrands`` each:
    ``(2^14, trials * integrands)``, each column scaled to unit RMS."""
    from tqdm import tqdm
    shifts = np.arange(SIDE * SIDE)
    cols = []
    for _ in tqdm(range(trials), desc=f"{base} n={count}: errors", disable=not progress, leave=False):
        f = training_integrands(integrands, rng)
        x, y = key_sets_np(base, count, shifts, random_shape(base, rng), rng)
        cols.append(np.concatenate([f.errors(x[lo:lo + 2048], y[lo:lo + 2048])
                                    for lo in range(0, len(shifts), 2048)]))
    E = np.concatenate(cols, axis=1)
    return E / np.maximum(np.sqrt(np.mean(E**2, axis=0)), 1e-12)


def optimize(features, rounds: int, rng, pairs: int = 512, progress: bool = False, desc: str = "swaps"):
    """A texture (``(SIDE, SIDE)`` permutation of the shifts) of low :func:`energy`:
    from a random permutation, ``rounds`` rounds of ``pairs`` disjoint random texel pairs,
    each swapped where that lowers the energy (its change computed from the field)."""
    from tqdm import tqdm
    P, F = features.shape
    Wf = _weights()
    flat = rng.permutation(P)
    for _ in tqdm(range(rounds), desc=desc, disable=not progress, leave=False):
        field = _field(features[flat].reshape(SIDE, SIDE, F), Wf).reshape(P, F)
        pick = rng.permutation(P)[:2 * pairs]
        a, b = pick[:pairs], pick[pairs:]
        ea, eb = features[flat[a]], features[flat[b]]
        gain = np.sum((eb - ea) * field[a], axis=1) + np.sum((ea - eb) * field[b], axis=1)
        ok = gain < 0
        flat[a[ok]], flat[b[ok]] = flat[b[ok]], flat[a[ok]]
    return flat.reshape(SIDE, SIDE).astype(np.uint16)


def build_keys(base: str, count: int, seed: int | None = None, trials: int | None = None,
               integrands: int | None = None, rounds: int | None = None, progress: bool = False) -> KeyTexture:
    """The key texture of ``base`` for ``count`` samples from its recorded build
    (:data:`SHIPPED_KEYS`; any argument given overrides it): same arguments, same
    texture and checksum."""
    if base not in SHIPPED_KEYS:
        raise ValueError(f"build_keys: unknown base {base!r}; accepted values: {', '.join(SHIPPED_KEYS)}")
    if count not in KEY_COUNTS:
        raise ValueError(f"build_keys: 'count' must be one of {', '.join(map(str, KEY_COUNTS))}, got {count!r}")
    spec = dict(SHIPPED_KEYS[base])
    for k, v in (("seed", seed), ("trials", trials), ("integrands", integrands), ("rounds", rounds)):
        if v is not None:
            if int(v) < (0 if k == "seed" else 1):
                raise ValueError(f"build_keys: {k!r} must be >= {0 if k == 'seed' else 1}, got {v}")
            spec[k] = int(v)
    rng = np.random.default_rng([spec["seed"], count])
    features = conditional_errors(base, count, spec["trials"], spec["integrands"], rng, progress)
    texture = optimize(features, spec["rounds"], rng, progress=progress, desc=f"{base} n={count}: swaps")
    if base == "art":
        from .table import load_table
        spec["table"] = load_table(None).name
        spec["table_checksum"] = load_table(None).checksum()
    return KeyTexture(base, count, texture, spec)
