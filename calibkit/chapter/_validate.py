"""Input checks shared by the calibkit modules (private), and :func:`nan_where`, the helper of
the library's rule for stacks (stated in :mod:`calibkit`): one data set raises, a stack returns
NaN for the items that would.
"""

from __future__ import annotations

import warnings

import numpy as np

from .errors import DegenerateConfigurationError

#: sigma3/sigma1 of the centred 3D points below which they count as coplanar (and sigma2/sigma1
#: as collinear).  A relative measure: it does not change when the units change.
FLATNESS_RTOL = 1e-3


def as_points(points, name, dim, *, min_points=1, stack=False):
    """Return ``points`` as a float array of shape (N, dim), or raise a clear ValueError.

    ``stack=True`` also accepts leading batch axes, (..., N, dim).
    """
    arr = np.asarray(points, dtype=float)
    if (arr.ndim < 2 if stack else arr.ndim != 2) or arr.shape[-1] != dim:
        axes = "(N, 3) world points (X, Y, Z)" if dim == 3 else "(N, 2) image points (x, y)"
        raise ValueError(f"{name} must have shape {axes}; got shape {arr.shape}")
    if not np.isfinite(arr).all():
        bad = int(np.count_nonzero(~np.isfinite(arr).all(axis=-1)))
        raise ValueError(f"{name} contains non-finite values (NaN or inf) in {bad} row(s)")
    if arr.shape[-2] < min_points:
        raise ValueError(
            f"{name} has {arr.shape[-2]} points; at least {min_points} are needed")
    return arr


def as_pairs(world, image, *, min_points, method, stack=False):
    """Check a set of 3D-2D correspondences and return them as float arrays.

    ``stack=True`` also accepts stacks (..., N, 3) and (..., N, 2) whose batch axes broadcast
    (e.g. one set of world points shared by a stack of images).
    """
    world = as_points(world, "world", 3, stack=stack)
    image = as_points(image, "image", 2, stack=stack)
    if world.shape[-2] != image.shape[-2]:
        raise ValueError(
            f"world and image must hold the same number of points; got {world.shape[-2]} world "
            f"and {image.shape[-2]} image points")
    if world.shape[-2] < min_points:
        raise ValueError(
            f"the {method} needs at least {min_points} point pairs; got {world.shape[-2]}")
    if world.shape[:-2] != image.shape[:-2]:
        try:
            batch = np.broadcast_shapes(world.shape[:-2], image.shape[:-2])
        except ValueError:
            raise ValueError(f"world and image must have the same batch axes (or ones that "
                             f"broadcast); got shapes {world.shape} and {image.shape}") from None
        world = np.broadcast_to(world, batch + world.shape[-2:])
        image = np.broadcast_to(image, batch + image.shape[-2:])
    return world, image


def as_vector(value, name, size):
    """Return ``value`` as a finite float vector of the given size."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},); got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite; got {arr}")
    return arr


def as_matrix(value, name, shape):
    """Return ``value`` as a finite float matrix of the given shape."""
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}; got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite")
    return arr


def by_coordinate(points):
    """A stack of points (..., N, d) stored coordinate by coordinate (each ``points[..., k]``
    contiguous): the same values, but every elementwise step then runs along the N points
    instead of across d = 2 or 3 coordinates.  One data set, or a stack shared by broadcasting
    (never copied), is returned as it is."""
    if points.ndim <= 2 or 0 in points.strides:
        return points
    return np.ascontiguousarray(np.swapaxes(points, -1, -2)).swapaxes(-1, -2)


def check_not_flat(world, reasons=None):
    """Raise DegenerateConfigurationError if the 3D points are collinear or coplanar.

    Measures the singular values of the centred points: sigma2/sigma1 for a line,
    sigma3/sigma1 for a plane (both relative, so independent of the units).  For a stack
    (..., N, 3) nothing is raised: returns the mask of the flat items (the stack rule);
    for one set, returns False.  ``reasons`` (a stack's :func:`failure_reasons`) gets the
    message of each flat item.
    """
    centred = world - world.sum(axis=-2, keepdims=True) / world.shape[-2]
    if world.ndim > 2:
        # sigma_i^2 are the eigenvalues of the 3 x 3 scatter matrix: cheap for a whole stack
        lam_min, lam_max = _extreme_eigenvalues(np.swapaxes(centred, -1, -2) @ centred)
        flat = ~(lam_min >= FLATNESS_RTOL**2 * lam_max)
        record(reasons, flat, lambda item: _flatness_error(world[item]))
        return flat
    error = _flatness_error(world)
    if error is not None:
        raise error
    return np.False_


def _flatness_error(world):
    """The error of one set of world points (N, 3) that is collinear or coplanar, else None."""
    s = np.linalg.svd(world - world.sum(axis=-2, keepdims=True) / world.shape[-2],
                      compute_uv=False)
    if s[0] == 0 or s[1] / s[0] < FLATNESS_RTOL:
        ratio = 0.0 if s[0] == 0 else s[1] / s[0]
        return DegenerateConfigurationError(
            f"the world points are collinear: sigma2/sigma1 of the centred points is "
            f"{ratio:.3g} (threshold {FLATNESS_RTOL:g}); the cube's points must span 3D",
            "sigma2/sigma1 of the centred world points", ratio, FLATNESS_RTOL)
    if s[2] / s[0] < FLATNESS_RTOL:
        return DegenerateConfigurationError(
            f"the world points are coplanar: sigma3/sigma1 of the centred points is "
            f"{s[2] / s[0]:.3g} (threshold {FLATNESS_RTOL:g}); use control points on two "
            f"faces of the cube", "sigma3/sigma1 of the centred world points",
            s[2] / s[0], FLATNESS_RTOL)
    return None


def _extreme_eigenvalues(C):
    r"""The smallest and largest eigenvalues of a stack of symmetric 3 x 3 matrices (..., 3, 3),
    in closed form (the trigonometric solution of the characteristic cubic): no LAPACK call
    per item.  Their error is a few :math:`10^{-9}` of the largest eigenvalue at worst (two
    equal eigenvalues), far below :data:`FLATNESS_RTOL` squared."""
    q = np.trace(C, axis1=-2, axis2=-1) / 3
    D = C - q[..., None, None] * np.eye(3)
    p = np.sqrt((D * D).sum(axis=(-2, -1)) / 6)
    with np.errstate(divide="ignore", invalid="ignore"):         # p = 0: all three equal
        a, b, c = D[..., 0, 0], D[..., 1, 1], D[..., 2, 2]
        d, e, f = D[..., 0, 1], D[..., 1, 2], D[..., 0, 2]
        r = (a * (b * c - e * e) - d * (d * c - e * f) + f * (d * e - b * f)) / (2 * p**3)
    phi = np.arccos(np.clip(np.nan_to_num(r), -1.0, 1.0)) / 3
    return q + 2 * p * np.cos(phi + 2 * np.pi / 3), q + 2 * p * np.cos(phi)


def failure_reasons(shape):
    """The reasons of a stack's items, all empty: an object array of strings of the stack's
    shape, filled in by :func:`record` as the steps find items that fail."""
    return np.full(shape, "", dtype=object)


def record(reasons, bad, error):
    """Keep, for each item of a stack where ``bad`` is True and that has no reason yet, the
    message a single data set would have raised there: ``str(error(item))``.

    The first failing step names an item's failure, as it would stop one data set.  ``error``
    is called only for those items (few), with each item's index; it returns the exception (or
    a message) that the one-set code raises.  ``reasons`` None (nobody asked) records nothing.
    """
    if reasons is None or np.ndim(bad) == 0 or not bad.any():
        return
    for item in zip(*np.nonzero(bad & (reasons == "")), strict=True):
        found = error(item)
        reasons[item] = "" if found is None else str(found)


def one_set_error(calibrate, *args):
    """The error that ``calibrate(*args)`` raises on one data set (its warnings silenced): the
    reason of a stack item that no step has named.  A stack item can fail where its one-set
    call, rounding a little differently, does not; the reason then says so."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            calibrate(*args)
    except ValueError as error:
        return error
    return ("the stacked computation failed for this item, although its single data set "
            "calibrates (a rounding difference at a threshold)")


def nan_where(bad, values):
    r"""The library's rule for stacks: the items of ``values`` where ``bad`` is True become NaN.

    ``bad`` has the stack's shape (...,); ``values`` has it followed by the item's own axes.
    For one data set (``bad`` a 0-d array) the step has raised already, so ``values`` is
    returned unchanged.
    """
    bad = np.asarray(bad)
    if bad.ndim == 0 or not bad.any():
        return values
    values = np.array(values, dtype=float)
    values[bad] = np.nan
    return values
