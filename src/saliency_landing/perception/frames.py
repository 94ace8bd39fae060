"""Frames a camera pipeline must not trust: blank (black), over-exposed or torn images.

A real camera's driver drops what its exposure or read-out ruined; :func:`frame_defect` is
that check for the downward camera, on a subsample of every 8th pixel: a frame whose grey
levels hardly vary (standard deviation below :data:`BLANK_STD`: a black or lens-capped
frame) or whose pixels are mostly blown out (more than :data:`SATURATED_SHARE` of them with a
channel at or above :data:`SATURATED_LEVEL` and a grey level of :data:`BRIGHT_LEVEL` or more).
Rendered frames of sea and grass at 1-30 m have a standard deviation of 25 or more and at
most 9 % blown-out pixels; the simulator's over-exposed frames (gain 4 and an offset) 78 %
or more.

A *torn* frame (a read-out that slipped: the rows below some line shifted sideways) has one
row boundary across which the grey levels change far more than across the others, and the
rows either side match again once one is shifted sideways, which a real edge across the view
(a deck's rim at close range) does not. :func:`frame_defect` takes the row boundary with the
largest mean absolute difference over every 4th column; it is a tear when that mean is at
least :data:`TEAR_MIN_STEP` grey levels and :data:`TEAR_RATIO` times the frame's typical one,
the median difference along the full row is at least :data:`TEAR_MIN_STEP` too (the change
spans most of the row, unlike an object's edge), and the best circular shift of the row below
(by cross-correlation) halves it. Over 164 rendered
frames of sea, grass and deck at 0.5-30 m the largest boundary was 2 grey levels and twice the
typical one; a tear through textured sea is 5 to 200.
"""

from __future__ import annotations

import cv2
import numpy as np

BLANK_STD = 3.0  #: grey-level standard deviation below which a frame is blank
SATURATED_LEVEL = 250  #: a pixel is blown out when a channel is at least this
BRIGHT_LEVEL = 200  #: ... and its grey level (the channels' mean) at least this
SATURATED_SHARE = 0.6  #: a frame is over-exposed when this share of its pixels is blown out
TEAR_MIN_STEP = 4.0  #: a tear's median absolute grey-level difference across its row boundary
TEAR_RATIO = 3.0  #: ... and its ratio to the median over all row boundaries
TEAR_CANDIDATES = 1  #: row boundaries, largest first, tested for a sideways shift


def frame_defect(image: np.ndarray) -> str | None:
    """``"blank"``, ``"saturated"`` or ``"torn"`` for an HxW or HxWx3 uint8 frame not to be
    used, else None."""
    sub = _every_8th(image)
    flat = sub.reshape(sub.shape[0], -1)  # one channel: the statistics of every value
    mean, std = (float(v[0, 0]) for v in cv2.meanStdDev(flat))
    if std < BLANK_STD:
        return "blank"
    # a share of blown-out pixels above SATURATED_SHARE needs a mean above that of BRIGHT_LEVEL
    if mean >= SATURATED_SHARE * BRIGHT_LEVEL:
        if sub.ndim == 3:
            top = np.maximum(np.maximum(sub[:, :, 0], sub[:, :, 1]), sub[:, :, 2])
            total = sub.sum(axis=2, dtype=np.uint16)  # mean >= BRIGHT_LEVEL: sum >= 3 x it
            blown = (top >= SATURATED_LEVEL) & (total >= 3 * BRIGHT_LEVEL)
        else:
            blown = sub >= SATURATED_LEVEL
        if np.count_nonzero(blown) > SATURATED_SHARE * blown.size:
            return "saturated"
    if torn_row(image) is not None:
        return "torn"
    return None


def _every_8th(image: np.ndarray) -> np.ndarray:
    """``image[::8, ::8]``, contiguous. For a size divisible by 8, OpenCV's nearest-neighbour
    resize by 1/8, which reads source pixel ``floor(8 u) = 8 u`` for target pixel ``u``."""
    h, w = image.shape[:2]
    if h % 8 or w % 8 or min(h, w) < 8 or (image.ndim == 3 and image.shape[2] != 3):
        return np.ascontiguousarray(image[::8, ::8])
    return cv2.resize(image, (w // 8, h // 8), interpolation=cv2.INTER_NEAREST)


def _channel(image: np.ndarray) -> np.ndarray:
    """The grey image, or the green channel of a colour one (most of a grey level's weight)."""
    return image if image.ndim == 2 else image[:, :, 1]


def torn_row(image: np.ndarray) -> int | None:
    """The first row of the shifted part of a torn HxW(x3) uint8 frame, or None (not torn)."""
    grey = _channel(image)
    h, w = grey.shape[:2]
    if h < 3 or w < 8:
        return None
    sub = np.ascontiguousarray(grey[:, ::4])
    steps = cv2.reduce(cv2.absdiff(sub[1:], sub[:-1]), 1, cv2.REDUCE_AVG, dtype=cv2.CV_32F)
    steps = steps.ravel()  # (H - 1,): mean absolute difference across each row boundary
    # The largest boundary is the first candidate: below TEAR_MIN_STEP (the floor of the
    # threshold) or the threshold, none is a tear.
    largest = float(steps.max())
    if largest < TEAR_MIN_STEP:
        return None
    least = max(TEAR_MIN_STEP, TEAR_RATIO * max(float(_median(steps)), 1.0))
    if largest < least:
        return None
    if TEAR_CANDIDATES == 1 and np.count_nonzero(steps == largest) == 1:
        candidates = [int(np.argmax(steps))]  # what the sort below puts first
    else:
        candidates = np.argsort(steps)[::-1][:TEAR_CANDIDATES]
    for r in candidates:
        if float(steps[r]) < least:
            return None
        if _shifted_match(grey[r].astype(np.float64), grey[r + 1].astype(np.float64)):
            return int(r) + 1
    return None


def _median(x: np.ndarray):
    """``np.median`` of a 1-D array without NaNs: the mean of its middle one or two values
    after ``np.partition``, as ``np.median`` computes it."""
    half = x.size // 2
    if x.size % 2:
        return np.partition(x, half)[half]
    return np.mean(np.partition(x, (half - 1, half))[half - 1 : half + 1])


def _shifted_match(above: np.ndarray, below: np.ndarray) -> bool:
    """Whether ``below`` (W,) differs from ``above`` across most of the row (median absolute
    difference at least :data:`TEAR_MIN_STEP`) and its best circular shift sideways (by
    cross-correlation) halves that difference."""
    spectrum = np.fft.rfft(above - above.mean()) * np.conj(np.fft.rfft(below - below.mean()))
    shift = int(np.argmax(np.fft.irfft(spectrum, n=above.size)))
    if shift == 0:
        return False
    unshifted = float(_median(np.abs(below - above)))
    if unshifted < TEAR_MIN_STEP:  # most of the row unchanged: an object's edge, not a tear
        return False
    matched = min(float(_median(np.abs(np.roll(below, s) - above))) for s in (shift, -shift))
    return matched <= 0.5 * unshifted
