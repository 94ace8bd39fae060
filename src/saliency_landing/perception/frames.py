"""Frames a camera pipeline must not trust: blank (black), over-exposed or torn images.

A real camera's driver drops what its exposure or read-out ruined; :func:`frame_defect` is
that check for the downward camera, on a subsample of every 8th pixel: a frame whose grey
levels hardly vary (standard deviation below :data:`BLANK_STD`: a black or lens-capped
frame) or whose pixels are mostly blown out (more than :data:`SATURATED_SHARE` of them with a
channel at or above :data:`SATURATED_LEVEL` and a grey level of :data:`BRIGHT_LEVEL` or more).
Rendered frames of sea and grass at 1-30 m have a standard deviation of 25 or more and at
most 9 % blown-out pixels; the simulator's over-exposed frames (gain 4 and an offset) 78 %
or more.

A *torn* frame (a read-out that slipped: the rows below some line shifted sideways) has a
row boundary across which the grey levels change far more than across the boundaries just
above and below it, and the rows either side match again once one is shifted sideways, which
a real edge across the view (a deck's rim at close range) does not. :func:`torn_row` takes
the mean absolute difference across each row boundary over every 4th column (its *step*);
a candidate's step is at least :data:`TEAR_MIN_STEP` grey levels and :data:`TEAR_PROMINENCE`
times the largest of the two steps either side (a tear is one spike, an edge region many).
The :data:`TEAR_CANDIDATES` most prominent are tested, so a tear whose step is not the
frame's largest is still found: the best circular shift of the row below (by
cross-correlation) must halve the median absolute difference along the full row, itself at
least :data:`TEAR_MIN_STEP` (the change spans most of the row, unlike an object's edge); or,
for a spike :data:`TEAR_SPIKE` times its neighbours, cut the mean absolute difference to
:data:`TEAR_SPIKE_MATCH` of it (a tear through a smooth view changes few columns). Over 328
rendered frames (benchmarks/eval_torn_frames.py, seeds 1 and 2: sea, grass and deck at 1-30 m,
upward frames at 0.5-4 m) no whole boundary of step 4 or more has a prominence above 3.2, and
none of prominence 1.5 or more is matched by a shift better than 0.77 of its mean difference
or its full median; 95 % of tears have a prominence above 2.1 and keep at most 0.42 of their
mean difference once shifted back.
"""

from __future__ import annotations

import cv2
import numpy as np

BLANK_STD = 3.0  #: grey-level standard deviation below which a frame is blank
SATURATED_LEVEL = 250  #: a pixel is blown out when a channel is at least this
BRIGHT_LEVEL = 200  #: ... and its grey level (the channels' mean) at least this
SATURATED_SHARE = 0.6  #: a frame is over-exposed when this share of its pixels is blown out
TEAR_MIN_STEP = 4.0  #: least mean absolute grey-level difference across a tear's row boundary
TEAR_PROMINENCE = 1.5  #: ... and its least ratio to the largest of the two either side
TEAR_CANDIDATES = 4  #: row boundaries, most prominent first, tested for a sideways shift
TEAR_SPIKE = 2.0  #: prominence from which a tear may change only part of the row
TEAR_SPIKE_MATCH = 0.4  #: ... when the shift cuts the mean difference to this share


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
    candidates = np.flatnonzero(steps >= TEAR_MIN_STEP)
    if candidates.size == 0:
        return None
    prominence = steps[candidates] / np.maximum(_neighbours(steps)[candidates], 1.0)
    keep = prominence >= TEAR_PROMINENCE
    if not keep.any():
        return None
    candidates, prominence = candidates[keep], prominence[keep]
    order = np.argsort(-prominence, kind="stable")[:TEAR_CANDIDATES]
    for r, p in zip(candidates[order], prominence[order], strict=True):
        above, below = grey[r].astype(np.float64), grey[r + 1].astype(np.float64)
        if _shifted_match(above, below, spike=bool(p >= TEAR_SPIKE)):
            return int(r) + 1
    return None


def _neighbours(steps: np.ndarray) -> np.ndarray:
    """The largest of the two steps either side of each of ``steps`` (N,), 0 past the ends."""
    pad = np.zeros(steps.size + 4, dtype=steps.dtype)
    pad[2:-2] = steps
    n = steps.size
    return np.maximum(np.maximum(pad[0:n], pad[1 : n + 1]), np.maximum(pad[3 : n + 3], pad[4:]))


def _median(x: np.ndarray):
    """``np.median`` of a 1-D array without NaNs: the mean of its middle one or two values
    after ``np.partition``, as ``np.median`` computes it."""
    half = x.size // 2
    if x.size % 2:
        return np.partition(x, half)[half]
    return np.mean(np.partition(x, (half - 1, half))[half - 1 : half + 1])


def _shifted_match(above: np.ndarray, below: np.ndarray, spike: bool) -> bool:
    """Whether the best circular shift sideways of ``below`` (W,) (by cross-correlation)
    matches ``above`` (W,): it halves their median absolute difference, which is at least
    :data:`TEAR_MIN_STEP` (the change spans most of the row); or, for a ``spike`` (a boundary
    :data:`TEAR_SPIKE` times its neighbours), it cuts their mean absolute difference to
    :data:`TEAR_SPIKE_MATCH` of it (a tear through a smooth view changes few columns)."""
    spectrum = np.fft.rfft(above - above.mean()) * np.conj(np.fft.rfft(below - below.mean()))
    shift = int(np.argmax(np.fft.irfft(spectrum, n=above.size)))
    if shift == 0:
        return False
    unshifted = np.abs(below - above)
    moved = [np.abs(np.roll(below, s) - above) for s in (shift, -shift)]
    median = float(_median(unshifted))
    if median >= TEAR_MIN_STEP and min(float(_median(d)) for d in moved) <= 0.5 * median:
        return True
    if not spike:  # most of the row unchanged and no spike: an object's edge, not a tear
        return False
    return min(float(d.mean()) for d in moved) <= TEAR_SPIKE_MATCH * float(unshifted.mean())
