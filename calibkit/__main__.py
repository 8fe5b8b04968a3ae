"""The chapter's programming project end to end (§5.2): ``python -m calibkit``.

A virtual 1 m cube with 16 + 16 control points, the chapter's virtual camera, then both methods:
the direct parameter method with its image centre from the orthocenter of the vanishing points,
refined with the estimated aspect ratio (§2.6.2), and the projection matrix method (§3).  First on
exact data, then with 3D and image noise (§5.2 c.iii).  Prints one table of every parameter
against the ground truth.

Two subcommands calibrate a real camera (Zhang's method, :mod:`calibkit.planar`):

``python -m calibkit calibrate PHOTOS_DIR --pattern 9x6 --square 30``
    finds the board in every photo, calibrates, prints the intrinsics with +/- 3 sigma and the
    RMS of each view, and writes ``calibration.json`` and ``calibration.yml`` (OpenCV's
    ``FileStorage`` format) into ``--out`` (default: the current folder); ``--report DIR``
    adds the figures as PNG files.  Nothing is written unless the calibration succeeds.
``python -m calibkit board --pattern 9x6 --square 30 --out board.pdf``
    writes a board to print at exact scale, with a ruler to check the printer.
"""

from __future__ import annotations

import argparse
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
        ``direct`` (a :class:`calibkit.vanishing.CenterRefinement`) and ``projection`` (a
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


def write_report(result, photos, corners, pattern, directory):
    """The figures of a calibration as PNG files: per-view RMS, residuals, coverage,
    projection uncertainty and every detection."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .tooling import plotting

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    plotting.use_style()
    used = [c for c in corners if c is not None]
    paths = []

    def save(fig, name):
        paths.append(directory / name)
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    plotting.plot_view_rms(ax, result.view_rms, result.info["files"], overall=result.rms)
    save(fig, "view_rms.png")
    fig, ax = plt.subplots(figsize=(8, 6), layout="constrained")
    plotting.plot_residual_vectors(ax, result, used)
    save(fig, "residuals.png")
    fig, ax = plt.subplots(figsize=(8, 6), layout="constrained")
    fig.colorbar(plotting.plot_coverage(ax, used, result.image_size), ax=ax, shrink=0.8)
    save(fig, "coverage.png")
    fig, ax = plt.subplots(figsize=(8, 6), layout="constrained")
    fig.colorbar(plotting.plot_projection_uncertainty(ax, result), ax=ax, shrink=0.8)
    save(fig, "projection_uncertainty.png")
    n = len(photos.names)
    cols = min(4, n)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3 * cols, 2.4 * rows), layout="constrained",
                             squeeze=False)
    for ax, name, image, c in zip(axes.flat, photos.names, photos.images, corners, strict=False):
        plotting.draw_detection(ax, image, c, pattern, title=name)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    save(fig, "detections.png")
    return paths


def calibrate_main(argv, detector=None):
    """``python -m calibkit calibrate``: returns the exit status (0, or 1 with a message)."""
    from .beyond import photos as ph
    from .chapter.camera import DISTORTION_NAMES

    parser = argparse.ArgumentParser(
        prog="python -m calibkit calibrate",
        description="Calibrate a camera from photos of a printed chessboard (Zhang's method): "
                    "intrinsics with +/- 3 sigma, per-view RMS, calibration.json and an OpenCV "
                    "YAML file.")
    parser.add_argument("photos", metavar="PHOTOS_DIR", help="folder of photos of the board")
    parser.add_argument("--pattern", required=True,
                        help="inner corners COLSxROWS, e.g. 9x6 for a board of 10 x 7 squares")
    parser.add_argument("--square", type=float, required=True,
                        help="side of a square, in mm (measure the print)")
    parser.add_argument("--out", default=".", metavar="DIR",
                        help="where to write calibration.json and calibration.yml (default .)")
    parser.add_argument("--report", metavar="DIR", help="also write the figures as PNG files")
    parser.add_argument("--distortion", default=",".join(DISTORTION_NAMES),
                        help="distortion terms to estimate, comma-separated (default "
                             "k1,k2,p1,p2,k3; '' for none)")
    args = parser.parse_args(argv)
    try:
        pattern = ph.parse_pattern(args.pattern)
    except ValueError as error:
        parser.error(str(error))
    if not args.square > 0:
        parser.error(f"--square must be a positive length in mm; got {args.square}")
    distortion = tuple(d.strip() for d in args.distortion.split(",") if d.strip())
    try:
        photos = ph.read_photos(args.photos, progress=lambda i, n, name: _progress(
            i, n, name, "reading"))
        for name, reason in photos.skipped.items():
            print(f"skipped {name}: {reason}", file=sys.stderr)
        corners = ph.find_boards(photos.images, pattern, detector=detector, names=photos.names,
                                 progress=lambda i, n, name: _progress(i, n, name, "finding"))
        for name, c in zip(photos.names, corners, strict=True):
            if c is None:
                print(f"board not found in {name}: photo not used", file=sys.stderr)
        result = ph.calibrate_photos(photos.names, corners, pattern, args.square,
                                     photos.image_size, distortion=distortion)
    except (ValueError, FileNotFoundError) as error:     # CalibrationError is a ValueError
        print(f"calibration failed: {error}", file=sys.stderr)
        return 1
    used = result.info["files"]
    print(f"{len(used)} of {len(photos.names)} photos used, {photos.image_size[0]} x "
          f"{photos.image_size[1]} px, board {pattern[0]}x{pattern[1]} corners of "
          f"{args.square:g} mm\n")
    print(result.table(k=3))
    print("\nreprojection RMS per view (px):")
    worst = max(result.view_rms)
    for name, rms in zip(used, result.view_rms, strict=True):
        bar = "#" * int(round(30 * rms / worst))
        print(f"  {name:<24.24} {rms:7.4f}  {bar}")
    record = ph.calibration_record(result, photos.names, corners, pattern, args.square)
    paths = ph.write_outputs(args.out, record, ph.opencv_yaml(result))
    if args.report:
        paths += write_report(result, photos, corners, pattern, args.report)
    print()
    for path in paths:
        print(f"wrote {path}")
    return 0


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
