"""Camera calibration files: OpenCV ``FileStorage`` YAML/XML/JSON and ROS ``camera_info`` YAML.

:func:`load_calibration` maps a calibration file onto the project's camera models
(:class:`~saliency_landing.camera.PinholeCamera`, :class:`~saliency_landing.camera.FisheyeCamera`);
:func:`save_calibration` writes one back in OpenCV's format. Fields read (first name is canonical):

* camera matrix ``camera_matrix`` (also ``K``, ``cameraMatrix``, ``mtx``): 3x3 pixels, as an
  ``opencv-matrix``, a ``{rows, cols, data}`` map, nested lists or a flat list of 9;
* distortion ``distortion_coefficients`` (also ``D``, ``dist_coeffs``, ``distCoeffs``, ``dist``):
  1xN or Nx1, N in 4/5/8/12/14 for the pinhole model (OpenCV's order k1 k2 p1 p2 k3 ...),
  N = 4 (k1..k4) for the fisheye model;
* image size ``image_width`` / ``image_height`` (also ``width`` / ``height``) or ``image_size`` =
  ``[width, height]`` (also ``imageSize``), pixels;
* model ``distortion_model`` = ``plumb_bob`` (4 or 5 coefficients) / ``rational_polynomial`` (8)
  for the pinhole model, ``equidistant`` / ``fisheye`` for the fisheye model, or a flag
  ``fisheye`` / ``fisheye_model`` = 0 or 1; neither given means pinhole.

An inconsistent file raises :class:`~saliency_landing.errors.ConfigError` with
``"<file>: <field> = <value>: <expectation>"``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from .camera import FisheyeCamera, PinholeCamera
from .errors import ConfigError

_MATRIX_KEYS = ("camera_matrix", "K", "cameraMatrix", "mtx")
_DIST_KEYS = ("distortion_coefficients", "D", "dist_coeffs", "distCoeffs", "dist")
_WIDTH_KEYS = ("image_width", "width")
_HEIGHT_KEYS = ("image_height", "height")
_SIZE_KEYS = ("image_size", "imageSize")
_MODEL_KEYS = ("distortion_model",)
_FLAG_KEYS = ("fisheye", "fisheye_model")

#: Pinhole model names and the coefficient counts each takes.
_PINHOLE_MODELS = {"plumb_bob": (4, 5), "rational_polynomial": (8,)}
_FISHEYE_MODELS = ("equidistant", "fisheye")
_PINHOLE_LENGTHS = (4, 5, 8, 12, 14)
_FISHEYE_LENGTHS = (4,)

Camera = PinholeCamera | FisheyeCamera


def _show(value: Any) -> str:
    """``repr`` of a field value with arrays as lists and numpy scalars as Python numbers."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    return repr(value)


class _Source:
    """One calibration file's fields (``data``) and its name, for messages."""

    def __init__(self, path: str, data: dict[str, Any]):
        self.path = path
        self.data = data

    def fail(self, field: str, value: Any, expectation: str) -> ConfigError:
        """The ``ConfigError`` ``"<file>: <field> = <value>: <expectation>"``."""
        return ConfigError(f"{self.path}: {field} = {_show(value)}: {expectation}")

    def pick(self, keys: tuple[str, ...]) -> tuple[str, Any]:
        """``(key, value)`` of the one alias in ``keys`` present, ``(keys[0], None)`` if none."""
        present = [k for k in keys if k in self.data]
        if len(present) > 1:
            raise self.fail(
                present[1], self.data[present[1]], f"given together with {present[0]}; give one"
            )
        if not present:
            return keys[0], None
        return present[0], self.data[present[0]]


# --------------------------------------------------------------------------- reading


def _node_value(node: cv2.FileNode) -> Any:
    """A ``cv2.FileNode`` as plain Python: dict, list, int, float, str or None."""
    if node.isMap():
        return {k: _node_value(node.getNode(k)) for k in node.keys()}
    if node.isSeq():
        return [_node_value(node.at(i)) for i in range(node.size())]
    if node.isInt():
        return int(node.real())
    if node.isReal():
        return float(node.real())
    if node.isString():
        return node.string()
    return None


def _read(path: Path) -> dict[str, Any]:
    """The top-level fields of a calibration file: ``json`` for ``.json``, else FileStorage."""
    name = str(path)
    if not path.is_file():
        raise ConfigError(f"{name}: file = {name!r}: must be an existing calibration file")
    try:
        if path.suffix.lower() == ".json":
            data = json.loads(path.read_text(encoding="utf-8"))
        else:
            fs = cv2.FileStorage(name, cv2.FILE_STORAGE_READ)
            try:
                if not fs.isOpened():
                    raise ValueError("OpenCV FileStorage cannot open it")
                data = _node_value(fs.root())
            finally:
                fs.release()
    except (cv2.error, SystemError, ValueError, UnicodeDecodeError) as exc:
        cause = exc.__cause__ if exc.__cause__ is not None else exc
        reason = str(cause).strip().splitlines()[-1] if str(cause).strip() else type(cause).__name__
        raise ConfigError(
            f"{name}: file = {name!r}: must be OpenCV FileStorage YAML/XML/JSON or plain "
            f"JSON/YAML ({reason})"
        ) from exc
    if not isinstance(data, dict):
        raise ConfigError(
            f"{name}: file = {_show(data)}: must hold a mapping of calibration fields"
        )
    return data


# --------------------------------------------------------------------------- fields


def _as_number(value: Any) -> float | None:
    """``value`` as a finite float, or None unless it is a finite int/float (not bool)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    return float(value) if math.isfinite(value) else None


def _matrix(src: _Source, key: str, value: Any) -> np.ndarray:
    """A 2-D float64 array from ``{rows, cols, data}``, nested lists or a flat list (1 row)."""
    if isinstance(value, dict):
        rows, cols, data = value.get("rows"), value.get("cols"), value.get("data")
        if not (
            isinstance(rows, int)
            and isinstance(cols, int)
            and rows > 0
            and cols > 0
            and isinstance(data, list)
            and len(data) == rows * cols
        ):
            raise src.fail(key, value, "must be a matrix with rows, cols and rows x cols data")
        grid = [data[r * cols : (r + 1) * cols] for r in range(rows)]
    elif isinstance(value, list) and value and all(isinstance(r, list) for r in value):
        grid = value
    elif isinstance(value, list) and value:
        grid = [value]
    else:
        raise src.fail(key, value, "must be a matrix (rows, cols, data) or a list of numbers")
    if len({len(r) for r in grid}) != 1:
        raise src.fail(key, value, "must have rows of equal length")
    numbers = [[_as_number(x) for x in r] for r in grid]
    if any(x is None for r in numbers for x in r):
        raise src.fail(key, value, "must hold finite numbers only")
    return np.array(numbers, dtype=np.float64)


def _pixels(src: _Source, key: str, value: Any) -> int:
    """A positive integral pixel count."""
    num = _as_number(value)
    if num is None or not num.is_integer() or num < 1:
        raise src.fail(key, value, "must be a positive whole number of pixels")
    return int(num)


def _image_size(src: _Source) -> tuple[int, int]:
    """``(width, height)`` pixels from image_width/image_height or image_size = [w, h]."""
    wkey, width = src.pick(_WIDTH_KEYS)
    hkey, height = src.pick(_HEIGHT_KEYS)
    skey, size = src.pick(_SIZE_KEYS)
    if size is not None:
        if width is not None or height is not None:
            given = wkey if width is not None else hkey
            raise src.fail(skey, size, f"given together with {given}; give one")
        if isinstance(size, dict):
            size = _matrix(src, skey, size).ravel().tolist()
        if not isinstance(size, list) or len(size) != 2:
            raise src.fail(skey, size, "must be [width, height] in pixels")
        return _pixels(src, f"{skey}[0]", size[0]), _pixels(src, f"{skey}[1]", size[1])
    if width is None:
        raise src.fail(wkey, None, "required (or image_size = [width, height]), pixels")
    if height is None:
        raise src.fail(hkey, None, "required (or image_size = [width, height]), pixels")
    return _pixels(src, wkey, width), _pixels(src, hkey, height)


def _model(src: _Source) -> tuple[str, str | None]:
    """``("pinhole" | "fisheye", distortion_model name or None)`` from the model fields."""
    mkey, name = src.pick(_MODEL_KEYS)
    fkey, flag = src.pick(_FLAG_KEYS)
    if flag is not None and (isinstance(flag, bool) or flag in (0, 1)):
        flag_kind = "fisheye" if flag else "pinhole"
    elif flag is not None:
        raise src.fail(fkey, flag, "must be 0 (pinhole) or 1 (fisheye)")
    else:
        flag_kind = None
    if name is None:
        return flag_kind or "pinhole", None
    known = (*_PINHOLE_MODELS, *_FISHEYE_MODELS)
    if name not in known:
        raise src.fail(mkey, name, f"must be one of {', '.join(known)}")
    kind = "fisheye" if name in _FISHEYE_MODELS else "pinhole"
    if flag_kind is not None and flag_kind != kind:
        raise src.fail(fkey, flag, f"contradicts {mkey} = {name!r} (a {kind} model)")
    return kind, name


def _camera_matrix(src: _Source, width: int, height: int) -> np.ndarray:
    """The 3x3 intrinsics: positive focal lengths, no skew, principal point in the image."""
    key, value = src.pick(_MATRIX_KEYS)
    if value is None:
        raise src.fail(key, None, "required: the 3x3 camera matrix, pixels")
    K = _matrix(src, key, value)
    if K.shape == (1, 9):
        K = K.reshape(3, 3)
    if K.shape != (3, 3):
        raise src.fail(key, K, f"must be 3x3, got {K.shape[0]}x{K.shape[1]}")
    if not np.array_equal(K[2], [0.0, 0.0, 1.0]):
        raise src.fail(f"{key}[2]", K[2], "bottom row must be [0, 0, 1]")
    for i, axis in ((0, "fx"), (1, "fy")):
        if K[i, i] <= 0:
            raise src.fail(f"{key}[{i}][{i}]", K[i, i], f"focal length {axis} must be > 0 px")
    if K[1, 0] != 0:
        raise src.fail(f"{key}[1][0]", K[1, 0], "must be 0")
    if K[0, 1] != 0:
        raise src.fail(
            f"{key}[0][1]", K[0, 1], "skew must be 0: the camera models have no skew term"
        )
    for i, axis, size, size_name in ((0, "cx", width, "width"), (1, "cy", height, "height")):
        if not 0 <= K[i, 2] < size:
            raise src.fail(
                f"{key}[{i}][2]",
                K[i, 2],
                f"principal point {axis} must lie in the image, [0, {size_name} = {size})",
            )
    return K


def _distortion(src: _Source, kind: str, model: str | None) -> np.ndarray:
    """The distortion coefficients (N,) of a length the model ``kind`` / ``model`` takes."""
    key, value = src.pick(_DIST_KEYS)
    if value is None:
        raise src.fail(key, None, "required: the distortion coefficients (zeros if none)")
    arr = _matrix(src, key, value)
    if min(arr.shape) != 1:
        raise src.fail(key, arr, f"must be a 1xN or Nx1 vector, got {arr.shape[0]}x{arr.shape[1]}")
    dist = arr.ravel()
    if kind == "fisheye":
        lengths, what = _FISHEYE_LENGTHS, "the fisheye model takes exactly 4 (k1, k2, k3, k4)"
    elif model is not None:
        lengths = _PINHOLE_MODELS[model]
        what = f"{model} takes {' or '.join(map(str, lengths))}"
    else:
        lengths, what = _PINHOLE_LENGTHS, "the pinhole model takes 4, 5, 8, 12 or 14"
    if dist.size not in lengths:
        raise src.fail(key, dist, f"{what} coefficients, got {dist.size}")
    return dist


# --------------------------------------------------------------------------- public API


def load_calibration(path: str | Path) -> Camera:
    """The camera model (pinhole or fisheye) of an OpenCV / ROS calibration file at ``path``.

    ``K`` (3, 3) and the distortion coefficients are taken as written (pixels, OpenCV's
    coefficient order); width x height in pixels. Raises ``ConfigError`` naming the field.
    """
    p = Path(path)
    src = _Source(str(p), _read(p))
    width, height = _image_size(src)
    kind, model = _model(src)
    K = _camera_matrix(src, width, height)
    dist = _distortion(src, kind, model)
    if kind == "fisheye":
        return FisheyeCamera(K=K, D=dist, width=width, height=height)
    return PinholeCamera(K=K, width=width, height=height, dist=dist)


def _model_name(camera: Camera) -> str | None:
    """The ``distortion_model`` to write for ``camera``, None for 12/14-coefficient pinholes."""
    if isinstance(camera, FisheyeCamera):
        return "equidistant"
    n = camera.dist.size
    if n not in _PINHOLE_LENGTHS:
        raise ValueError(f"camera.dist must hold 4, 5, 8, 12 or 14 coefficients, got {n}")
    return next((name for name, ns in _PINHOLE_MODELS.items() if n in ns), None)


def save_calibration(path: str | Path, camera: Camera) -> Path:
    """Write ``camera`` to ``path`` with ``cv2.FileStorage`` and return ``path`` as a Path.

    The format follows the suffix (YAML for ``.yaml`` / ``.yml``, also ``.xml``, ``.json``):
    image_width, image_height (px), camera_matrix (3x3 px), distortion_model and
    distortion_coefficients (1xN), all doubles at full precision, so
    :func:`load_calibration` gives the same fields back.
    """
    if not isinstance(camera, PinholeCamera | FisheyeCamera):
        raise TypeError(f"camera must be a PinholeCamera or FisheyeCamera, got {camera!r}")
    model = _model_name(camera)
    p = Path(path)
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    if not fs.isOpened():
        raise ConfigError(f"{p}: file = {str(p)!r}: cannot be opened for writing")
    try:
        fs.write("image_width", int(camera.width))
        fs.write("image_height", int(camera.height))
        fs.write("camera_matrix", np.asarray(camera.K, dtype=np.float64))
        if model is not None:
            fs.write("distortion_model", model)
        fs.write("distortion_coefficients", camera.dist.astype(np.float64).reshape(1, -1))
    finally:
        fs.release()
    return p
