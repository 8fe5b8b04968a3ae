"""The chapter's programming project end to end (§5.2): ``python -m calibkit``.

A virtual 1 m cube with 16 + 16 control points, the chapter's virtual camera, then both methods:
the direct parameter method with its image centre from the orthocenter of the vanishing points,
refined with the estimated aspect ratio (§2.6.2), and the projection matrix method (§3).  First on
exact data, then with 3D and image noise (§5.2 c.iii).  Prints one table of every parameter
against the ground truth.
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

    from . import plotting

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


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m calibkit",
        description="Run the chapter's calibration project on the virtual cube and print every "
                    "parameter against the ground truth, for exact and for noisy data.")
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
