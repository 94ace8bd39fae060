"""Rendered cameras: the UAV's gimbal-stabilised nadir camera and the deck's upward fisheye.

Both renderers are exact in geometry and cheap per frame. Nothing is ever drawn over the
whole world: tileable textures and sprites are synthesised once per world (from
``World.appearance_seed``, :func:`scene_appearance`) and each frame warps only what the
camera sees. Same world, same arguments and same ``rng`` give the same pixels.

Modules: :mod:`.raster` (mip-maps, polygons, noise, kernels), :mod:`.textures` (the sea's
and grass's layers), :mod:`.scene` (hulls, decks, the helipad, buoys, debris),
:mod:`.sea` (Cox-Munk glint, whitecaps), :mod:`.bodies` (culling and drawing the bodies),
:mod:`.blur` (motion blur), :mod:`.down` (:class:`DownCameraRenderer`), :mod:`.sky` (the
CIE clear sky and glare), :mod:`.underside` (the marker plate and arms), :mod:`.up`
(:class:`UpCameraRenderer`) and :mod:`.preview` (:func:`save_preview`).

Pixel conventions are OpenCV's: the centre of the top-left pixel is (0, 0).
"""

from __future__ import annotations

from .down import DownCameraRenderer, DownTruth
from .preview import save_preview
from .scene import SceneAppearance, scene_appearance
from .up import UpCameraRenderer, UpTruth

__all__ = [
    "DownCameraRenderer",
    "DownTruth",
    "SceneAppearance",
    "UpCameraRenderer",
    "UpTruth",
    "save_preview",
    "scene_appearance",
]
