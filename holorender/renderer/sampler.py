"""The fast path's sample generator: one correlated multi-jittered pattern per pixel, which
the passes of a render share out.

A render of ``spp`` samples per pixel draws, in every pixel, from one pattern of
``pattern`` samples (``spp`` rounded up to a power of two): sample ``i`` of the pattern, in
dimension ``d``, is Kensler's correlated multi-jittered sample ("Correlated Multi-Jittered
Sampling", Pixar 2013) -- a jittered 2D grid whose every row and column holds one sample,
permuted anew for each dimension. Pass ``k`` takes the pattern's samples ``first ..
first + count - 1``, so the stratification of the whole pattern holds across passes:
measured, four passes of 16 samples from one 64-sample pattern carry 10 % less error than
four independent 16-sample patterns, as one pass of 64 does.

Mitsuba's own ``multijitter`` sampler is the same construction, but it keys its
permutations to a sample's place in the wavefront; here they are keyed to the pixel, so a
pass may trace any subset of the pixels (adaptive sampling) and give each the samples it
would have had in a full pass. The jitter comes from a hash of the pixel, the sample and
the dimension, never from a random stream, so the same pixel, sample and seed give the
same value whatever else is traced with it.

The ``sampler`` setting's ``sobol`` draws Owen-scrambled Sobol' points instead
(:class:`SobolSampler`, after Burley 2020), in 4D groups: each pair of draws takes the four
first Sobol' dimensions of one point, so the pixel is stratified together with the path's
first draw, where each pattern here stratifies one draw alone. Measured (320x240, relMSE
against a 1024- or 512-spp render, mean of 3-8 seeds, against ``multijitter``): on
bench_cycles' scene of 100k spheres 2 % more error at 16 spp, the same at 64 (1M spheres:
3.5 % and 1.5 % more); on palm.toml 3.5 % less at 16 spp, 14 % less at 64. Each sample is
some 2-5 % slower (the sampler alone costs 1.3-1.9x the multi-jitter's; whole renders on
two shared cores could not resolve it), so error x time is 0.94-0.97 of the multi-jitter's
on the benchmark scene and 1.0-1.1 on the palm: an option, not the default.
Sobol' in 2D groups (Burley's padding) gained nothing (2-8 % more error at 16 spp, the same
at 64): on edges and disks, a 2D net of 16 or 64 Owen-scrambled Sobol' points has 10-20 %
more variance than a correlated multi-jittered pattern.

    sampler = PatternSampler(pixel_ids, sample_indices, pattern=64, seed=0)
    u = sampler.next_1d()          # Float in [0, 1)
    p = sampler.next_2d()          # Point2f in [0, 1)^2

The sampler is a Dr.Jit PyTree (``DRJIT_STRUCT``): passed to an integrator's ``sample()``,
it travels through symbolic loops as loop state, its dimension counter included.
"""

from __future__ import annotations

import drjit as dr
import mitsuba as mi


def hash32(x):
    """A 32-bit integer hash (Wellons' lowbias32), elementwise on UInt32."""
    x = mi.UInt32(x)
    x = x ^ (x >> 16)
    x = x * 0x7FEB352D
    x = x ^ (x >> 15)
    x = x * 0x846CA68B
    return x ^ (x >> 16)


def permute(index, mask, seed):
    """Kensler's hashed permutation of ``[0, mask + 1)`` (a power of two), elementwise."""
    t = index ^ seed
    t = t * 0xE170893D
    t = t ^ (seed >> 16)
    t = t ^ ((t & mask) >> 4)
    t = t ^ (seed >> 8)
    t = t * 0x0929EB3F
    t = t ^ (seed >> 23)
    t = t ^ ((t & mask) >> 1)
    t = t * (1 | (seed >> 27))
    t = t * 0x6935FA69
    t = t ^ ((t & mask) >> 11)
    t = t * 0x74DCB303
    t = t ^ ((t & mask) >> 2)
    t = t * 0x9E501CC3
    t = t ^ ((t & mask) >> 2)
    t = t * 0xC860A3DF
    t = t & mask
    t = t ^ (t >> 5)
    return (t + seed) & mask


def unit_float(bits):
    """UInt32 random bits as a Float in [0, 1) (24 of them: float32's precision)."""
    return mi.Float(bits >> 8) * (1.0 / (1 << 24))


class PatternSampler:
    """Samples of one correlated multi-jittered pattern per pixel (see the module docstring).

    ``key``: the pixels' ids, ``index``: the samples' places in the pattern, ``pattern``: its
    size (a power of two), ``seed``: the render's seed. ``next_1d`` / ``next_2d`` give the
    next dimension's values, as a Mitsuba sampler does.
    """

    DRJIT_STRUCT = {"key": mi.UInt32, "index": mi.UInt32, "dim": mi.UInt32,
                    "shift_x": mi.UInt32, "shift_y": mi.UInt32}

    def __init__(self, key=0, index=0, pattern: int = 1, seed: int = 0):
        self.key = hash32(mi.UInt32(key) ^ hash32(dr.opaque(mi.UInt32, seed)))
        self.index = mi.UInt32(index)
        self.dim = mi.UInt32(0)
        # the 2D grid: 2^shift_x columns by 2^shift_y rows (columns >= rows)
        bits = max(0, int(pattern).bit_length() - 1)
        self.shift_y = dr.opaque(mi.UInt32, bits // 2)
        self.shift_x = dr.opaque(mi.UInt32, bits - bits // 2)

    def _dimension_seed(self):
        seed = hash32(self.key + self.dim * 0x9E3779B9)
        self.dim = self.dim + 1
        return seed

    def _jitter(self, seed, salt: int):
        return unit_float(hash32(seed ^ hash32(self.index * 0x68E31DA4 + salt)))

    def next_1d(self, active=True):
        seed = self._dimension_seed()
        shift = self.shift_x + self.shift_y
        stratum = permute(self.index, (mi.UInt32(1) << shift) - 1, seed * 0x45FBE943)
        return (mi.Float(stratum) + self._jitter(seed, 1)) * dr.rcp(mi.Float(mi.UInt32(1) << shift))

    def next_2d(self, active=True):
        seed = self._dimension_seed()
        columns, rows = mi.UInt32(1) << self.shift_x, mi.UInt32(1) << self.shift_y
        cell = permute(self.index, (columns * rows) - 1, seed * 0x51633E2D)
        y = cell >> self.shift_x
        x = cell & (columns - 1)
        # within its cell, the sample's row and column are permuted too: every row and every
        # column of the fine grid holds one sample (the "correlated" multi-jitter)
        sx = permute(x, columns - 1, seed * 0x68BC21EB)
        sy = permute(y, rows - 1, seed * 0x02E5BE93)
        fx, fy = dr.rcp(mi.Float(columns)), dr.rcp(mi.Float(rows))
        return mi.Point2f((mi.Float(x) + (mi.Float(sy) + self._jitter(seed, 2)) * fy) * fx,
                          (mi.Float(y) + (mi.Float(sx) + self._jitter(seed, 3)) * fx) * fy)


# ----------------------------------------------------------------------------------------
# Owen-scrambled Sobol'
# ----------------------------------------------------------------------------------------

def _reversed_directions(degree: int, coefficients: int, initial: list[int]) -> list[int]:
    """The 32 direction numbers of a Sobol' dimension (Joe and Kuo's construction: its
    primitive polynomial's ``degree`` and inner ``coefficients``, the first m_k), each
    bit-reversed."""
    v = [m << (31 - k) for k, m in enumerate(initial)]
    for k in range(degree, 32):
        x = v[k - degree] ^ (v[k - degree] >> degree)
        for j in range(1, degree):
            if (coefficients >> (degree - 1 - j)) & 1:
                x ^= v[k - j]
        v.append(x)
    return [int(f"{x:032b}"[::-1], 2) for x in v]


# Sobol' dimensions 2 and 3 (Joe and Kuo's d = 3, 4); 0 (van der Corput) and 1 have the
# closed forms of SobolSampler._point and sobol_1_reversed
SOBOL_2_REVERSED = _reversed_directions(2, 1, [1, 3])
SOBOL_3_REVERSED = _reversed_directions(3, 1, [1, 3, 1])


def sobol_reversed(index, directions):
    """A Sobol' dimension of UInt32 ``index`` from its (reversed) direction numbers, the
    value's bits reversed."""
    x = mi.UInt32(0)
    for bit, direction in enumerate(directions):
        x = x ^ (((index >> bit) & 1) * direction)
    return x


def sobol_1_reversed(index):
    """Sobol' dimension 1 of UInt32 ``index``, the value's bits reversed. Its generator
    matrix is Pascal's triangle mod 2, so (Lucas) bit ``i`` of the reversed value is the
    parity of the index's bits ``j`` with ``j & i == i``: a sum over supersets, in five
    steps."""
    x = mi.UInt32(index)
    for shift, mask in ((1, 0x55555555), (2, 0x33333333), (4, 0x0F0F0F0F), (8, 0x00FF00FF),
                        (16, 0x0000FFFF)):
        x = x ^ ((x >> shift) & mask)
    return x


def shuffle(index, high_bits, low_bits, seed):
    """A hashed permutation of ``[0, 2^(high_bits + low_bits))``, elementwise: four
    Feistel rounds on the index's low and high bits, each round's function a hash.
    (Kensler's :func:`permute` pairs Sobol' points of two dimensions less randomly:
    measured, 30 % more error than random pairs on ``x * y``; these, as random.)"""
    low_mask, high_mask = (mi.UInt32(1) << low_bits) - 1, (mi.UInt32(1) << high_bits) - 1
    low, high = index & low_mask, (index >> low_bits) & high_mask
    for salt in (0x2545F491, 0x9E3779B9, 0x7F4A7C15, 0x61C88647):
        low = low ^ (hash32(high ^ hash32(seed ^ salt)) & low_mask)
        high = high ^ (hash32(low ^ hash32(seed ^ salt ^ 0x5BD1E995)) & high_mask)
    return (high << low_bits) | low


def laine_karras(x, seed):
    """A hash of UInt32 ``x`` whose every bit depends only on the bits below it and the
    seed (Laine and Karras 2011, Vegdahl's constants): on bit-reversed values, a base-2
    Owen (nested uniform) scramble."""
    x = x ^ (x * 0x3D20ADEA)
    x = x + seed
    x = x * ((seed >> 16) | 1)
    x = x ^ (x * 0x05526C56)
    return x ^ (x * 0x53A22864)


class SobolSampler(PatternSampler):
    """Owen-scrambled Sobol' points per pixel, in 4D groups of dimensions (after Burley
    2020, "Practical Hash-based Owen Scrambling"), with :class:`PatternSampler`'s
    interface: the ``sampler`` setting's ``sobol`` (see the module docstring for what it
    gives).

    The dimensions drawn go in pairs (a 1D or 2D draw each): a pair's two draws take
    Sobol' dimensions 0, 1 and 2, 3 of one point, so the first draw's samples are a (0, m,
    2)-net and both draws' together are stratified in 4D (the pixel with the first draw
    of the path, say). The point is sample ``shuffle(i)`` of the first ``pattern`` Sobol'
    points, each coordinate Owen-scrambled; the shuffle and the scrambles are hashes of the
    pixel, the render's seed and the pair, so the pairs' samples are paired at random, as
    :class:`PatternSampler`'s dimensions are. As there, the stratification is the whole
    pattern's, across passes.
    """

    def _point(self, dimensions: int):
        odd = (self.dim & 1) == 1  # the pair's second draw: Sobol' dimensions 2, 3
        seed = hash32(self.key + (self.dim >> 1) * 0x9E3779B9)
        self.dim = self.dim + 1
        index = shuffle(self.index, self.shift_x, self.shift_y, seed)
        # bit-reversed values, which laine_karras Owen-scrambles; van der Corput's is the
        # index itself
        x = dr.select(odd, sobol_reversed(index, SOBOL_2_REVERSED), index)
        x = laine_karras(x, hash32(seed ^ dr.select(odd, mi.UInt32(0x1B873593),
                                                    mi.UInt32(0x8F1BBCDC))))
        if dimensions == 1:
            return unit_float(dr.brev(x))
        y = dr.select(odd, sobol_reversed(index, SOBOL_3_REVERSED), sobol_1_reversed(index))
        y = laine_karras(y, hash32(seed ^ dr.select(odd, mi.UInt32(0xE6546B64),
                                                    mi.UInt32(0xCA62C1D6))))
        return mi.Point2f(unit_float(dr.brev(x)), unit_float(dr.brev(y)))

    def next_1d(self, active=True):
        return self._point(1)

    def next_2d(self, active=True):
        return self._point(2)


def sampler_type(name: str):
    """The fast path's sampler for the ``sampler`` setting: :class:`SobolSampler` for
    ``sobol``, :class:`PatternSampler` for the others (``independent`` draws a pattern of
    one sample: :attr:`~holorender.renderer.passes.Renderer.pattern`)."""
    return SobolSampler if name == "sobol" else PatternSampler
