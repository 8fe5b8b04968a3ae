"""Input checks shared by the calibkit modules (private)."""

from __future__ import annotations

import numpy as np

from .errors import DegenerateConfigurationError

#: sigma3/sigma1 of the centred 3D points below which they count as coplanar (and sigma2/sigma1
#: as collinear).  A relative measure: it does not change when the units change.
FLATNESS_RTOL = 1e-3


def as_points(points, name, dim, *, min_points=1):
    """Return ``points`` as a float array of shape (N, dim), or raise a clear ValueError."""
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != dim:
        axes = "(N, 3) world points (X, Y, Z)" if dim == 3 else "(N, 2) image points (x, y)"
        raise ValueError(f"{name} must have shape {axes}; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr).all(axis=1)))
        raise ValueError(f"{name} contains non-finite values (NaN or inf) in {bad} row(s)")
    if arr.shape[0] < min_points:
        raise ValueError(
            f"{name} has {arr.shape[0]} points; at least {min_points} are needed")
    return arr


def as_pairs(world, image, *, min_points, method):
    """Check a set of 3D-2D correspondences and return them as float arrays."""
    world = as_points(world, "world", 3)
    image = as_points(image, "image", 2)
    if world.shape[0] != image.shape[0]:
        raise ValueError(
            f"world and image must hold the same number of points; got {world.shape[0]} world "
            f"and {image.shape[0]} image points")
    if world.shape[0] < min_points:
        raise ValueError(
            f"the {method} needs at least {min_points} point pairs; got {world.shape[0]}")
    return world, image


def as_vector(value, name, size):
    """Return ``value`` as a finite float vector of the given size."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},); got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; got {arr}")
    return arr


def as_matrix(value, name, shape):
    """Return ``value`` as a finite float matrix of the given shape."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}; got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def check_not_flat(world):
    """Raise DegenerateConfigurationError if the 3D points are collinear or coplanar.

    Measures the singular values of the centred points: sigma2/sigma1 for a line,
    sigma3/sigma1 for a plane (both relative, so independent of the units).
    """
    s = np.linalg.svd(world - world.mean(axis=0), compute_uv=False)
    if s[0] == 0 or s[1] / s[0] < FLATNESS_RTOL:
        ratio = 0.0 if s[0] == 0 else s[1] / s[0]
        raise DegenerateConfigurationError(
            f"the world points are collinear: sigma2/sigma1 of the centred points is "
            f"{ratio:.3g} (threshold {FLATNESS_RTOL:g}); the cube's points must span 3D",
            "sigma2/sigma1 of the centred world points", ratio, FLATNESS_RTOL)
    if s[2] / s[0] < FLATNESS_RTOL:
        raise DegenerateConfigurationError(
            f"the world points are coplanar: sigma3/sigma1 of the centred points is "
            f"{s[2] / s[0]:.3g} (threshold {FLATNESS_RTOL:g}); use control points on two "
            f"faces of the cube", "sigma3/sigma1 of the centred world points",
            s[2] / s[0], FLATNESS_RTOL)
