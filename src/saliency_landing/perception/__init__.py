"""Perception: saliency, appearance, objects of interest, tracking, H-pad detector, marker pose.

Pure functions and small classes over numpy arrays (BGR ``uint8`` images); no I/O
except :meth:`AppearanceMemory.save` / :meth:`AppearanceMemory.load` and
:meth:`HelipadTemplate.load` (an image file). Boxes are
``(x, y, w, h)`` in full-image pixels; saliency maps are float32 in [0, 1] at the
pyramid's common scale (``SaliencyMaps.scale`` full-image pixels per map pixel).
"""

from .appearance import AppearanceEntry, AppearanceMemory, instantaneous_weights
from .helipad import (
    HelipadDetection,
    HelipadDetector,
    HelipadTemplate,
    InspectionDecision,
    InspectionVerdict,
    helipad_pattern,
    template_from_params,
)
from .marker import MarkerPose, MarkerPoseEstimator
from .objects import SalientObject, box_similarity, find_objects
from .saliency import SaliencyMaps, SaliencyModel
from .tracking import SaliencyTracker, TrackResult

__all__ = [
    "AppearanceEntry",
    "AppearanceMemory",
    "HelipadDetection",
    "HelipadDetector",
    "HelipadTemplate",
    "InspectionDecision",
    "InspectionVerdict",
    "MarkerPose",
    "MarkerPoseEstimator",
    "SaliencyMaps",
    "SaliencyModel",
    "SaliencyTracker",
    "SalientObject",
    "TrackResult",
    "box_similarity",
    "find_objects",
    "helipad_pattern",
    "instantaneous_weights",
    "template_from_params",
]
