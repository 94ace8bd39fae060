"""The sky of the upward fisheye: the CIE standard clear sky with the sun and lens glare.

Relative luminance of the CIE standard clear sky (ISO 15469, type 12) at zenith angle
``z`` and angle ``g`` from the sun (at zenith angle ``zs``):

    L / L_zenith = f(g) phi(z) / (f(zs) phi(0)),
    f(g) = 1 + c (exp(d g) - exp(d pi / 2)) + e cos^2 g,    phi(z) = 1 + a exp(b / cos z)

with (a, b, c, d, e) = (-1, -0.32, 10, -3, 0.45). Veiling glare (a lens's point-spread
tail) has a halo ``100 / (100 + g_deg^2)`` and a core ``exp(-g_deg / 1.2)``. Both are
tabulated once over (cos z, sqrt(g / pi)) and read at a coarse grid of rays each frame.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

_CIE12 = (-1.0, -0.32, 10.0, -3.0, 0.45)  # a, b, c, d, e of the CIE clear sky, type 12
SKY_Z0, SKY_DZ, SKY_NU = -0.1, 0.02, 120  #: the sky table's rows and columns (:class:`Sky`)


def cie_clear_sky(
    cos_z: np.ndarray, gamma: np.ndarray, sun_zenith: float, *, norm: float | None = None
) -> np.ndarray:
    """Relative luminance L / L_zenith of the CIE standard clear sky (ISO 15469, type 12) at
    the rays of zenith cosine ``cos_z`` and angle ``gamma`` (rad) from the sun, the sun at
    ``sun_zenith`` rad. ``norm``: :func:`cie_zenith` of ``sun_zenith``, if the caller keeps
    it."""
    if norm is None:
        norm = cie_zenith(sun_zenith)
    return (_cie_indicatrix(gamma) * _cie_gradation(cos_z)) / norm


def _cie_indicatrix(g):
    """Scattering indicatrix f(g) of the angle ``g`` (rad) from the sun."""
    _, _, c, d, e = _CIE12
    return 1 + c * (np.exp(d * g) - math.exp(d * math.pi / 2)) + e * np.cos(g) ** 2


def _cie_gradation(cz):
    """Luminance gradation phi(z) with the cosine ``cz`` of the zenith angle."""
    a, b = _CIE12[:2]
    return 1 + a * np.exp(b / np.clip(cz, 1e-3, None))


def cie_zenith(sun_zenith: float) -> float:
    """The clear sky's zenith luminance term f(zs) phi(0), the normaliser of
    :func:`cie_clear_sky`."""
    return _cie_indicatrix(np.float64(sun_zenith)) * _cie_gradation(np.float64(1.0))


class Sky:
    """The sky and glare seen by a camera's coarse grid of rays (``rays`` (3, N) unit, camera
    frame; ``grid`` (gw, gh)), the sun along ``sun_enu``; ``zenith_dn`` the clear sky at the
    zenith and ``glare_dn`` the lens's veiling glare next to the sun, at exposure 1."""

    def __init__(self, sun_enu, rays, grid, *, zenith_dn: float, glare_dn: float):
        self.zenith_dn = float(zenith_dn)
        self.glare_dn = float(glare_dn)
        self._sun_zenith = math.acos(min(1.0, sun_enu[2]))
        self._norm = cie_zenith(self._sun_zenith)
        self._lut = self._table()
        self._rays32 = rays.astype(np.float32)
        self._grid = grid

    def _table(self) -> np.ndarray:
        """The sky and the glare's angular profiles over (cos z, sqrt(gamma / pi)): rows of
        cos z from SKY_Z0 in steps of SKY_DZ, columns of u = sqrt(gamma / pi) in steps of
        1 / SKY_NU (fine near the sun). Channels: BGR sky DN (the CIE clear sky, tinted;
        the sea below the horizon), the glare's halo and its core, at exposure 1 (float32)."""
        rows = round((1.0 - SKY_Z0) / SKY_DZ) + 1
        cos_z = (SKY_Z0 + SKY_DZ * np.arange(rows))[:, None]
        gamma = np.pi * (np.arange(SKY_NU + 1) / SKY_NU)[None, :] ** 2
        cos_z, gamma = np.broadcast_arrays(cos_z, gamma)
        lum = cie_clear_sky(np.clip(cos_z, 0.0, 1.0), gamma, self._sun_zenith, norm=self._norm)
        # Deep blue at the zenith, whiter towards the horizon and the sun (BGR, unit luma).
        whiten = (np.clip(1.0 - cos_z, 0, 1) ** 2 * 0.6 + np.clip(lum / 6.0, 0, 1) * 0.4)[..., None]
        blue = np.array([1.0, 0.66, 0.42]) / 0.63
        sky = (self.zenith_dn * lum)[..., None] * (blue * (1 - whiten) + whiten)
        sky[cos_z <= 0] = (70.0, 60.0, 45.0)  # the sea and the horizon, under a tilted deck
        gdeg = np.degrees(gamma)
        halo = 100.0 / (100.0 + gdeg**2)  # ~1/angle^2 beyond 10 deg
        core = np.exp(-gdeg / 1.2)
        return np.dstack([sky, halo, core]).astype(np.float32)

    def at_rays(self, R_cw: np.ndarray, sun_cam: np.ndarray) -> np.ndarray:
        """The sky table at the coarse grid's rays: (gh, gw, 5) float32 (BGR, halo, core);
        ``R_cw`` world -> camera, ``sun_cam`` the sun's direction in the camera frame."""
        f32 = np.float32
        rays = self._rays32  # camera frame (3, N)
        cos_z = R_cw[:, 2].astype(f32) @ rays  # the rays' world z
        u = sun_cam.astype(f32) @ rays  # cosine of the angle to the sun
        np.minimum(u, f32(1.0), out=u)
        np.maximum(u, f32(-1.0), out=u)
        np.arccos(u, out=u)
        u *= f32(SKY_NU**2 / math.pi)
        np.sqrt(u, out=u)
        cos_z -= f32(SKY_Z0)
        cos_z *= f32(1 / SKY_DZ)
        gw, gh = self._grid
        return cv2.remap(
            self._lut, u.reshape(gh, gw), cos_z.reshape(gh, gw), cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_REPLICATE,
        )  # fmt: skip

    def with_glare(self, table: np.ndarray, sun_cam, exposure: float, *, sun_in_lens: bool):
        """The coarse sky plus glare (uint8 (gh, gw, 3)) and the glare alone (uint8 (gh, gw)).

        The glare comes from the bright sky around the sun (which a UAV in front of the sun
        does not hide) and, when ``sun_in_lens`` (its light enters the lens), from the sun's
        disc: a core, a wide halo and a uniform veil."""
        f32 = np.float32
        k = self.glare_dn * exposure
        glare = table[..., 3] * f32(0.35 * k)
        if sun_in_lens:
            glare += table[..., 3] * f32(k)
            glare += table[..., 4] * f32(6.0 * k)
            glare += f32(0.08 * k * max(0.0, float(sun_cam[2])))
        sky = table[..., :3] * f32(exposure)
        sky += glare[..., None]
        np.minimum(sky, f32(255.0), out=sky)
        np.minimum(glare, f32(255.0), out=glare)
        return sky.astype(np.uint8), glare.astype(np.uint8)
