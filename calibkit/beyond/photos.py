"""Calibrate a real camera from a folder of chessboard photographs.

The steps the command ``python -m calibkit calibrate`` and notebook 10 share: read the photos
(Pillow), find the board in each (:func:`calibkit.find_chessboard`), calibrate with Zhang's
method (:func:`calibkit.calibrate_planar`), and write the result as JSON and as an OpenCV YAML
file that ``cv2.FileStorage`` reads.

Every problem with the photos has its own clear message: no photos; a file that is not an
image (named and skipped); photos of different sizes; a photo without the board (named, the
others used); fewer than three usable views; a ``pattern`` that fits none of the photos.
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from ..chapter.camera import DISTORTION_NAMES
from ..chapter.errors import CalibrationError
from .chessboard import board_points
from .planar import MIN_VIEWS, calibrate_planar

__all__ = ["IMAGE_SUFFIXES", "PhotoSet", "parse_pattern", "read_photos", "photos_from_upload",
           "find_boards",
           "calibrate_photos", "calibration_record", "opencv_yaml", "write_outputs"]

#: File endings read as photos (case-insensitive).
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp")


def parse_pattern(text):
    """``"9x6"`` -> ``(9, 6)``: inner corners per row (columns) and per column (rows)."""
    parts = str(text).lower().replace("*", "x").split("x")
    try:
        cols, rows = (int(p) for p in parts)
    except ValueError:
        cols = rows = 0
    if cols < 2 or rows < 2:
        raise ValueError(f"pattern must be COLSxROWS, the inner corners of the board (e.g. 9x6 "
                         f"for a board of 10 x 7 squares); got {text!r}")
    return cols, rows


@dataclasses.dataclass
class PhotoSet:
    """Photos read from a folder.

    Attributes
    ----------
    names : list of str
        File names of the photos that could be read, in sorted order.
    images : list of (H, W) uint8 ndarray
        Grey-level photos.
    skipped : dict
        ``{file name: reason}`` for files that could not be read as images.
    image_size : tuple of int
        ``(width, height)`` shared by every photo.
    """

    names: list
    images: list
    skipped: dict
    image_size: tuple


def read_photos(folder, progress=None, glob="*"):
    """Read every photo in ``folder`` as grey levels (Pillow).

    Parameters
    ----------
    folder : str or path-like
    progress : callable, optional
        Called as ``progress(i, n, name)`` before each file.
    glob : str, optional
        Only the files whose names match, e.g. ``"left*"``.

    Raises
    ------
    FileNotFoundError
        If ``folder`` is not a directory.
    ValueError
        If it holds no image files, none can be read, or the photos differ in size.
    """
    folder = Path(folder).expanduser()
    if not folder.is_dir():
        raise FileNotFoundError(f"photo folder {folder} does not exist or is not a folder")
    files = sorted(p for p in folder.glob(glob)
                   if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ValueError(f"no photos in {folder}: expected files ending in "
                         f"{', '.join(IMAGE_SUFFIXES)}")
    return _photo_set([(p.name, p) for p in files], progress, str(folder))


def photos_from_upload(value):
    """Photos from an ``ipywidgets.FileUpload``'s ``value`` (a tuple of dicts with ``name``
    and ``content``, ipywidgets 8), as :func:`read_photos` returns them."""
    import io

    items = [(item["name"], io.BytesIO(bytes(item["content"]))) for item in value]
    if not items:
        raise ValueError("no photos uploaded yet: choose some with the upload button")
    return _photo_set(sorted(items, key=lambda item: item[0]), None, "the upload")


def _photo_set(items, progress, where):
    from PIL import Image, UnidentifiedImageError

    names, images, skipped = [], [], {}
    for i, (name, source) in enumerate(items):
        if progress:
            progress(i, len(items), name)
        try:
            with Image.open(source) as image:
                images.append(np.asarray(image.convert("L")))
            names.append(name)
        except (UnidentifiedImageError, OSError) as error:
            skipped[name] = f"not a readable image ({type(error).__name__})"
    if not images:
        raise ValueError(f"none of the {len(items)} files in {where} could be read as an "
                         f"image: {', '.join(skipped)}")
    sizes = {}
    for name, image in zip(names, images, strict=True):
        sizes.setdefault((image.shape[1], image.shape[0]), []).append(name)
    if len(sizes) > 1:
        parts = "; ".join(f"{w}x{h}: {', '.join(n[:3])}{' ...' if len(n) > 3 else ''}"
                          for (w, h), n in sizes.items())
        raise ValueError(f"the photos must all have the same size (one camera, one setting); "
                         f"found {len(sizes)} sizes: {parts}")
    return PhotoSet(names, images, skipped, next(iter(sizes)))


def _default_detector():
    from .chessboard import find_chessboard

    return find_chessboard


def find_boards(images, pattern_size, detector=None, progress=None, names=None):
    """Corners of the board in each photo, or None where it is not found.

    Parameters
    ----------
    images : list of ndarray
    pattern_size : (cols, rows)
    detector : callable, optional
        ``detector(image, pattern_size)`` -> (rows*cols, 2) or None;
        :func:`calibkit.find_chessboard` by default.
    progress : callable, optional
        ``progress(i, n, name)`` before each photo.
    """
    detector = detector or _default_detector()
    out = []
    for i, image in enumerate(images):
        if progress:
            progress(i, len(images), names[i] if names else str(i))
        corners = detector(image, tuple(pattern_size))
        out.append(None if corners is None else np.asarray(corners, dtype=float))
    return out


def calibrate_photos(names, corners, pattern_size, square, image_size,
                     distortion=DISTORTION_NAMES):
    """Calibrate from the photos where the board was found.

    Returns
    -------
    PlanarCalibration
        With ``info["files"]`` the names of the views used, in order.

    Raises
    ------
    CalibrationError
        If the board was found in none of the photos (the message suggests checking
        ``pattern``) or in fewer than three.
    """
    used = [i for i, c in enumerate(corners) if c is not None]
    missing = [names[i] for i, c in enumerate(corners) if c is None]
    cols, rows = pattern_size
    if not used:
        raise CalibrationError(
            f"the {cols}x{rows} board was found in none of the {len(names)} photos. Check "
            f"--pattern: it counts the INNER corners, columns x rows (a board of 10 x 7 squares "
            f"is 9x6), and the whole board must be in the picture")
    if len(used) < MIN_VIEWS:
        raise CalibrationError(
            f"the board was found in only {len(used)} photo(s) ({', '.join(names[i] for i in used)}"
            f"); Zhang's method needs at least {MIN_VIEWS} views in different orientations "
            f"(not found in: {', '.join(missing)})")
    board = board_points(pattern_size, square)
    result = calibrate_planar([board] * len(used), [corners[i] for i in used], image_size,
                              distortion=distortion)
    info = dict(result.info, files=[names[i] for i in used])
    from types import MappingProxyType

    return dataclasses.replace(result, info=MappingProxyType(info))


def calibration_record(result, names, corners, pattern_size, square):
    """The content of ``calibration.json`` as a dict (see the README for the keys)."""
    files = result.info["files"]
    se = result.standard_errors
    views = []
    for name, c in zip(names, corners, strict=True):
        if c is None:
            views.append({"file": name, "found": False, "rms": None, "rvec": None,
                          "tvec": None})
            continue
        i = files.index(name)
        views.append({"file": name, "found": True, "rms": float(result.view_rms[i]),
                      "rvec": [float(v) for v in result.rvecs[i]],
                      "tvec": [float(v) for v in result.tvecs[i]]})
    return {
        "image_size": [int(v) for v in result.image_size],
        "K": [[float(v) for v in row] for row in result.K],
        "dist": [float(v) for v in result.dist],
        "rms": float(result.rms),
        "std": {name: float(se[name]) for name in ("fx", "fy", "cx", "cy") + DISTORTION_NAMES},
        "estimated_distortion": list(result.distortion),
        "pattern": [int(v) for v in pattern_size],
        "square": float(square),
        "views": views,
    }


def _matrix_yaml(name, M):
    M = np.atleast_2d(np.asarray(M, dtype=float))
    data = ", ".join(repr(float(v)) for v in M.ravel())
    return (f"{name}: !!opencv-matrix\n   rows: {M.shape[0]}\n   cols: {M.shape[1]}\n"
            f"   dt: d\n   data: [ {data} ]\n")


def opencv_yaml(result, digits=None):
    """The calibration in OpenCV's ``FileStorage`` YAML (``camera_matrix``,
    ``distortion_coefficients``, ``image_width``, ``image_height``, ``avg_reprojection_error``),
    the keys of OpenCV's own calibration sample.  Every digit by default; ``digits`` rounds
    (for display)."""
    w, h = (int(v) for v in result.image_size)
    rnd = (lambda a: np.asarray(a, dtype=float)) if digits is None else (
        lambda a: np.round(np.asarray(a, dtype=float), digits) + 0.0)
    return ("%YAML:1.0\n---\n"
            f"image_width: {w}\nimage_height: {h}\n"
            + _matrix_yaml("camera_matrix", rnd(result.K))
            + _matrix_yaml("distortion_coefficients", rnd(result.dist)[None])
            + f"avg_reprojection_error: {float(rnd(result.rms))!r}\n")


def _write_atomic(path, text):
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_outputs(out_dir, record, yaml_text):
    """Write ``calibration.json`` and ``calibration.yml`` into ``out_dir`` (each atomically)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / "calibration.json", out_dir / "calibration.yml"]
    _write_atomic(paths[0], json.dumps(record, indent=2) + "\n")
    _write_atomic(paths[1], yaml_text)
    return paths
