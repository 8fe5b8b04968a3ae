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
from .chessboard import HEIC_SUFFIXES, ORIENTATIONS, board_points, load_photo, orient_pixels
from .planar import MIN_VIEWS, calibrate_planar

__all__ = ["DETECTORS", "IMAGE_SUFFIXES", "PhotoSet", "parse_pattern", "read_photos",
           "photos_from_upload", "find_boards", "find_chessboard_opencv",
           "calibrate_photos", "undetermined_terms", "fix_advice", "provenance",
           "calibration_record", "opencv_flags", "opencv_yaml", "write_outputs",
           "check_output_folder", "MAX_CORRELATION"]

#: File endings read as photos (case-insensitive); HEIC needs the package pillow-heif.
IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp") + HEIC_SUFFIXES

#: The board finders :func:`find_boards` offers by name.
DETECTORS = ("calibkit", "opencv")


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
        Grey-level photos, as viewers show them (EXIF orientation applied), unless ``notes``
        says otherwise.
    skipped : dict
        ``{file name: reason}`` for files that could not be read as images.
    image_size : tuple of int
        ``(width, height)`` shared by every photo.
    rotated : dict
        ``{file name: what was done}`` for the photos whose EXIF orientation was applied
        (e.g. ``"turned 90 degrees clockwise (EXIF orientation 6)"``).
    notes : list of str
        Anything else the reader decided about the whole set, in words (e.g. that photos of
        several EXIF orientations were kept in the sensor's stored pixel grid).
    """

    names: list
    images: list
    skipped: dict
    image_size: tuple
    rotated: dict = dataclasses.field(default_factory=dict)
    notes: list = dataclasses.field(default_factory=list)


def read_photos(folder, progress=None, glob="*"):
    """Read every photo in ``folder`` as grey levels (Pillow), turned as viewers show them.

    Each photo's EXIF orientation is applied (``PIL.ImageOps.exif_transpose``, as
    ``cv2.imread`` does), and the photos turned are listed in ``rotated``.  When the photos
    carry *different* orientations but share one stored size (one camera held in portrait and
    in landscape), they are all kept in the stored pixel grid, the sensor's, so that one set of
    intrinsics fits them all; ``notes`` says so.  HEIC photos are read where pillow-heif is
    installed.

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
        If it holds no image files, none can be read, or the photos differ in size (for
        photos of two orientations the message says to calibrate each in its own folder).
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
    names, stored, tags, skipped = [], [], [], {}
    for i, (name, source) in enumerate(items):
        if progress:
            progress(i, len(items), name)
        try:
            pixels, orientation = load_photo(source, name)
        except ValueError as error:
            cause = error.__cause__
            skipped[name] = (str(error) if cause is None
                             else f"not a readable image ({type(cause).__name__})")
            continue
        names.append(name)
        stored.append(pixels)
        tags.append(orientation)
    if not stored:
        heic = {r for r in skipped.values() if "pillow-heif" in r}
        raise ValueError(f"none of the {len(items)} files in {where} could be read as an "
                         f"image: {', '.join(skipped)}"
                         + (f" ({sorted(heic)[0]})" if heic else ""))
    images, rotated, notes = _oriented(names, stored, tags)
    return PhotoSet(names, images, skipped, _common_size(names, images), rotated, notes)


def _oriented(names, stored, tags):
    """The photos as viewers show them, or all in the stored grid when their EXIF orientations
    differ but their stored sizes agree: (images, rotated, notes)."""
    stored_sizes = {p.shape for p in stored}
    if len(set(tags)) > 1 and len(stored_sizes) == 1:
        h, w = stored[0].shape
        turned = sum(t != 1 for t in tags)
        return stored, {}, [f"{turned} of the {len(tags)} photos carry an EXIF orientation that "
                            f"turns them, the others another or none: all are used as the "
                            f"camera stored them ({w} x {h} px), so that one set of intrinsics "
                            f"fits them all"]
    images = [orient_pixels(p, t) for p, t in zip(stored, tags, strict=True)]
    rotated = {n: f"{ORIENTATIONS[t]} (EXIF orientation {t})"
               for n, t in zip(names, tags, strict=True) if t != 1}
    return images, rotated, []


def _common_size(names, images):
    """The (width, height) every photo shares; a clear error when they do not."""
    sizes = {}
    for name, image in zip(names, images, strict=True):
        sizes.setdefault((image.shape[1], image.shape[0]), []).append(name)
    if len(sizes) == 1:
        return next(iter(sizes))
    parts = "; ".join(f"{w}x{h}: {', '.join(n[:3])}{' ...' if len(n) > 3 else ''}"
                      for (w, h), n in sizes.items())
    turned = {(w, h) for w, h in sizes} == {(h, w) for w, h in sizes} and len(sizes) == 2
    if turned:
        raise ValueError(f"the photos are of two orientations, portrait and landscape ({parts}): "
                         f"turning the camera by 90 degrees turns its intrinsics too. Put each "
                         f"orientation in its own folder and calibrate them separately, or turn "
                         f"the portrait photos back to landscape (all by the same quarter turn) "
                         f"before calibrating")
    raise ValueError(f"the photos must all have the same size (one camera, one setting); "
                     f"found {len(sizes)} sizes: {parts}")


def _detector(detector):
    """The board finder ``detector(image, pattern_size)`` for a name or a callable."""
    if callable(detector):
        return detector
    if detector is None or detector == "calibkit":
        from .chessboard import find_chessboard

        return find_chessboard
    if detector == "opencv":
        return find_chessboard_opencv
    raise ValueError(f"detector must be one of {', '.join(map(repr, DETECTORS))} or a callable "
                     f"detector(image, pattern_size); got {detector!r}")


def find_chessboard_opencv(image, pattern_size):
    """OpenCV's finder as a user of OpenCV runs it: ``cv2.findChessboardCornersSB`` (with
    ``CALIB_CB_NORMALIZE_IMAGE | CALIB_CB_ACCURACY``) then ``cv2.cornerSubPix`` (``winSize=(5,
    5)``), on the 8-bit grey image; (cols * rows, 2) corners in the order of
    :func:`calibkit.find_chessboard` (SB's own, except that on a board with ``cols + rows`` even,
    where SB's choice between the two half turns is not tied to the image, the first corner is
    the one nearer the image's top left), or None.  Needs the package opencv-python-headless.
    """
    try:
        import cv2
    except ImportError:
        raise ValueError("the 'opencv' detector needs OpenCV: python -m pip install "
                         "opencv-python-headless (or use the detector 'calibkit')") from None
    from .chessboard import to_grey

    grey = np.clip(np.round(to_grey(image)), 0, 255).astype(np.uint8)
    flags = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_ACCURACY
    ok, corners = cv2.findChessboardCornersSB(grey, tuple(int(v) for v in pattern_size),
                                              flags=flags)
    if not ok:
        return None
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.001)
    corners = cv2.cornerSubPix(grey, corners, (5, 5), (-1, -1), criteria).reshape(-1, 2)
    if sum(pattern_size) % 2 == 0 and corners[-1].sum() < corners[0].sum():
        corners = corners[::-1]          # a half-turn-symmetric board: calibkit's first corner
    return corners.astype(float)


def find_boards(images, pattern_size, detector="calibkit", progress=None, names=None):
    """Corners of the board in each photo, or None where it is not found.

    Parameters
    ----------
    images : list of ndarray
    pattern_size : (cols, rows)
    detector : {"calibkit", "opencv"} or callable
        ``"calibkit"`` (default, also ``None``): :func:`calibkit.find_chessboard`;
        ``"opencv"``: :func:`find_chessboard_opencv` (``findChessboardCornersSB`` +
        ``cornerSubPix``, needs OpenCV); or any ``detector(image, pattern_size)`` -> (rows *
        cols, 2) or None.
    progress : callable, optional
        ``progress(i, n, name)`` before each photo.

    Raises
    ------
    ValueError
        For an unknown detector name, or ``"opencv"`` without OpenCV installed.
    """
    detector = _detector(detector)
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
