"""The chapter's programming project end to end (§5.2): ``python -m calibkit``.

A virtual 1 m cube with 16 + 16 control points, the chapter's virtual camera, then both methods:
the direct parameter method with its image centre from the orthocenter of the vanishing points,
refined with the estimated aspect ratio (§2.6.2), and the projection matrix method (§3).  First on
exact data, then with 3D and image noise (§5.2 c.iii).  Prints one table of every parameter
against the ground truth.

Two subcommands calibrate a real camera (Zhang's method, :mod:`calibkit.beyond.planar`):

``python -m calibkit calibrate PHOTOS_DIR --pattern 9x6 --square 30``
    finds the board in every photo, calibrates, prints the intrinsics with +/- 3 sigma, the
    projection uncertainty (mrcal's, worst direction, at the centre and the corners of the
    frame), a warning for every term the views do not determine (with the ``--distortion`` that
    fixes it) and the RMS of each view, and writes ``calibration.json`` and ``calibration.yml``
    (OpenCV's ``FileStorage`` format, the keys of OpenCV's calibration sample, and how the
    file was made: calibkit's version, the command, the date, the photos) into ``--out``
    (default: the current folder); ``--report DIR`` adds the figures as PNG files.

    Every argument and both output folders are checked before any photo is read (exit status
    2, one line naming the cause and the fix); photos that cannot be calibrated exit with 1.
    Nothing is written unless everything, report included, succeeded: the files are made in
    memory, written to temporary files and renamed into place.
``python -m calibkit board --pattern 9x6 --square 30 --out board.pdf``
    writes a board to print at exact scale, with a ruler to check the printer.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from . import (
    DegenerateConfigurationError,
    calibrate_projection,
    calibration_cube,
    chapter_camera,
    comparison_table,
    image_segments,
    refine_center_and_aspect_ratio,
    vanishing_point,
)


def run_project(world_noise=0.0, pixel_noise=0.0, seed=0):
    """Calibrate the chapter camera from the virtual cube with both methods.

    Parameters
    ----------
    world_noise : float
        Standard deviation (mm) of the error in each measured 3D coordinate: the target's
        construction tolerance.
    pixel_noise : float
        Standard deviation (px) of the error in each image coordinate of the control points and
        of the end points of the line segments used for the vanishing points.
    seed : int
        Seed of the noise generator.

    Returns
    -------
    dict
        ``camera``, ``target``, ``world`` and ``image`` (the data the methods saw),
        ``segments`` (the three families of image segments), ``vanishing_points``,
        ``direct`` (a :class:`calibkit.chapter.vanishing.CenterRefinement`) and ``projection`` (a
        :class:`calibkit.Calibration`).
    """
    rng = np.random.default_rng(seed)
    camera, target = chapter_camera(), calibration_cube()
    world = target.points + rng.normal(0.0, world_noise, target.points.shape)
    image = camera.project(target.points) + rng.normal(0.0, pixel_noise, (len(world), 2))
    segments = [image_segments(camera, s) + rng.normal(0.0, pixel_noise, (len(s), 2, 2))
                for s in target.segments]
    vps = [vanishing_point(s) for s in segments]
    return {"camera": camera, "target": target, "world": world, "image": image,
            "segments": segments, "vanishing_points": vps,
            "direct": refine_center_and_aspect_ratio(world, image, vps, aspect_ratio=1.0,
                                                     tol=1e-9),
            "projection": calibrate_projection(world, image)}


def write_figures(run, directory):
    """Write the cube (3D), its image and the vanishing-point triangle as PNG files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .tooling import plotting

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    plotting.use_style()
    camera, target = run["camera"], run["target"]
    paths = []

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    plotting.draw_cube_3d(ax, target, camera=camera)
    ax.set_title("The virtual calibration cube and the camera (Figure 1)")
    paths.append(directory / "cube.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 6))
    plotting.draw_image(ax, camera, target, points=run["image"])
    ax.set_title("Image of the cube: 16 + 16 control points (Figure 7)")
    paths.append(directory / "image.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 7))
    plotting.draw_vanishing_triangle(ax, run["segments"], run["vanishing_points"],
                                     center=run["direct"].center, camera=camera)
    ax.set_title("Vanishing points and the orthocenter (Figures 3 and 4)")
    paths.append(directory / "vanishing_points.png")
    fig.savefig(paths[-1], dpi=120)
    plt.close(fig)
    return paths


def _summary(label, run):
    direct, proj = run["direct"], run["projection"]
    return (f"{label}: direct method centre after {direct.iterations} orthocenter/aspect "
            f"iterations ({direct.center[0]:.2f}, {direct.center[1]:.2f}) px, reprojection RMS "
            f"{direct.calibration.rms:.3f} px; projection matrix method RMS {proj.rms:.3f} px")


def _progress(i, n, name, label, stream=None):
    """A plain-text progress bar on stderr: ``label [#####.....] 5/13 name``."""
    stream = stream or sys.stderr
    done = int(round(20 * (i + 1) / n))
    end = "\n" if i + 1 == n else ""
    stream.write(f"\r{label} [{'#' * done}{'.' * (20 - done)}] {i + 1}/{n} {name:<30.30}{end}")
    stream.flush()


def report_files(result, photos, corners, pattern, square, directory, undetermined=None):
    """The report's figures rendered as PNG bytes, ``{path in directory: bytes}``: nothing is
    written here (the caller writes them with the rest, only if everything succeeded).

    Python's cyclic garbage collector is paused meanwhile: matplotlib makes some 70 000
    objects for the ten figures, and the collections their allocations trigger, each walking
    every object of the process, cost about 0.15 s of the report's 1.5 s."""
    import gc

    enabled = gc.isenabled()
    gc.disable()
    try:
        return _report_files(result, photos, corners, pattern, square, directory, undetermined)
    finally:
        if enabled:
            gc.enable()


def _report_files(result, photos, corners, pattern, square, directory, undetermined):
    from .chapter.errors import CalibrationError
    from .tooling import plotting

    used = [c for c in corners if c is not None]
    rejected = {name: "board not found" for name, c in zip(photos.names, corners, strict=True)
                if c is None}
    rejected.update(photos.skipped)
    plotting.use_style()
    figures = plotting.report_figures(
        result, used, _board(pattern, square), names=result.info["files"], rejected=rejected,
        undetermined=undetermined, photos=(photos.names, photos.images, corners),
        pattern_size=pattern)
    out = {}
    for stem, fig in figures.items():
        try:
            out[Path(directory) / f"{stem}.png"] = plotting.figure_png(fig)
        except (ValueError, RuntimeError) as error:
            raise CalibrationError(f"the report's figure {stem}.png could not be drawn: "
                                   f"{error}") from error
    return out


def _board(pattern, square):
    from .beyond.chessboard import board_points

    return board_points(pattern, square)


class _OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line (cause and fix), exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _square(text):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not (np.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(
            f"--square must be the side of a square in mm, a positive number such as 30 "
            f"(measure the print); got {text!r}")
    return value


def _distortion(text):
    from .chapter.camera import DISTORTION_NAMES

    terms = tuple(d.strip() for d in text.split(",") if d.strip())
    unknown = [d for d in terms if d not in DISTORTION_NAMES]
    if unknown or len(set(terms)) != len(terms):
        what = f"unknown {', '.join(unknown)}" if unknown else "a term twice"
        raise argparse.ArgumentTypeError(
            f"--distortion names the terms to estimate among {','.join(DISTORTION_NAMES)}, "
            f"comma-separated, each once ('' for none); got {text!r} ({what})")
    return tuple(d for d in DISTORTION_NAMES if d in terms)


def _pattern(text):
    from .beyond.photos import parse_pattern

    try:
        return parse_pattern(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def calibrate_parser():
    """The arguments of ``python -m calibkit calibrate``; every value is checked as it is
    parsed, before any photo is read."""
    from .chapter.camera import DISTORTION_NAMES

    parser = _OneLineParser(
        prog="python -m calibkit calibrate",
        description="Calibrate a camera from photos of a printed chessboard (Zhang's method): "
                    "intrinsics with +/- 3 sigma, per-view RMS, the projection uncertainty, "
                    "calibration.json and an OpenCV YAML file.  Nothing is written unless "
                    "everything succeeds.")
    parser.add_argument("photos", metavar="PHOTOS_DIR", type=Path,
                        help="folder of photos of the board")
    parser.add_argument("--pattern", required=True, type=_pattern,
                        help="inner corners COLSxROWS, e.g. 9x6 for a board of 10 x 7 squares")
    parser.add_argument("--square", type=_square, required=True,
                        help="side of a square, in mm (measure the print)")
    parser.add_argument("--out", default=Path("."), type=Path, metavar="DIR",
                        help="where to write calibration.json and calibration.yml (default .)")
    parser.add_argument("--report", metavar="DIR", type=Path,
                        help="also write the report's figures there as PNG files")
    parser.add_argument("--detector", choices=("calibkit", "opencv"), default="calibkit",
                        help="the board finder: calibkit's (default) or OpenCV's "
                             "findChessboardCornersSB (needs opencv-python)")
    parser.add_argument("--distortion", default=DISTORTION_NAMES, type=_distortion,
                        help="distortion terms to estimate, comma-separated (default "
                             "k1,k2,p1,p2,k3; '' for none)")
    return parser


def _check_folders(parser, args):
    from .beyond import photos as ph

    if not args.photos.expanduser().is_dir():
        parser.error(f"photo folder {args.photos} does not exist or is not a folder: give the "
                     f"folder that holds the photos")
    if args.detector == "opencv":
        try:
            import cv2  # noqa: F401
        except ImportError:
            parser.error("--detector opencv needs OpenCV: install it with 'pip install "
                         "opencv-python-headless', or use --detector calibkit")
    for option, folder in (("--out", args.out), ("--report", args.report)):
        if folder is None:
            continue
        try:
            ph.check_output_folder(folder)
        except ValueError as error:
            parser.error(f"{option} {error}")


def _uncertainty_lines(result):
    """The projection uncertainty in words: centre and the four corners of the frame."""
    from .beyond.planar import projection_uncertainty

    w, h = result.image_size
    where = {"centre": (w / 2, h / 2), "top-left": (0, 0), "top-right": (w - 1, 0),
             "bottom-left": (0, h - 1), "bottom-right": (w - 1, h - 1)}
    sigma = projection_uncertainty(result, list(where.values()))
    text = ", ".join(f"{name} {'(no ray)' if not np.isfinite(v) else f'{v:.3g} px'}"
                     for name, v in zip(where, sigma, strict=True))
    return ("projection uncertainty (1 sigma, worst direction; a point at infinity tied to the "
            f"boards, as mrcal computes it): {text}")


def calibrate_main(argv, detector=None):
    """``python -m calibkit calibrate``: returns the exit status.

    0 on success; 2 (from the parser, before any photo is read) for a bad argument or output
    folder; 1 for photos that cannot be calibrated or a report that cannot be drawn.  Every
    error is one line on stderr, and then nothing is written.
    """
    import shlex

    from .beyond import photos as ph

    argv = list(argv)
    parser = calibrate_parser()
    args = parser.parse_args(argv)
    _check_folders(parser, args)
    pattern, square = args.pattern, args.square
    made = ph.provenance("python -m calibkit calibrate " + shlex.join(argv),
                         args.photos.expanduser().resolve())
    made["detector"] = ("calibkit.find_chessboard" if args.detector == "calibkit" else
                        "cv2.findChessboardCornersSB (NORMALIZE_IMAGE | ACCURACY) + "
                        "cv2.cornerSubPix (5 x 5)")
    detector = detector or args.detector
    try:
        photos = ph.read_photos(args.photos, progress=lambda i, n, name: _progress(
            i, n, name, "reading"))
        for name, reason in photos.skipped.items():
            print(f"skipped {name}: {reason}", file=sys.stderr)
        for name, how in photos.rotated.items():
            print(f"rotated {name}: {how}", file=sys.stderr)
        for note in photos.notes:
            print(f"note: {note}", file=sys.stderr)
        corners = ph.find_boards(photos.images, pattern, detector=detector, names=photos.names,
                                 progress=lambda i, n, name: _progress(i, n, name, "finding"))
        for name, c in zip(photos.names, corners, strict=True):
            if c is None:
                print(f"board not found in {name}: photo not used", file=sys.stderr)
        result = ph.calibrate_photos(photos.names, corners, pattern, square,
                                     photos.image_size, distortion=args.distortion)
        undetermined = ph.undetermined_terms(result)
        files = {args.out / "calibration.json": json.dumps(ph.calibration_record(
                     result, photos.names, corners, pattern, square, made, photos.skipped),
                     indent=2) + "\n",
                 args.out / "calibration.yml": ph.opencv_yaml(
                     result, pattern_size=pattern, square=square, made=made)}
        if args.report:
            files.update(report_files(result, photos, corners, pattern, square, args.report,
                                      undetermined))
    except (ValueError, FileNotFoundError) as error:     # CalibrationError is a ValueError
        print(f"calibration failed: {error}", file=sys.stderr)
        return 1
    try:
        paths = ph.write_outputs(files)
    except OSError as error:
        print(f"writing failed: {error}; nothing was written", file=sys.stderr)
        return 1
    _print_result(result, photos, pattern, square, undetermined)
    print()
    for path in paths:
        print(f"wrote {path}")
    return 0


def _print_result(result, photos, pattern, square, undetermined):
    from .beyond import photos as ph

    used = result.info["files"]
    print(f"{len(used)} of {len(photos.names)} photos used, {photos.image_size[0]} x "
          f"{photos.image_size[1]} px, board {pattern[0]}x{pattern[1]} corners of "
          f"{square:g} mm\n")
    print(result.table(k=3))
    print(_uncertainty_lines(result))
    for name, reason in undetermined.items():
        print(f"warning: {name} is not determined by these views: {reason}")
    if undetermined:
        advice = ph.fix_advice(result, undetermined)
        print(f"warning: {advice}" if advice else
              "warning: take photos with more tilt and with the board in the corners")
    print("\nreprojection RMS per view (px):")
    worst = max(result.view_rms)
    for name, rms in zip(used, result.view_rms, strict=True):
        bar = "#" * int(round(30 * rms / worst))
        print(f"  {name:<24.24} {rms:7.4f}  {bar}")


def board_main(argv):
    """``python -m calibkit board``: write a printable chessboard (PDF)."""
    from .beyond.photos import parse_pattern

    parser = argparse.ArgumentParser(
        prog="python -m calibkit board",
        description="Write a chessboard to print at exact scale (PDF), with a ruler to check "
                    "the printer.")
    parser.add_argument("--pattern", required=True, help="inner corners COLSxROWS, e.g. 9x6")
    parser.add_argument("--square", type=float, required=True, help="side of a square, mm")
    parser.add_argument("--out", required=True, help="the PDF file to write")
    args = parser.parse_args(argv)
    try:
        pattern = parse_pattern(args.pattern)
    except ValueError as error:
        parser.error(str(error))
    if not args.square > 0:
        parser.error(f"--square must be a positive length in mm; got {args.square}")
    from .beyond.chessboard import chessboard_pattern

    try:
        path = chessboard_pattern(args.out, pattern, args.square)
    except ValueError as error:
        print(f"board failed: {error}", file=sys.stderr)
        return 1
    print(f"wrote {path}")
    return 0


SUBCOMMANDS = {"calibrate": calibrate_main, "board": board_main}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in SUBCOMMANDS:
        return SUBCOMMANDS[argv[0]](argv[1:])
    parser = argparse.ArgumentParser(
        prog="python -m calibkit",
        description="Run the chapter's calibration project on the virtual cube and print every "
                    "parameter against the ground truth, for exact and for noisy data.",
        epilog="Subcommands for a real camera: 'python -m calibkit calibrate PHOTOS_DIR "
               "--pattern 9x6 --square 30' and 'python -m calibkit board --pattern 9x6 "
               "--square 30 --out board.pdf' (each with --help).")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise (default 0)")
    parser.add_argument("--pixel-noise", type=float, default=0.5,
                        help="std of the image error in px (default 0.5)")
    parser.add_argument("--world-noise", type=float, default=0.1,
                        help="std of the 3D error in mm (default 0.1)")
    parser.add_argument("--figures", metavar="DIR",
                        help="also write the cube, its image and the vanishing triangle as PNG")
    args = parser.parse_args(argv)
    if args.pixel_noise < 0 or args.world_noise < 0:
        parser.error("noise levels must be >= 0")

    exact = run_project()
    noisy = run_project(args.world_noise, args.pixel_noise, args.seed)
    camera = exact["camera"]
    print("The chapter's project (§5.2): a 1 m cube, 16 + 16 control points, the virtual camera "
          "f = 16 mm, 512 x 512 px, 8.8 x 6.6 mm sensor.")
    print(f"Noisy data: {args.world_noise:g} mm 3D error, {args.pixel_noise:g} px image error, "
          f"seed {args.seed}.\n")
    print(comparison_table(camera, {
        "direct": exact["direct"].calibration, "projection": exact["projection"],
        "direct+noise": noisy["direct"].calibration, "proj.+noise": noisy["projection"]},
        digits=3))
    print()
    print(_summary("exact data", exact))
    print(_summary("noisy data", noisy))
    if args.figures:
        for path in write_figures(noisy, args.figures):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except DegenerateConfigurationError as exc:   # e.g. noise so large the geometry breaks
        sys.exit(f"calibration failed: {exc}")
