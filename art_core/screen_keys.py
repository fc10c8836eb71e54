"""Screen-space key textures: per-pixel digital shifts optimized across pixels.

Every pixel keeps a set of the sampler's own construction; only its digital shift is
chosen across pixels, so that neighbouring pixels' integration errors anticorrelate and
the error of an image is blue noise (Heitz, Belcour, Ostromoukhov, Coeurjolly, Iehl 2019,
"A Low-Discrepancy Sampler that Distributes Monte Carlo Errors as a Blue Noise in Screen
Space"; Belcour & Heitz 2021: one key set per sample count).

**The construction.**  A count's file holds a *pool* of shapes -- tiles of the default
table (base ``'art'``; its light variant in the dimensions after the film's), or Owen
scrambles of the first two Sobol dimensions (``'sobol'``) -- and ``T`` textures, shape ``j``
taking texture ``j mod T``: per texel of a 128 x 128 torus, the leading ``KEY_DIGITS``
binary digits per axis of a digital shift.  In dimension ``d`` every pixel of a render
takes pool entry ``j_d`` under symmetry ``c_d`` (swap, then mirrors), and pixel ``p`` XORs
that set with ``texel(p + o_d) << (32 - KEY_DIGITS)`` of the entry's texture (its two axes
exchanged where ``c_d`` swaps); ``j_d``, ``c_d`` and the toroidal offset ``o_d`` are hashed
per dimension and render seed.  The pixel's digits
from ``KEY_DIGITS`` down are its own (a nested scramble, or a digital shift), and its
samples take the points in the pixel's own random order.

**Why a pool and a symmetry.**  A digital shift leaves a set's Walsh coefficients'
magnitudes alone, so under one fixed shape some integrands (a checkerboard light) keep
the shape's error whatever the shift; drawing the shape per render averages it as the
sampler's random tile does.  A texture shared by several shapes is optimized for their
average error, so that the pool can be large.  The symmetry is free:
``c(A xor s) = c(A) xor swap_c(s)`` and the training integrands are symmetric, so a
texture built for ``A`` serves ``c(A)``.

**Uniform.**  Each texture is a permutation of all ``4^KEY_DIGITS`` shifts (the swap is a
bijection of them), so under the uniform offset a pixel's shift is uniform in its leading
digits whatever the entry and symmetry, and the per-pixel randomization makes the rest
uniform: every sample is uniform.  The offsets of different dimensions are independent, so
a sample's dimensions are jointly uniform.  Each pixel's set is one of the sampler's own
sets, digit for digit: a tile's net under a symmetry and a uniform digital shift.

**A texture** (:func:`build_keys`) minimizes ``sum_{p != q} W(p - q) <e_p, e_q>``
over the assignment of the ``2^14`` shifts to texels, ``e_p`` the errors of the
pixel's set on training integrands (heavisides, Gaussians and soft-shadow-like
visibility of discs and bars) and ``W`` the Gaussian of sigma sqrt 2 -- the Gaussian of
sigma 1 convolved with itself, so that the energy is the expected ``pmse1`` (the mean
square of the error image after a Gaussian of sigma 1).  Swaps of texel pairs keep the
permutation.  The pool is a uniform sample of the shapes, not a selection: a pixel's
expected square error is then the sampler's own for every integrand, where shapes chosen
for low error on the training integrands lose on others (a set's Walsh coefficients have a
fixed sum of squares, so lowering some raises others).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np

from .table import TABLE_DIR, TableError, read_npz, write_npz

__all__ = ["SIDE", "KEY_DIGITS", "KEY_COUNTS", "SHIPPED_KEYS", "KeyTexture", "build_keys", "load_keys",
           "key_sets_np", "shape_points_np", "training_integrands", "energy", "KEYS_DIR", "OFFSET_SALT", "LOW_DIGITS",
           "texel_shift"]

#: Texels per side of a key texture (its offset wraps around).
SIDE = 128
#: Leading binary digits per axis a texel sets (``2 * KEY_DIGITS`` bits: one texel each).
KEY_DIGITS = 7
#: The sample counts with a key texture.
KEY_COUNTS = (1, 2, 4, 8, 16, 32, 64)
KEYS_DIR = TABLE_DIR / "keys"
#: The samplers' hash input of a dimension's texture offset, pool entry and symmetry, and
#: the digits below the texture's that stay the pixel's own.
OFFSET_SALT = 0x2545F491
LOW_DIGITS = 0xFFFFFFFF >> KEY_DIGITS
KEYS_FORMAT = "art-keys-3"
#: The recorded build of every shipped file: base set -> (seed, shapes in the pool, textures
#: (default: one a shape), feature draws per shape, integrands per draw, swap rounds); the
#: base ``"art"`` is the default table's.
SHIPPED_KEYS = {"art": dict(seed=20261226, pool=64, textures=16, trials=2, integrands=16, rounds=500),
                "sobol": dict(seed=20261227, pool=8, trials=8, integrands=16, rounds=500)}
_M32 = np.uint64(0xFFFFFFFF)


@dataclasses.dataclass(eq=False)
class KeyTexture:
    """One count's pool: ``shapes[j]`` (:func:`key_sets_np`) and its texture
    ``texture[j % len(texture), y, x]``, the shift ``kx | ky << KEY_DIGITS``."""

    base: str
    count: int
    shapes: tuple
    texture: np.ndarray
    provenance: dict

    def _meta(self) -> dict:
        return {"format": KEYS_FORMAT, "base": self.base, "count": self.count, "side": SIDE,
                "key_digits": KEY_DIGITS, "shapes": [[int(v) for v in sh] for sh in self.shapes],
                "provenance": self.provenance}

    def checksum(self) -> str:
        """SHA-256 over the texture and the metadata."""
        h = hashlib.sha256(np.ascontiguousarray(self.texture, dtype="<u2").tobytes())
        h.update(json.dumps(self._meta(), sort_keys=True).encode())
        return h.hexdigest()

    def problems(self) -> list[str]:
        """What makes the pool unusable: the wrong shape, or a texture not a permutation."""
        t = np.asarray(self.texture)
        if t.ndim != 3 or t.shape[1:] != (SIDE, SIDE) or not t.shape[0] or len(self.shapes) % t.shape[0] \
                or not len(self.shapes):
            return [f"texture shape {t.shape}, expected (T, {SIDE}, {SIDE}) with T dividing the "
                    f"{len(self.shapes)} shapes (a whole number of shapes a texture)"]
        bad = [j for j in range(t.shape[0])
               if not np.array_equal(np.sort(t[j].ravel().astype(np.int64)), np.arange(SIDE * SIDE))]
        if bad:
            return [f"texture {bad[0]} is not a permutation of 0 .. 2^14 - 1 (its shifts would not be uniform)"]
        return []

    def save(self, path) -> Path:
        """Write a byte-reproducible ``.npz`` file."""
        meta = dict(self._meta(), checksum=self.checksum())
        return write_npz(path, {"texture": self.texture.astype(np.uint16),
                                "meta": np.array(json.dumps(meta, sort_keys=True))})


def keys_path(base: str, count: int) -> Path:
    """The shipped file of ``base``'s texture for ``count`` samples."""
    return KEYS_DIR / f"{base}_n{count}.npz"


_LOADED: dict = {}


def load_keys(base: str, count: int, path=None) -> KeyTexture:
    """The shipped key texture of ``base`` (``'art'`` or ``'sobol'``) for ``count`` samples
    (one of :data:`KEY_COUNTS`), checked against its checksum and as a permutation.

    >>> load_keys("art", 4).texture.shape
    (16, 128, 128)
    """
    if base not in SHIPPED_KEYS:
        raise ValueError(f"key textures: unknown base {base!r}; accepted values: {', '.join(SHIPPED_KEYS)}")
    if count not in KEY_COUNTS:
        raise ValueError(f"key textures: no texture for sample_count={count}; accepted values: "
                         f"{', '.join(map(str, KEY_COUNTS))}")
    path = Path(path) if path is not None else keys_path(base, count)
    if (path, base, count) in _LOADED:
        return _LOADED[path, base, count]
    entries = read_npz(path, "key texture file")
    try:
        meta = json.loads(str(entries["meta"].ravel()[0]))
        if meta.get("format") != KEYS_FORMAT:
            raise TableError(f"key texture file {path} holds format {meta.get('format')!r}, expected {KEYS_FORMAT!r} "
                             f"(rebuild it: python scripts/build_tables.py --keys)")
        kt = KeyTexture(meta["base"], int(meta["count"]), tuple(tuple(int(v) for v in sh) for sh in meta["shapes"]),
                        entries["texture"].astype(np.uint16), meta["provenance"])
    except TableError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        raise TableError(f"key texture file {path}: unreadable metadata ({e})") from None
    if (kt.base, kt.count) != (base, count):
        raise TableError(f"key texture file {path} holds {meta.get('format')!r} {kt.base!r} n={kt.count}, expected "
                         f"{KEYS_FORMAT!r} {base!r} n={count}")
    if kt.checksum() != meta.get("checksum"):
        raise TableError(f"key texture file {path}: checksum mismatch (stored {meta.get('checksum')}, content "
                         f"{kt.checksum()}): the file is corrupt or was edited")
    if kt.problems():
        raise TableError(f"key texture file {path}: " + "; ".join(kt.problems()))
    _LOADED[path, base, count] = kt
    return kt


# ---------------------------------------------------------------------------------
# the sets of a texture's pixels (NumPy)
# ---------------------------------------------------------------------------------

def _owen_below(V, first: int, seeds) -> np.ndarray:
    from .scramble import owen_digits_np
    return owen_digits_np(V, first, 32, seeds[:, None]).astype(np.uint64)


def texel_shift(v, symmetry=0):
    """The leading ``KEY_DIGITS`` digits ``(kx, ky)`` per axis of texel value(s) ``v``, the axes
    exchanged where ``symmetry`` swaps (so ``c(A xor s) = c(A) xor (kx, ky)``)."""
    kx, ky = v & ((1 << KEY_DIGITS) - 1), v >> KEY_DIGITS
    swap = (np.asarray(symmetry) & 4) != 0
    return np.where(swap, ky, kx), np.where(swap, kx, ky)


def key_sets_np(base: str, count: int, shifts, shape, rng, symmetry: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The ``count`` points (``(P, count)`` x and y in [0, 1)) of pixels with texel values
    ``shifts`` (``P`` ints), ``shape`` (a pool entry: ``(tile,)`` of the default table's light
    variant, its net prefix, for base ``'art'``; the Owen seeds ``(seed_x, seed_y)`` of a Sobol
    net for ``'sobol'``) and ``symmetry``; digits from ``KEY_DIGITS`` down drawn per pixel
    from ``rng``."""
    shifts = np.asarray(shifts, dtype=np.int64)
    P = len(shifts)
    X, Y = shape_points_np(base, count, shape, symmetry)
    top = np.uint64(32 - KEY_DIGITS)
    kx, ky = texel_shift(shifts, symmetry)
    X = X[None, :] ^ (kx.astype(np.uint64) << top)[:, None]
    Y = Y[None, :] ^ (ky.astype(np.uint64) << top)[:, None]
    X = _owen_below(X, KEY_DIGITS, rng.integers(0, 2**32, P, dtype=np.uint64))
    Y = _owen_below(Y, KEY_DIGITS, rng.integers(0, 2**32, P, dtype=np.uint64))
    return (X >> np.uint64(8)) * 2.0**-24, (Y >> np.uint64(8)) * 2.0**-24


def shape_points_np(base: str, count: int, shape, symmetry: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The 32-bit digits (uint64 arrays, ``count`` each) of a shape's points under
    ``symmetry``, unshifted."""
    from .sequence import apply_symmetry_digits_np
    if base == "art":  # (the table the dimensions after the film's read)
        from .flips import light_table
        from .samples import Plan
        from .sequence import prefix_np
        from .table import load_table
        table = light_table(load_table(None))
        pre = prefix_np(table, count, Plan.make(table, count).projections)[int(shape[0]), :count]
        X, Y = pre[:, 0].astype(np.uint32), pre[:, 1].astype(np.uint32)
    else:
        from .scramble import owen_np
        from .sequence import sobol_np
        i = np.arange(count, dtype=np.uint64)
        X = owen_np(sobol_np(i, 0).astype(np.uint64), np.uint64(shape[0])).astype(np.uint32)
        Y = owen_np(sobol_np(i, 1).astype(np.uint64), np.uint64(shape[1])).astype(np.uint32)
    X, Y = apply_symmetry_digits_np(X, Y, symmetry)
    return X.astype(np.uint64) & _M32, Y.astype(np.uint64) & _M32


def random_shape(base: str, rng) -> tuple:
    """A uniformly random shape of :func:`key_sets_np`: a tile, or two Owen seeds."""
    from .table import load_table
    if base == "art":
        return (int(rng.integers(0, load_table(None).size)),)
    return int(rng.integers(0, 2**32)), int(rng.integers(0, 2**32))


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


def conditional_errors(base: str, count: int, shape, trials: int, integrands: int, rng, progress: bool = False):
    """The errors of every shift of ``shape``, ``trials`` draws of ``integrands`` random
    integrands (and of the per-pixel digits): ``(2^14, trials * integrands)``, each
    column scaled to unit RMS."""
    from tqdm import tqdm
    shifts = np.arange(SIDE * SIDE)
    cols = []
    for _ in tqdm(range(trials), desc=f"{base} n={count}: errors", disable=not progress, leave=False):
        f = training_integrands(integrands, rng)
        x, y = key_sets_np(base, count, shifts, shape, rng)
        cols.append(np.concatenate([f.errors(x[lo:lo + 2048], y[lo:lo + 2048])
                                    for lo in range(0, len(shifts), 2048)]))
    E = np.concatenate(cols, axis=1)
    return E / np.maximum(np.sqrt(np.mean(E**2, axis=0)), 1e-12)


def optimize(features, rounds: int, rng, pairs: int = 512, candidates: int = 16, progress: bool = False,
             desc: str = "swaps"):
    """A texture (``(SIDE, SIDE)`` permutation of the shifts) of low :func:`energy`: from a
    random permutation, ``rounds`` rounds in which each of ``pairs`` random texels takes
    the best swap of ``candidates`` random others where it lowers the energy (its change
    computed from the field ``sum_q W(p - q) e_q``; the partners distinct)."""
    from tqdm import tqdm
    P, F = features.shape
    Wf = _weights()
    flat = rng.permutation(P)
    rows = np.arange(pairs)
    for _ in tqdm(range(rounds), desc=desc, disable=not progress, leave=False):
        field = _field(features[flat].reshape(SIDE, SIDE, F), Wf).reshape(P, F)
        pick = rng.permutation(P)
        a, b = pick[:pairs], pick[pairs:pairs * (candidates + 1)].reshape(pairs, candidates)
        ea, eb = features[flat[a]], features[flat[b]]
        gain = (np.einsum("pkf,pf->pk", eb - ea[:, None], field[a])
                + np.einsum("pkf,pkf->pk", ea[:, None] - eb, field[b]))
        k = np.argmin(gain, axis=1)
        partner = b[rows, k]
        ok = gain[rows, k] < 0
        ok[np.setdiff1d(rows, np.unique(partner, return_index=True)[1])] = False
        flat[a[ok]], flat[partner[ok]] = flat[partner[ok]], flat[a[ok]]
    return flat.reshape(SIDE, SIDE).astype(np.uint16)


def build_keys(base: str, count: int, seed: int | None = None, pool: int | None = None, textures: int | None = None,
               trials: int | None = None, integrands: int | None = None, rounds: int | None = None,
               progress: bool = False) -> KeyTexture:
    """The key pool of ``base`` for ``count`` samples from its recorded build
    (:data:`SHIPPED_KEYS`; any argument given overrides it): same arguments, same
    textures and checksum."""
    if base not in SHIPPED_KEYS:
        raise ValueError(f"build_keys: unknown base {base!r}; accepted values: {', '.join(SHIPPED_KEYS)}")
    if count not in KEY_COUNTS:
        raise ValueError(f"build_keys: 'count' must be one of {', '.join(map(str, KEY_COUNTS))}, got {count!r}")
    spec: dict = dict(SHIPPED_KEYS[base])
    for k, v in (("seed", seed), ("pool", pool), ("textures", textures), ("trials", trials),
                 ("integrands", integrands), ("rounds", rounds)):
        if v is not None:
            if int(v) < (0 if k == "seed" else 1):
                raise ValueError(f"build_keys: {k!r} must be >= {0 if k == 'seed' else 1}, got {v}")
            spec[k] = int(v)
    T = spec.get("textures", spec["pool"])
    if spec["pool"] % T:
        raise ValueError(f"build_keys: 'textures' ({T}) must divide 'pool' ({spec['pool']})")
    rng = np.random.default_rng([spec["seed"], count])
    chosen = tuple(random_shape(base, rng) for _ in range(spec["pool"]))  # a uniform sample of the shapes
    maps = []
    for g in range(T):  # texture g serves shapes g, g + T, ...: its energy is their average
        features = np.concatenate([conditional_errors(base, count, shape, spec["trials"], spec["integrands"], rng,
                                                      progress) for shape in chosen[g::T]], axis=1)
        maps.append(optimize(features, spec["rounds"], rng, progress=progress,
                             desc=f"{base} n={count} ({g + 1}/{T}): swaps"))
    if base == "art":
        from .table import load_table
        spec["table"] = load_table(None).name
        spec["table_checksum"] = load_table(None).checksum()
    return KeyTexture(base, count, chosen, np.stack(maps), spec)
