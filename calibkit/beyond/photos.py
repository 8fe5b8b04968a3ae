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
           "calibrate_photos", "undetermined_terms", "fix_advice", "provenance",
           "calibration_record", "opencv_flags", "opencv_yaml", "write_outputs",
           "check_output_folder", "MAX_CORRELATION"]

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
                     distortion=DISTORTION_NAMES, pattern_name="--pattern"):
    """Calibrate from the photos where the board was found.

    ``pattern_name`` is what the message calls the pattern size when no board is found (the
    command's ``--pattern``, a notebook's variable).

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
            f"{pattern_name}: it counts the INNER corners, columns x rows (a board of 10 x 7 "
            f"squares is 9x6), and the whole board must be in the picture")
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


#: A term is not determined by the views when its standard error exceeds its value, or when
#: its correlation with another term exceeds this (mrcal and MATLAB's calibrator warn alike).
MAX_CORRELATION = 0.99

#: The order in which terms are given up when two are correlated: the later one goes.
_FIX_ORDER = ("k1", "p1", "p2", "k2", "k3")


def undetermined_terms(result):
    """The terms the views do not determine, each with why (see :func:`fix_advice`).

    A term is flagged when its standard error is larger than its value, or when its
    correlation with another estimated term is above :data:`MAX_CORRELATION` (of the pair, the
    later of ``k1, p1, p2, k2, k3`` is the one to fix).  ``fx, fy, cx, cy`` are never fixed:
    when one of them is flagged the cure is other photos, and the reason says so.

    Returns
    -------
    dict
        ``{term: reason}`` in the order of :attr:`PlanarCalibration.intrinsic_names`; empty
        when every term is determined.
    """
    names = result.intrinsic_names
    values, cov = result.intrinsic_values, result.intrinsic_covariance
    se = np.sqrt(np.diag(cov))
    corr = cov / np.outer(se, se)
    out = {}
    for i, name in enumerate(names):
        if name in result.distortion and se[i] > abs(values[i]):
            out[name] = (f"{name} = {values[i]:.3g} +/- {se[i]:.2g}: its standard error is "
                         f"larger than its value")
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if abs(corr[i, j]) <= MAX_CORRELATION:
                continue
            a, b = names[i], names[j]
            text = f"correlation of {a} and {b} is {corr[i, j]:+.3f}"
            if a in _FIX_ORDER and b in _FIX_ORDER:
                worse = max(a, b, key=_FIX_ORDER.index)
                out[worse] = "; ".join(filter(None, [out.get(worse), text]))
            else:
                out[b] = "; ".join(filter(None, [out.get(b), text + " (take photos with more "
                                                 "tilt, and the board in the corners)"]))
    return {n: out[n] for n in names if n in out}


def fix_advice(result, undetermined):
    """One line: which terms to fix and the ``--distortion`` that does it (``''`` if none)."""
    fixable = [n for n in undetermined if n in result.distortion]
    if not fixable:
        return ""
    keep = [n for n in result.distortion if n not in fixable]
    flag = ",".join(keep) or "''"
    return (f"fix {', '.join(fixable)} (hold at 0): calibrate with --distortion {flag} or, in "
            f"Python, distortion={tuple(keep)!r}")


def provenance(command=None, folder=None, now=None):
    """How a calibration was made: calibkit's version, the command line, the date (UTC, ISO
    8601) and the photo folder.  ``command`` defaults to this process's ``sys.argv``."""
    import datetime
    import shlex
    import sys

    from .. import __version__

    if command is None:
        command = "python -m calibkit " + shlex.join(sys.argv[1:]) if sys.argv else ""
    now = now or datetime.datetime.now(datetime.UTC)
    return {"calibkit_version": __version__, "command": command,
            "date": now.strftime("%Y-%m-%dT%H:%M:%SZ"),
            "photo_folder": None if folder is None else str(folder)}


def _not_used(names, corners, skipped):
    out = {name: "board not found" for name, c in zip(names, corners, strict=True) if c is None}
    out.update(skipped or {})
    return out


def calibration_record(result, names, corners, pattern_size, square, made=None, skipped=None):
    """The content of ``calibration.json`` as a dict (see the README for the keys).

    ``made`` is :func:`provenance` (recorded under ``"provenance"`` with the photos used and
    the ones not used, each with why); ``skipped`` the files that could not be read.
    """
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
        "fixed_distortion": [n for n in DISTORTION_NAMES if n not in result.distortion],
        "pattern": [int(v) for v in pattern_size],
        "square": float(square),
        "views": views,
        "provenance": dict(made or provenance(), photos_used=list(files),
                           photos_not_used=_not_used(names, corners, skipped)),
    }


#: OpenCV's flags for the terms held at 0 (``cv2.CALIB_FIX_K1`` ... ``CALIB_ZERO_TANGENT_DIST``).
OPENCV_FLAGS = {"k1": ("CALIB_FIX_K1", 32), "k2": ("CALIB_FIX_K2", 64),
                "k3": ("CALIB_FIX_K3", 128), "p1 p2": ("CALIB_ZERO_TANGENT_DIST", 8)}


def opencv_flags(distortion):
    """``(flags, names)``: OpenCV's ``calibrateCamera`` flags that hold the terms not in
    ``distortion`` at 0.  OpenCV has no flag for one tangential term alone: with only one of
    ``p1, p2`` estimated, the flags leave both free (the YAML's ``fixed_terms`` says which)."""
    flags, names = 0, []
    for terms, (name, value) in OPENCV_FLAGS.items():
        if not any(t in distortion for t in terms.split()):
            flags |= value
            names.append(name)
    return flags, names


def _matrix_yaml(name, M, dt="d"):
    M = np.atleast_2d(np.asarray(M, dtype=float))
    data = ", ".join(repr(float(v)) for v in M.ravel())
    return (f"{name}: !!opencv-matrix\n   rows: {M.shape[0]}\n   cols: {M.shape[1]}\n"
            f"   dt: {dt}\n   data: [ {data} ]\n")


def _yaml_string(text):
    return json.dumps(str(text), ensure_ascii=False)


def opencv_yaml(result, digits=None, *, pattern_size=None, square=None, made=None):
    """The calibration in OpenCV's ``FileStorage`` YAML, with the keys OpenCV's calibration
    sample (``samples/cpp/calibration.cpp``) writes.

    ``calibration_time``, ``nframes``, ``image_width``, ``image_height``, ``board_width``,
    ``board_height``, ``square_size`` (when ``pattern_size`` and ``square`` are given),
    ``flags`` (with a comment naming them), ``camera_matrix``, ``distortion_coefficients``,
    ``avg_reprojection_error``, ``per_view_reprojection_errors`` (RMS per view, px) and
    ``extrinsic_parameters`` (one row ``rvec, tvec`` per view); then calibkit's own:
    ``fixed_terms``, ``calibkit_version``, ``command`` and ``photos`` (the views in order) from
    ``made`` (:func:`provenance`).  Every digit by default; ``digits`` rounds (for display).
    """
    w, h = (int(v) for v in result.image_size)
    rnd = (lambda a: np.asarray(a, dtype=float)) if digits is None else (
        lambda a: np.round(np.asarray(a, dtype=float), digits) + 0.0)
    made = made or {}
    flags, flag_names = opencv_flags(result.distortion)
    lines = ["%YAML:1.0", "---"]
    if "date" in made:
        lines.append(f"calibration_time: {_yaml_string(made['date'])}")
    lines += [f"nframes: {len(result.view_rms)}", f"image_width: {w}", f"image_height: {h}"]
    if pattern_size is not None:
        lines += [f"board_width: {int(pattern_size[0])}", f"board_height: {int(pattern_size[1])}"]
    if square is not None:
        lines.append(f"square_size: {float(square)!r}")
    if flags:
        lines.append(f"# flags: {' + '.join(flag_names)}")
    lines.append(f"flags: {flags}")
    text = "\n".join(lines) + "\n"
    text += _matrix_yaml("camera_matrix", rnd(result.K))
    text += _matrix_yaml("distortion_coefficients", rnd(result.dist)[None])
    text += f"avg_reprojection_error: {float(rnd(result.rms))!r}\n"
    text += _matrix_yaml("per_view_reprojection_errors", rnd(result.view_rms)[:, None])
    text += "# a set of 6-tuples (rotation vector + translation vector) for each view\n"
    text += _matrix_yaml("extrinsic_parameters",
                         rnd(np.column_stack([result.rvecs, result.tvecs])))
    fixed = [n for n in DISTORTION_NAMES if n not in result.distortion]
    text += f"fixed_terms: {_yaml_string(','.join(fixed))}\n"
    if made:
        text += (f"calibkit_version: {_yaml_string(made['calibkit_version'])}\n"
                 f"command: {_yaml_string(made['command'])}\n")
        if "detector" in made:
            text += f"detector: {_yaml_string(made['detector'])}\n"
    files = result.info.get("files")
    if files:
        text += f"photos: [ {', '.join(_yaml_string(f) for f in files)} ]\n"
    return text


def _write_temporary(path, content):
    """``content`` (str or bytes) into a new hidden file beside ``path``; returns its path."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(content.encode() if isinstance(content, str) else content)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def write_outputs(files):
    """Write ``{path: str or bytes}``, all or nothing as far as a file system allows.

    The folders are created, every file is written to a temporary file beside its target, and
    only when all are written are they renamed into place (``os.replace``, atomic per file); a
    failure before that removes the temporary files and leaves the targets untouched.

    Returns
    -------
    list of Path
    """
    temporary = {}
    try:
        for path, content in files.items():
            path = Path(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            temporary[path] = _write_temporary(path, content)
    except BaseException:
        for tmp in temporary.values():
            tmp.unlink(missing_ok=True)
        raise
    for path, tmp in temporary.items():
        os.replace(tmp, path)
    return list(temporary)


def check_output_folder(folder):
    """Raise ValueError (naming the fix) unless ``folder`` is, or can be made, a writable
    folder; creates nothing that stays (a probe file is written and removed)."""
    folder = Path(folder).expanduser()
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{folder} is a file, not a folder: give a folder (it is created if "
                         f"missing)")
    probe = folder
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"cannot create {folder}: {probe} is a file; give a folder")
    try:
        fd, tmp = tempfile.mkstemp(dir=probe, prefix=".calibkit-probe-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as error:
        what = "is not writable" if probe == folder else f"cannot be created ({probe} is not " \
                                                         f"writable)"
        raise ValueError(f"{folder} {what}: {error.strerror}; choose another folder or fix its "
                         f"permissions") from None
    return folder
