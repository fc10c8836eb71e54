"""Checks shared by several test files: chi-square uniformity, nested scrambles, draws."""
import numpy as np

M32 = 0xFFFFFFFF


def chi2_limit(dof):
    """Five standard deviations above the mean of a chi-square with ``dof`` degrees of freedom."""
    return dof + 5 * np.sqrt(2 * dof)


def chi2(counts):
    """Chi-square of ``counts`` (last axis: the cells) against equal counts, summed over
    the other axes, and its degrees of freedom."""
    counts = np.asarray(counts, dtype=np.float64)
    expect = counts.sum(-1, keepdims=True) / counts.shape[-1]
    return float(((counts - expect) ** 2 / expect).sum()), counts.size - counts.size // counts.shape[-1]


def u32(rng, n):
    return rng.integers(0, 1 << 32, size=n, dtype=np.uint64).astype(np.uint32)


def top(d):
    """Mask of the leading ``d`` of 32 binary digits."""
    return np.uint32((M32 << (32 - d)) & M32)


def check_nested_scramble(scramble, first=0, last=32, n=1 << 13, seed=0):
    """``scramble(bits, seeds)`` (uint32 arrays) is a nested uniform scramble of digits
    ``first .. last-1`` (digit 0 the leading one): the other digits stay; the flip of
    digit d depends on the digits above d alone (not on d or those below), and on
    them really (points with other prefixes get other flips); and over uniform seeds
    every scrambled digit of a fixed point is uniform, the leading ones jointly."""
    rng = np.random.default_rng(seed)
    x, s = u32(rng, n), u32(rng, n)
    out = scramble(x, s)
    keep = ~(top(last) & ~top(first)) & np.uint32(M32)
    assert np.array_equal(out & keep, x & keep), "digits outside the scrambled range changed"
    flip = lambda v, o, d: (((v ^ o) >> np.uint32(31 - d)) & np.uint32(1)).astype(bool)  # noqa: E731
    for d in range(first, last):
        # the same digits above d, any digits from d on: the same flip of digit d
        y = (x & top(d)) | (u32(rng, n) & ~top(d))
        assert np.array_equal(flip(x, out, d), flip(y, scramble(y, s), d)), f"digit {d}: not nested"
        if d > 0:  # any other prefix, the same seed: a flip of its own about half the time
            z = u32(rng, n)
            other = np.mean(flip(x, out, d) != flip(z, scramble(z, s), d))
            assert abs(other - (1 - 2.0**-d) / 2) < 0.1, (d, other)
    # one point, uniform seeds: each scrambled digit a fair coin, the first six uniform together
    for v in (0, 0x9E3779B9, M32):
        xs = np.full(n, v, dtype=np.uint32)
        o = scramble(xs, s)
        bits = np.stack([flip(xs, o, d) for d in range(first, last)])
        assert np.all(np.abs(bits.mean(1) - 0.5) < 5 * 0.5 / np.sqrt(n)), (v, bits.mean(1))
        w = min(6, last - first)
        lead = ((o << np.uint32(first)) >> np.uint32(32 - w)).astype(np.int64) if w else np.zeros(n, np.int64)
        c, dof = chi2(np.bincount(lead, minlength=1 << w))
        assert c < chi2_limit(dof), (v, c)


def nets(v, m):
    """Is every set along axis -2 of points in [0, 1)^2 a (0, m, 2)-net?"""
    for a in range(m + 1):
        cells = np.floor(v[..., 0] * 2 ** a).astype(int) * 2 ** (m - a) + np.floor(v[..., 1] * 2 ** (m - a))
        if not all(len(np.unique(c)) == c.size for c in cells.reshape(-1, cells.shape[-1])):
            return False
    return True


def check_film_errors(mi, plugin):
    """A sampler that numbers its lanes by the film's pixels (``zsobol``, the ``*_screen``
    samplers): both sizes or none, a clear error when unset or when the wavefront is not
    the film's, and mi.render's one-lane re-seed after a render accepted."""
    import pytest
    with pytest.raises(RuntimeError, match="set both 'film_width' and 'film_height'"):
        mi.load_dict({"type": plugin, "film_width": 8})
    s = mi.load_dict({"type": plugin})
    with pytest.raises(RuntimeError, match="the film size is unknown"):
        s.seed(0, 64)
    s = mi.load_dict({"type": plugin, "film_width": 4, "film_height": 4})
    with pytest.raises(RuntimeError, match="is not film_width x film_height"):
        s.seed(0, 60)
    s.seed(0, 1)


def renders(mi, scene, seeds, integrator=None):
    """``(len(seeds), H, W, C)`` float64: one render per seed."""
    return np.array([np.asarray(mi.render(scene, seed=s, integrator=integrator), dtype=np.float64) for s in seeds])


def check_unbiased(mi, make_scene, desc, seeds=range(16), ref_seeds=range(100, 132), integrator=None, limit=1.6):
    """Per pixel, the mean of ``make_scene(desc)``'s renders over ``seeds`` agrees with that
    of the same scene under ``independent``: the mean over pixels of the squared difference
    over its variance stays below ``limit`` (about 1.1 expected for an unbiased sampler with
    these seed counts; a bias as large as one render's noise doubles it), and no two seeds
    give the same image: what "unbiased" and "equals no other seed's" promise."""
    got = renders(mi, make_scene(desc), seeds, integrator)
    ref = renders(mi, make_scene({"type": "independent", "sample_count": desc["sample_count"]}), ref_seeds,
                  integrator)
    var = got.var(0, ddof=1) / len(got) + ref.var(0, ddof=1) / len(ref)
    lit = var > 0
    z2 = ((got.mean(0) - ref.mean(0)) ** 2)[lit] / var[lit]
    assert lit.any() and z2.mean() < limit, (desc, float(z2.mean()))
    flat = got.reshape(len(got), -1)
    assert len({r.tobytes() for r in flat}) == len(flat), "two seeds rendered the same image"
    return float(z2.mean())
