"""The textures' cheaper forms give bit-identical values: padded tiles shared between view
sizes, and the spectral fields' products computed in place."""

import math

import numpy as np

from saliency_landing.sim.render.raster import Mip
from saliency_landing.sim.render.textures import TileWarper, _facet_band, spectral_field


def _reference_field(rng, n, texel_m, amplitude):
    """spectral_field written out with temporaries (its definition)."""
    spec = rng.standard_normal((n, n // 2 + 1)) + 1j * rng.standard_normal((n, n // 2 + 1))
    kx = 2 * np.pi * np.fft.rfftfreq(n, texel_m)[None, :]
    ky = -2 * np.pi * np.fft.fftfreq(n, texel_m)[:, None]
    kx = np.where((kx == 0) & (ky == 0), 1e-6, kx)
    amp = amplitude(kx, ky)
    amp[0, 0] = 0.0
    field = np.fft.irfft2(spec * amp, s=(n, n))
    std = field.std()
    return (field / std if std > 0 else field).astype(np.float32)


def _reference_band(wave_dir, sun_h, wavelength_m, spread_exp, width):
    """The facet band's amplitude written out with temporaries (its definition)."""
    kp = 2 * math.pi / wavelength_m

    def amplitude(kx, ky):
        kx, ky = kx.astype(np.float32), ky.astype(np.float32)
        k = np.hypot(kx, ky) + np.float32(1e-9)
        half = np.clip(0.5 + 0.5 * (kx * wave_dir[0] + ky * wave_dir[1]) / k, 0, 1)
        spread = half ** np.float32(spread_exp / 2)
        shape = np.exp(-np.square(np.log(k / np.float32(kp)) / np.float32(width)))
        return shape * spread * np.abs(kx * sun_h[0] + ky * sun_h[1]) / k

    return amplitude


def test_facet_fields_equal_their_definition_bit_for_bit():
    for seed, (lam, spread, width) in enumerate([(1.0, 10.0, 0.45), (0.2, 3.0, 0.6)]):
        wave_dir = np.array([math.cos(0.3 + seed), math.sin(0.3 + seed)])
        sun_h = np.array([math.cos(2.0 - seed), math.sin(2.0 - seed)])
        args = (wave_dir, sun_h, lam, spread, width)
        fast = spectral_field(np.random.default_rng(seed), 256, 0.01, _facet_band(*args))
        slow = _reference_field(np.random.default_rng(seed), 256, 0.01, _reference_band(*args))
        assert fast.dtype == np.float32 and fast.shape == (256, 256)
        assert abs(float(fast.std()) - 1.0) < 1e-3  # unit std, as documented
        assert np.array_equal(fast, slow)


def test_isotropic_field_equals_its_definition_bit_for_bit():
    def amplitude(kx, ky):
        return np.hypot(kx, ky) ** -1.5 * np.exp(-((np.hypot(kx, ky) / 1.2) ** 2))

    fast = spectral_field(np.random.default_rng(7), 128, 0.1, amplitude)
    slow = _reference_field(np.random.default_rng(7), 128, 0.1, amplitude)
    assert np.array_equal(fast, slow)


def test_a_warp_does_not_depend_on_the_view_sizes_warped_before_it():
    # One warper sees a small view, then a large one (its tile grows), then the small one
    # again (now a sub-array of the large tile): every view equals a fresh warper's.
    rng = np.random.default_rng(2)
    mip = Mip(rng.integers(0, 256, (64, 64), dtype=np.uint8), 10.0, levels=3)
    ground = ((0.011, -0.004, 3.3), (-0.004, -0.011, -1.2))  # rotated, ~0.012 m a pixel
    shared = TileWarper()
    for w, h in [(20, 14), (90, 70), (20, 14), (33, 51), (90, 70)]:
        got = shared.warp(mip, 0.012, ground, 0.7, -0.2, (w, h), np.empty((h, w), np.uint8))
        want = TileWarper().warp(mip, 0.012, ground, 0.7, -0.2, (w, h), None)
        assert got.shape == (h, w) and np.array_equal(got, want)
        assert 0 < float(got.std())  # the texture, not a flat border
