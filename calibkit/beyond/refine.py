r"""Nonlinear refinement: minimise the reprojection error over every camera parameter.

The linear methods of the chapter (§2, §3) minimise an *algebraic* error (eq. 6, eq. 33), not the
distance between the measured image points and the points the camera predicts.  Refinement
starts from a linear estimate and minimises the geometric error itself,

.. math::
    E(p) = \sum_i \| x_i - \pi(p; P_i) \|^2,

with :math:`\pi` the chapter's projection, eq. (1), extended by OpenCV's radial distortion:

.. math::
    a = X/Z,\quad b = Y/Z,\quad r^2 = a^2 + b^2,\quad d = 1 + k_1 r^2 + k_2 r^4,\\
    x_{im} = o_x - f_x\, a\, d, \qquad y_{im} = o_y - f_y\, b\, d,

:math:`(X, Y, Z) = R P_w + T`.  Under Gaussian image noise this least-squares estimate is the
maximum-likelihood one, and it is what ``cv2.calibrateCamera`` computes (see
:mod:`calibkit.chapter.camera` for the mapping between the two frames).  The model itself,
:func:`project_with_jacobian`, also carries the rest of OpenCV's five terms (a third radial
:math:`k_3 r^6` in :math:`d`, tangential :math:`p_1, p_2`) for Zhang's planar method
(:mod:`calibkit.beyond.planar`); :func:`refine` estimates the radial ones.

Parameters
----------
The parameter vector is ``p = (fx, fy, ox, oy, w1, w2, w3, Tx, Ty, Tz[, k1[, k2]])``: the ten
parameters of the chapter (§1.2) plus ``radial`` distortion terms.  The rotation is a *rotation
vector* ``w`` relative to a reference rotation :math:`R_0`:

.. math:: R(w) = \exp([w]_\times)\, R_0,

so ``w = 0`` is the starting rotation, ``w`` is small near the solution, and there are no gimbal
locks (unlike the angles ``alpha, beta, gamma``).  ``w`` is a small turn about the *camera's*
axes.  Its Jacobian is exact for any ``w``:
:math:`\partial (R(w) q) / \partial w = -[R(w) q]_\times J_l(w)` with the left Jacobian of SO(3)

.. math::
    J_l(w) = I + \frac{1 - \cos\theta}{\theta^2}[w]_\times
             + \frac{\theta - \sin\theta}{\theta^3}[w]_\times^2, \qquad \theta = \|w\|.

Functions
---------
One implementation, in three layers that other models can reuse:

- :func:`project_with_jacobian`: the model, the pixels of a stack of cameras and their
  Jacobian with respect to ``(fx, fy, ox, oy, w, T)`` and any of OpenCV's ``k1, k2, p1, p2,
  k3`` (the residual and the analytic Jacobian);
- :func:`levenberg_marquardt`: the solver, on a stack of least-squares problems given as
  callbacks (evaluate the residuals and Jacobian; take a step);
- :func:`refine_batch` (a stack of data sets, one camera each) and :func:`refine` (one data
  set: ``refine_batch`` on a stack of one, returning a :class:`calibkit.Calibration`).

:func:`reprojection_jacobian` and :func:`reprojection_residuals` give the pieces for one camera
(for teaching and for :mod:`calibkit.beyond.uncertainty`).

Why one solver, and this one
----------------------------
Until December 2026 :func:`refine` ran ``scipy.optimize.least_squares`` (MINPACK) followed by
Gauss-Newton polishing, beside this batched Levenberg-Marquardt for the Monte Carlo studies.
Measured on the real data of notebook 08 (Heikkilä's target and Willson's Tsai data, radial
0, 1 and 2, from the projection and the direct method's estimates), both reach
``cv2.calibrateCamera``'s minimum: the RMS to 1e-13 (relative) and every parameter to 5e-8.
The batched solver is also faster on one data set (about 14 ms against 21 ms for the 32-point
cube, the scipy path paying for its polishing) and by far on many (0.7 ms a trial for 200 at
once), so it is the one kept.

Zhang's planar method (:mod:`calibkit.beyond.planar`) drove ``least_squares`` too, three times (the
homography per view, the joint refinement of the intrinsics, OpenCV's distortion and every pose,
then Gauss-Newton polishing, and the pose of one more view), with its own copy of the model.
It now runs on these two layers: the joint refinement is one problem whose stack is the board
points, each with its view's pose.  On the same corners as ``cv2.calibrateCamera`` (OpenCV's
13 left and 13 right photos and Zhang's five views, five choices of free distortion terms
each) it reaches the same minimum as before without any polishing: the RMS to 2e-14
(relative), the intrinsics and distortion terms to 2e-9 (1e-8 and 8e-8 with all five terms on
the right photos and on Zhang's, as before), the standard errors to 6e-8 of
``calibrateCameraExtended``'s, in 8 to 30 iterations; ``calibrate_planar`` takes about 48 ms
instead of 119 ms on the 13 left views (all five terms, one BLAS thread).

References
----------
.. [1] R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., §4.2
       (geometric error) and appendix A6 (Levenberg-Marquardt).
.. [2] J. Solà, J. Deray, D. Atchuthan, "A micro Lie theory for state estimation in robotics",
       2018 (the left Jacobian of SO(3), eq. 145).
.. [3] OpenCV, ``calibrateCamera`` and ``projectPoints``: the distortion model.
"""

from __future__ import annotations

import numbers

import numpy as np
from scipy.spatial.transform import Rotation

from ..chapter._validate import as_pairs, check_not_flat
from ..chapter.camera import DISTORTION_NAMES, Camera
from ..chapter.errors import CalibrationError
from ..chapter.projection import calibrate_projection, check_handedness
from ..chapter.result import Calibration

__all__ = ["PARAMETER_NAMES", "MIN_POINTS", "parameter_names", "refine", "refine_batch",
           "levenberg_marquardt", "project_with_jacobian",
           "reprojection_jacobian", "reprojection_residuals", "left_jacobian",
           "batched_projection_start"]

#: Every parameter :func:`refine` can estimate, in the order of the parameter vector.
PARAMETER_NAMES = ("fx", "fy", "ox", "oy", "w1", "w2", "w3", "Tx", "Ty", "Tz", "k1", "k2")

#: Unit of each parameter (the rotation vector ``w`` is in radians).
PARAMETER_UNITS = {"fx": "px", "fy": "px", "ox": "px", "oy": "px", "w1": "rad", "w2": "rad",
                   "w3": "rad", "Tx": "mm", "Ty": "mm", "Tz": "mm", "k1": "", "k2": ""}

#: Relative size of the rounding noise in a computed cost (a sum of 2N squares).
_ROUNDING = 1e-13

#: Refinement needs at least this many point pairs (2N equations >= the 12 unknowns of radial=2).
MIN_POINTS = 6


# --------------------------------------------------------------------------------- checking


def _check_radial(radial):
    if isinstance(radial, bool) or not isinstance(radial, numbers.Integral) \
            or radial not in (0, 1, 2):
        raise ValueError(f"radial must be 0, 1 or 2 (the number of radial distortion terms "
                         f"k1, k2 to estimate); got {radial!r}")
    return int(radial)


def parameter_names(radial=0):
    """Names of the refined parameters: the ten of the chapter, then ``k1`` (and ``k2``).

    Parameters
    ----------
    radial : {0, 1, 2}

    Returns
    -------
    tuple of str
    """
    return PARAMETER_NAMES[:10 + _check_radial(radial)]


def _start_camera(calibration):
    if isinstance(calibration, Calibration):
        return calibration.camera, calibration.method
    if isinstance(calibration, Camera):
        return calibration, "camera"
    raise TypeError(f"calibration must be a calibkit Calibration (e.g. from calibrate_direct or "
                    f"calibrate_projection) or a Camera to start from; got "
                    f"{type(calibration).__name__}")


# ------------------------------------------------------------------------- rotation helpers


def _skew(v):
    """Cross-product matrices ``[v]_x`` of vectors ``v`` (..., 3) -> (..., 3, 3)."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., 0, 1], out[..., 0, 2] = -v[..., 2], v[..., 1]
    out[..., 1, 0], out[..., 1, 2] = v[..., 2], -v[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -v[..., 1], v[..., 0]
    return out


def left_jacobian(w):
    r"""The left Jacobian :math:`J_l(w)` of SO(3) (module notes), for one or many ``w`` (..., 3).

    :math:`\exp([w + \delta]_\times) \approx \exp([J_l(w)\delta]_\times) \exp([w]_\times)`, so a
    change :math:`\delta` of the rotation vector turns the rotation by :math:`J_l(w) \delta`.
    Near :math:`\theta = 0` the series :math:`I + [w]_\times/2 + [w]_\times^2/6` is used.
    """
    w = np.asarray(w, dtype=float)
    theta = np.linalg.norm(w, axis=-1)[..., None, None]
    K = _skew(w)
    small = theta < 1e-5
    t = np.where(small, 1.0, theta)
    a = np.where(small, 0.5 - theta**2 / 24, (1 - np.cos(t)) / t**2)
    b = np.where(small, 1 / 6 - theta**2 / 120, (t - np.sin(t)) / t**3)
    return np.eye(3) + a * K + b * (K @ K)


def _exp(w):
    """Rotation matrices of rotation vectors (..., 3)."""
    w = np.asarray(w, dtype=float)
    return Rotation.from_rotvec(w.reshape(-1, 3)).as_matrix().reshape(w.shape[:-1] + (3, 3))


# ------------------------------------------------------------------------- the model itself


def _distortion_columns(radial):
    """The distortion terms whose Jacobian columns :func:`project_with_jacobian` appends."""
    if isinstance(radial, numbers.Integral):            # bool included: _check_radial says no
        return DISTORTION_NAMES[:_check_radial(radial)]
    columns = (radial,) if isinstance(radial, str) else radial
    if not isinstance(columns, tuple | list) or any(c not in DISTORTION_NAMES for c in columns) \
            or len(set(columns)) != len(columns):
        raise ValueError(f"the distortion columns must be 0, 1 or 2 (the first radial terms) "
                         f"or distinct names among {DISTORTION_NAMES}; got {radial!r}")
    return tuple(columns)


def project_with_jacobian(fx, fy, ox, oy, R, T, k1, k2, world, radial, jacobian=True, *,
                          p1=None, p2=None, k3=None):
    r"""The model of the refinement: pixels of a stack of cameras and their Jacobian.

    All camera arguments carry a leading batch axis B (scalars per trial as (B,), R (B, 3, 3),
    T (B, 3)); ``world`` is (N, 3) or (B, N, 3).  Returns pixels (B, N, 2) and, if asked, the
    Jacobian (B, N, 2, 10 + c) of the pixels with respect to ``(fx, fy, ox, oy, w, T)`` and
    ``c`` distortion terms, where ``w`` is a *left* perturbation ``R -> exp([w]_x) R`` at
    ``w = 0``.  Also returns the depths Z (B, N).

    With :math:`a = X/Z`, :math:`b = Y/Z` in the chapter's frame and :math:`r^2 = a^2 + b^2`,

    .. math::
        d = 1 + k_1 r^2 + k_2 r^4 + k_3 r^6, \quad
        t_a = 2 p_1 a b + p_2 (r^2 + 2 a^2), \quad t_b = p_1 (r^2 + 2 b^2) + 2 p_2 a b, \\
        x_{im} = o_x - f_x a\, d + f_x t_a, \qquad y_{im} = o_y - f_y b\, d + f_y t_b .

    This is OpenCV's model with OpenCV's coefficients: its normalised coordinates are
    :math:`(-a, -b)` (the half turn ``D`` of :mod:`calibkit.chapter.camera`), the radial part is
    odd in
    them and changes sign with them, the tangential part is even and does not, hence its plus.

    Parameters
    ----------
    fx, fy, ox, oy, k1, k2 : (B,) ndarray
    R : (B, 3, 3) ndarray
    T : (B, 3) ndarray
    world : (N, 3) or (B, N, 3) ndarray
    radial : int or sequence of str
        The distortion columns: ``0, 1, 2`` for the first radial terms ``k1[, k2]`` (as
        :func:`refine`), or names among ``("k1", "k2", "p1", "p2", "k3")`` in the order wanted.
    jacobian : bool
        Whether to compute the Jacobian (else ``None`` is returned in its place).
    p1, p2, k3 : (B,) ndarray, optional
        The other terms of OpenCV's five; ``None`` is 0.
    """
    columns = _distortion_columns(radial)
    zero = np.zeros(len(fx))
    p1, p2, k3 = (zero if v is None else v for v in (p1, p2, k3))
    q = np.einsum("bij,nj->bni" if world.ndim == 2 else "bij,bnj->bni", R, world)  # R P_w
    P = q + T[:, None, :]
    X, Y, Z = P[..., 0], P[..., 1], P[..., 2]
    a, b = X / Z, Y / Z
    r2 = a * a + b * b
    k1_, k2_, k3_, p1_, p2_ = (v[:, None] for v in (k1, k2, k3, p1, p2))
    d = 1 + r2 * (k1_ + r2 * (k2_ + r2 * k3_))            # radial factor
    ta = 2 * p1_ * a * b + p2_ * (r2 + 2 * a * a)         # tangential terms
    tb = p1_ * (r2 + 2 * b * b) + 2 * p2_ * a * b
    fx_, fy_ = fx[:, None], fy[:, None]
    pix = np.stack([ox[:, None] - fx_ * a * d + fx_ * ta,
                    oy[:, None] - fy_ * b * d + fy_ * tb], axis=-1)
    if not jacobian:
        return pix, None, Z
    B, N = Z.shape
    J = np.zeros((B, N, 2, 10 + len(columns)))
    J[..., 0, 0] = -a * d + ta
    J[..., 1, 1] = -b * d + tb
    J[..., 0, 2] = 1.0
    J[..., 1, 3] = 1.0
    # pixels with respect to (a, b)
    dd = 2 * (k1_ + r2 * (2 * k2_ + 3 * k3_ * r2))        # d(d)/d(r2) * 2
    du_da = -fx_ * (d + a * a * dd) + fx_ * (2 * p1_ * b + 6 * p2_ * a)
    du_db = -fx_ * a * b * dd + fx_ * (2 * p1_ * a + 2 * p2_ * b)
    dv_da = -fy_ * a * b * dd + fy_ * (2 * p1_ * a + 2 * p2_ * b)
    dv_db = -fy_ * (d + b * b * dd) + fy_ * (6 * p1_ * b + 2 * p2_ * a)
    # (a, b) with respect to P = (X, Y, Z)
    iz = 1 / Z
    dP = np.zeros((B, N, 2, 3))                          # d(u, v)/dP
    dP[..., 0, 0] = du_da * iz
    dP[..., 0, 1] = du_db * iz
    dP[..., 0, 2] = -(du_da * a + du_db * b) * iz
    dP[..., 1, 0] = dv_da * iz
    dP[..., 1, 1] = dv_db * iz
    dP[..., 1, 2] = -(dv_da * a + dv_db * b) * iz
    # P with respect to w (left perturbation at w = 0): -[R P_w]_x
    # -dP [q]_x = q x dP (row by row), written out
    q0, q1, q2 = q[..., 0, None], q[..., 1, None], q[..., 2, None]
    d0, d1, d2 = dP[..., 0], dP[..., 1], dP[..., 2]
    J[..., 4] = q1 * d2 - q2 * d1
    J[..., 5] = q2 * d0 - q0 * d2
    J[..., 6] = q0 * d1 - q1 * d0
    J[..., 7:10] = dP
    # pixels with respect to each distortion term: (d x_im, d y_im)
    terms = {"k1": (-fx_ * a * r2, -fy_ * b * r2),
             "k2": (-fx_ * a * r2 * r2, -fy_ * b * r2 * r2),
             "k3": (-fx_ * a * r2 * r2 * r2, -fy_ * b * r2 * r2 * r2),
             "p1": (fx_ * 2 * a * b, fy_ * (r2 + 2 * b * b)),
             "p2": (fx_ * (r2 + 2 * a * a), fy_ * 2 * a * b)}
    for k, name in enumerate(columns):
        J[..., 0, 10 + k], J[..., 1, 10 + k] = terms[name]
    return pix, J, Z


def _camera_arrays(camera):
    """One camera as the batched arrays :func:`project_with_jacobian` takes (B = 1): the
    positional ones, then ``p1, p2, k3`` as keywords."""
    one = lambda v: np.array([float(v)])  # noqa: E731
    return ((one(camera.fx), one(camera.fy), one(camera.ox), one(camera.oy), camera.R[None],
             camera.T[None], one(camera.k1), one(camera.k2)),
            dict(p1=one(camera.p1), p2=one(camera.p2), k3=one(camera.k3)))


def reprojection_residuals(camera, world, image):
    r"""Measured minus predicted image points, flattened to :math:`(x_1, y_1, x_2, \dots)`.

    Parameters
    ----------
    camera : Camera
    world : (N, 3) array_like
    image : (N, 2) array_like

    Returns
    -------
    (2N,) ndarray
        ``image - camera.project(world)``, row by row; its squared norm divided by N is the
        squared reprojection RMS.
    """
    world, image = as_pairs(world, image, min_points=1, method="reprojection")
    return (image - camera.project(world)).ravel()


def reprojection_jacobian(camera, world, radial=0):
    r"""Jacobian of the predicted image points with respect to the parameters, at ``camera``.

    Rows are :math:`(x_1, y_1, x_2, y_2, \dots)`, columns :func:`parameter_names` ``(radial)``;
    the rotation columns are a small turn ``w`` about the camera's axes at ``w = 0``,
    :math:`R \to \exp([w]_\times) R`, so :math:`\partial P / \partial w = -[R P_w]_\times`.
    Row :math:`2i` holds, for instance (no distortion),
    :math:`\partial x_i / \partial f_x = -X_i/Z_i` and :math:`\partial x_i / \partial o_x = 1`.

    Parameters
    ----------
    camera : Camera
        Where to evaluate it; all its distortion terms (``k1, k2, p1, p2, k3``) are used in
        the model whatever ``radial`` is.
    world : (N, 3) array_like
    radial : {0, 1, 2}
        How many distortion columns (``k1``, ``k2``) to include.

    Returns
    -------
    (2N, 10 + radial) ndarray
        Derivatives of the *predicted* points (the residual ``image - predicted`` has the
        opposite sign).
    """
    radial = _check_radial(radial)
    from ..chapter._validate import as_points
    world = as_points(world, "world", 3)
    args, others = _camera_arrays(camera)
    _, J, Z = project_with_jacobian(*args, world, radial, **others)
    if np.any(Z <= 0):
        raise ValueError(f"{int(np.sum(Z <= 0))} of {Z.size} points are not in front of the "
                         f"camera (Z <= 0); the Jacobian is undefined there")
    return J[0].reshape(2 * len(world), 10 + radial)


# ------------------------------------------------------------------------------ refinement


def _unpack(x, R0, k_fixed, radial):
    """The camera of a parameter vector ``x`` of the module notes: the rotation vector relative
    to ``R0``, ``k_fixed`` for the distortion terms that are not in ``x``."""
    fx, fy, ox, oy = x[:4]
    R = _exp(x[4:7]) @ R0
    T = x[7:10]
    k1 = x[10] if radial >= 1 else k_fixed[0]
    k2 = x[11] if radial >= 2 else k_fixed[1]
    return fx, fy, ox, oy, R, T, k1, k2


def refine(calibration, world, image, radial=0, *, max_iterations=200, xtol=1e-10):
    r"""Refine a calibration by minimising the reprojection error (nonlinear least squares).

    Minimises :math:`\sum_i \|x_i - \pi(p; P_i)\|^2` over ``fx, fy, ox, oy``, the rotation
    (a rotation vector relative to the starting ``R``), ``T`` and ``radial`` distortion terms,
    by the library's Levenberg-Marquardt (:func:`refine_batch` on a stack of one data set) with
    the analytic Jacobian of :func:`reprojection_jacobian`.  It reaches the same minimum as
    ``cv2.calibrateCamera`` with
    ``CALIB_USE_INTRINSIC_GUESS | CALIB_ZERO_TANGENT_DIST | CALIB_FIX_K3`` (plus ``CALIB_FIX_K2``
    for ``radial=1``, and ``CALIB_FIX_K1 | CALIB_FIX_K2`` for ``radial=0``).

    Parameters
    ----------
    calibration : Calibration or Camera
        The starting estimate, e.g. from :func:`calibkit.calibrate_projection` or
        :func:`calibkit.calibrate_direct`.
    world : (N, 3) array_like
        At least 6 non-coplanar control points (mm).
    image : (N, 2) array_like
        Their measured images (pixels).
    radial : {0, 1, 2}
        Number of radial distortion terms to estimate: none (the chapter's pinhole model),
        ``k1``, or ``k1, k2``.  Terms that are not estimated keep the starting camera's values
        (0 for a linear start), as OpenCV's ``CALIB_FIX_K*`` flags do; so do a starting
        camera's ``p1, p2, k3``, which are in the model but never estimated here
        (``CALIB_FIX_TANGENT_DIST | CALIB_FIX_K3``; :func:`calibkit.calibrate_planar` estimates
        all five).
    max_iterations : int
        Largest number of Levenberg-Marquardt iterations.
    xtol : float
        Termination tolerance on the step (see :func:`refine_batch`).

    Returns
    -------
    Calibration
        ``method="refined"``; ``rms`` and ``residuals`` (measured minus predicted) at the
        minimum.  ``singular_values`` are those of the Jacobian at the minimum with each column
        scaled to unit length (so they do not depend on the units of the parameters), and
        ``condition_number`` is :math:`\sigma_1/\sigma_p` of it: large values mean strongly
        correlated parameters.  ``info`` holds ``parameter_names``, ``parameters`` (the values;
        the rotation vector is 0 because the Jacobian is taken about the final ``R``),
        ``jacobian`` ((2N, p), derivatives of the predicted points, for
        :mod:`calibkit.beyond.uncertainty`), ``radial``, ``start`` (the starting method),
        ``start_rms``, ``nfev`` (evaluations of the residuals and the Jacobian, one per iteration
        and one at the start), ``iterations``, ``cost`` (half the sum of squares), ``status``
        (1: converged, the only value returned, since a refinement that does not converge
        raises) and ``message``.

    Raises
    ------
    TypeError
        If ``calibration`` is neither a Calibration nor a Camera.
    ValueError
        Bad shapes, mismatched counts, non-finite values, fewer than 6 points, ``radial`` not in
        {0, 1, 2}, or control points behind the starting camera.
    DegenerateConfigurationError
        Coplanar or collinear control points (one view of a plane does not determine the ten
        parameters).
    MirrorImageError
        If the data are a mirror image of a camera's view (a left-handed world frame, or
        flipped or swapped image axes), which no camera with a proper rotation fits: checked
        with the linear estimate of M (:func:`calibkit.chapter.projection.check_handedness`) before
        the optimisation, whatever the start.
    CalibrationError
        If the iteration has not converged after ``max_iterations``.  (It never ends with
        points behind the camera or a non-positive focal length: a step there is refused.)

    Examples
    --------
    >>> import calibkit as ck
    >>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
    >>> image = cam.project(cube.points)
    >>> start = ck.calibrate_direct(cube.points, image, (250.0, 260.0))   # a wrong centre
    >>> refined = ck.refine(start, cube.points, image)
    >>> bool(refined.rms < 1e-6), round(refined.camera.ox, 3)
    (True, 256.0)
    >>> flat = cube.points * [1.0, 1.0, 0.0]                # one plane: no cube any more
    >>> ck.refine(start, flat, cam.project(flat))
    Traceback (most recent call last):
        ...
    calibkit.chapter.errors.DegenerateConfigurationError: the world points are coplanar: ...
    """
    camera0, start_method = _start_camera(calibration)
    radial = _check_radial(radial)
    world, image = as_pairs(world, image, min_points=MIN_POINTS, method="refinement")
    check_not_flat(world)
    check_handedness(world, image)
    depths = camera0.depths(world)
    if np.any(depths <= 0):
        raise ValueError(f"{int(np.sum(depths <= 0))} of {len(world)} control points are behind "
                         f"the starting camera (Z <= 0); start from a calibration of these data")
    # one data set is the batch of one
    out = refine_batch(camera0, world, image[None], radial, max_iterations=max_iterations,
                       xtol=xtol)
    if not out["converged"][0]:
        raise CalibrationError(f"the refinement did not converge in {max_iterations} "
                               f"iterations; start from a better estimate or allow more")
    camera = Camera(*(out[k][0] for k in ("fx", "fy", "ox", "oy", "R", "T", *DISTORTION_NAMES)))
    iterations = int(out["iterations"][0])
    return _calibration(camera, world, image, radial, start=start_method,
                        start_rms=_rms(image - camera0.project(world)), nfev=iterations + 1,
                        iterations=iterations, cost=float(out["rms"][0] ** 2 * len(world) / 2),
                        status=1, message=f"converged in {iterations} iterations")


def _rms(residuals):
    return float(np.sqrt(np.mean(np.sum(residuals**2, axis=-1))))


def _calibration(camera, world, image, radial, **info):
    """A ``method="refined"`` Calibration with the Jacobian at ``camera`` in its info."""
    J = reprojection_jacobian(camera, world, radial)
    norms = np.linalg.norm(J, axis=0)
    s = np.linalg.svd(J / np.where(norms > 0, norms, 1.0), compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    residuals = image - camera.project(world)
    names = parameter_names(radial)
    values = np.array([camera.fx, camera.fy, camera.ox, camera.oy, 0.0, 0.0, 0.0, *camera.T,
                       camera.k1, camera.k2][:len(names)])
    from types import MappingProxyType
    return Calibration(camera=camera, rms=_rms(residuals), residuals=residuals,
                       singular_values=s, condition_number=cond, method="refined",
                       info=MappingProxyType(dict(parameter_names=names, parameters=values,
                                                  jacobian=J, radial=radial, **info)))


# ---------------------------------------------------------------------- batched refinement


def _as_images(images):
    images = np.asarray(images, dtype=float)
    if images.ndim != 3 or images.shape[2] != 2:
        raise ValueError(f"images must have shape (trials, N, 2): one (N, 2) set of image points "
                         f"(x, y) per trial; got shape {images.shape}")
    if not np.all(np.isfinite(images)):
        bad = int(np.count_nonzero(~np.isfinite(images).all(axis=(1, 2))))
        raise ValueError(f"images contains non-finite values (NaN or inf) in {bad} trial(s)")
    return images


def _as_world(world, trials, n):
    world = np.asarray(world, dtype=float)
    if world.shape not in ((n, 3), (trials, n, 3)):
        raise ValueError(f"world must have shape (N, 3) (shared by every trial) or "
                         f"(trials, N, 3) = ({trials}, {n}, 3) to match images; got shape "
                         f"{world.shape}")
    if not np.all(np.isfinite(world)):
        raise ValueError("world contains non-finite values (NaN or inf)")
    return world


_BATCH_KEYS = ("fx", "fy", "ox", "oy", "R", "T")


def _start_arrays(start, trials, world, images):
    """Stacked starting parameters from Cameras, Calibrations or a dict of arrays."""
    if start is None:
        start = batched_projection_start(world, images)
    if isinstance(start, Camera | Calibration):
        start = [start] * trials
    if isinstance(start, dict):
        missing = [k for k in _BATCH_KEYS if k not in start]
        if missing:
            raise ValueError(f"cameras_or_params is a dict but lacks {missing}; it needs stacked "
                             f"fx, fy, ox, oy (trials,), R (trials, 3, 3), T (trials, 3) and "
                             f"optionally k1, k2, p1, p2, k3 (trials,)")
        out = {}
        for key, shape in (("fx", (trials,)), ("fy", (trials,)), ("ox", (trials,)),
                           ("oy", (trials,)), ("R", (trials, 3, 3)), ("T", (trials, 3)),
                           *((k, (trials,)) for k in DISTORTION_NAMES)):
            value = np.asarray(start.get(key, np.zeros(trials)), dtype=float)
            if value.shape != shape:
                raise ValueError(f"cameras_or_params[{key!r}] must have shape {shape} (one per "
                                 f"trial); got shape {value.shape}")
            if not np.all(np.isfinite(value)):
                raise ValueError(f"cameras_or_params[{key!r}] contains non-finite values")
            out[key] = value.copy()
        err = np.abs(np.einsum("bji,bjk->bik", out["R"], out["R"]) - np.eye(3)).max(axis=(1, 2))
        if np.any(err > 1e-6) or np.any(np.linalg.det(out["R"]) < 0):
            bad = int(np.flatnonzero((err > 1e-6) | (np.linalg.det(out["R"]) < 0))[0])
            raise ValueError(f"cameras_or_params['R'][{bad}] is not a proper rotation matrix")
        if np.any(out["fx"] <= 0) or np.any(out["fy"] <= 0):
            raise ValueError("cameras_or_params: fx and fy must be positive in every trial")
        return out
    try:
        cams = [_start_camera(c)[0] for c in start]
    except TypeError as error:
        raise TypeError(f"cameras_or_params must be a Camera, a sequence of Cameras or "
                        f"Calibrations (one per trial), a dict of stacked arrays, or None; "
                        f"{error}") from None
    if len(cams) != trials:
        raise ValueError(f"cameras_or_params holds {len(cams)} cameras; images has {trials} "
                         f"trials")
    return {"fx": np.array([c.fx for c in cams]), "fy": np.array([c.fy for c in cams]),
            "ox": np.array([c.ox for c in cams]), "oy": np.array([c.oy for c in cams]),
            "R": np.array([c.R for c in cams]), "T": np.array([c.T for c in cams]),
            **{k: np.array([getattr(c, k) for c in cams]) for k in DISTORTION_NAMES}}


def _batch_residuals(s, world, images, radial, jacobian):
    pix, J, Z = project_with_jacobian(s["fx"], s["fy"], s["ox"], s["oy"], s["R"], s["T"],
                                      s["k1"], s["k2"], world, radial, jacobian,
                                      p1=s["p1"], p2=s["p2"], k3=s["k3"])
    r = pix - images
    bad = np.any(Z <= 0, axis=1)
    return r, J, bad


def _step(s, delta, radial):
    new = {k: v.copy() for k, v in s.items()}
    new["fx"] = s["fx"] + delta[:, 0]
    new["fy"] = s["fy"] + delta[:, 1]
    new["ox"] = s["ox"] + delta[:, 2]
    new["oy"] = s["oy"] + delta[:, 3]
    new["R"] = _exp(delta[:, 4:7]) @ s["R"]
    new["T"] = s["T"] + delta[:, 7:10]
    if radial >= 1:
        new["k1"] = s["k1"] + delta[:, 10]
    if radial >= 2:
        new["k2"] = s["k2"] + delta[:, 11]
    return new


def refine_batch(cameras_or_params, world, images, radial=0, *, max_iterations=100,
                 xtol=1e-10):
    r"""Refine many calibrations at once: Levenberg-Marquardt on stacked arrays.

    The minimisation of :func:`refine` (which is this function on a stack of one), for
    ``trials`` data sets at a time with no Python loop over the trials: the model of
    :func:`project_with_jacobian` driven by :func:`levenberg_marquardt`.  The rotation is
    re-linearised at every step (:math:`R \leftarrow \exp([\delta_w]_\times) R`).

    Parameters
    ----------
    cameras_or_params : Camera, Calibration, sequence of them, dict, or None
        Starting estimates: one per trial (a sequence, or a dict of stacked arrays ``fx, fy, ox,
        oy`` (trials,), ``R`` (trials, 3, 3), ``T`` (trials, 3), optionally ``k1, k2, p1, p2,
        k3`` -- e.g. the output of this function), one shared by all trials, or ``None`` for the
        projection matrix method of every trial (:func:`batched_projection_start`).
    world : (N, 3) or (trials, N, 3) array_like
        Control points, shared by all trials or one set per trial.
    images : (trials, N, 2) array_like
        Measured image points of each trial.
    radial : {0, 1, 2}
        Distortion terms to estimate, as for :func:`refine` (others keep the starting values).
    max_iterations : int
        Largest number of LM iterations.
    xtol : float
        Termination tolerance (see above).

    Returns
    -------
    dict
        Stacked results: ``fx, fy, ox, oy, k1, k2, p1, p2, k3, rms`` (trials,), ``R``
        (trials, 3, 3), ``T`` (trials, 3), ``converged`` (trials,) bool, ``iterations``
        (trials,) int.

    Raises
    ------
    ValueError
        Bad shapes, non-finite values, fewer than 6 points, ``radial`` not in {0, 1, 2}, a
        starting ``R`` that is not a rotation, or control points behind a starting camera.
    """
    radial = _check_radial(radial)
    images = _as_images(images)
    trials, n = images.shape[:2]
    if n < MIN_POINTS:
        raise ValueError(f"the refinement needs at least {MIN_POINTS} point pairs; images has "
                         f"{n} per trial")
    world = _as_world(world, trials, n)
    start = _start_arrays(cameras_or_params, trials, world, images)
    _, _, bad = _batch_residuals(start, world, images, radial, False)
    if np.any(bad):
        raise ValueError(f"control points are behind the starting camera (Z <= 0) in "
                         f"{int(bad.sum())} of {trials} trial(s), first trial "
                         f"{int(np.flatnonzero(bad)[0])}")

    def evaluate(state, items):
        r, J, bad = _batch_residuals(state, world if world.ndim == 2 else world[items],
                                     images[items], radial, True)
        bad |= ~(state["fx"] > 0) | ~(state["fy"] > 0)
        return r.reshape(len(items), -1), J.reshape(len(items), 2 * n, -1), bad

    def scaled_values(state):
        return np.column_stack([state["fx"], state["fy"], state["ox"], state["oy"],
                                np.zeros((len(state["fx"]), 3)), state["T"], state["k1"],
                                state["k2"]])[:, :10 + radial]

    out, cost, converged, iterations = levenberg_marquardt(
        start, evaluate, lambda state, delta: _step(state, delta, radial), scaled_values,
        max_iterations=max_iterations, xtol=xtol)
    out["rms"] = np.sqrt(cost / n)
    out["converged"] = converged
    out["iterations"] = iterations
    return out


def levenberg_marquardt(state, evaluate, update, values, *, max_iterations=100, xtol=1e-10):
    r"""Levenberg-Marquardt on a stack of least-squares problems, each with its own damping.

    The solver of :func:`refine_batch` (and so of :func:`refine`), written for any model whose
    parameters are stacked arrays: the Jacobians of all items are one (B, m, p) array, the
    normal equations :math:`(J^T J + \lambda\, \mathrm{diag}(J^T J))\, \delta = -J^T r` are
    solved for all items by one batched ``numpy.linalg.solve``, and each item keeps its own
    damping :math:`\lambda` (divided by 10 after a successful step, multiplied by 10 after a
    refused one).  Once the decrease the linear model predicts is below the rounding of the
    cost, steps are taken unless the cost grows beyond rounding (they are then Gauss-Newton
    steps, which follow the gradient to the stationary point).  An item stops when an accepted
    step is below ``xtol`` relative to its parameters, each scaled by the norm of its Jacobian
    column (MINPACK's scaling).

    Parameters
    ----------
    state : dict of ndarray
        The starting parameters, every array with a leading axis of B items.
    evaluate : callable
        ``evaluate(state, items) -> (r, J, bad)`` for the sub-stack ``state`` of the items
        ``items`` (indices into the full stack): residuals (b, m), their Jacobian (b, m, p)
        with respect to the step :math:`\delta`, and a (b,) mask of infeasible states (a step
        there is refused).
    update : callable
        ``update(state, delta) -> state``: the parameters after a step (b, p).
    values : callable
        ``values(state) -> (b, p)``: the parameters as the step sees them (zero for a
        parameter that is re-linearised at every step, such as a rotation vector), for the
        termination test.
    max_iterations : int
    xtol : float

    Returns
    -------
    state : dict of ndarray
        The parameters at the end.
    cost : (B,) ndarray
        The sum of squared residuals there.
    converged : (B,) bool ndarray
    iterations : (B,) int ndarray

    Notes
    -----
    :func:`refine_batch` calls it with the model of one camera per item;
    :func:`calibkit.calibrate_planar` with one item whose parameters are shared (intrinsics,
    distortion) and per view (poses), and :func:`calibkit.beyond.planar.fit_pose` and the homography
    refinement of :func:`calibkit.beyond.planar.estimate_homography` with one item each.  A step to
    a
    non-finite cost is refused like one that raises it.
    """
    state = {k: np.array(v, dtype=float) for k, v in state.items()}
    B = len(next(iter(state.values())))
    everyone = np.arange(B)
    r, J, _ = evaluate(state, everyone)
    p = J.shape[-1]
    cost = np.sum(r**2, axis=1)
    lam = np.full(B, 1e-4)
    active = np.ones(B, dtype=bool)
    iterations = np.zeros(B, dtype=int)
    idx = np.arange(p)
    for _ in range(max_iterations):
        if not active.any():
            break
        a = np.flatnonzero(active)
        Ja, ra = J[a], r[a]
        H = np.matmul(Ja.transpose(0, 2, 1), Ja)
        g = np.matmul(Ja.transpose(0, 2, 1), ra[..., None])[..., 0]
        diag = H[:, idx, idx].copy()
        diag = np.where(diag > 0, diag, 1.0)
        A = H.copy()
        A[:, idx, idx] += lam[a, None] * diag
        delta = -np.linalg.solve(A, g[..., None])[..., 0]
        # reduction of the cost the linear model predicts for this step
        predicted = -(2 * np.sum(delta * g, axis=1) + np.einsum("bi,bij,bj->b", delta, H, delta))
        sa = {k: v[a] for k, v in state.items()}
        trial = update(sa, delta)
        r_new, J_new, bad_new = evaluate(trial, a)
        cost_new = np.sum(r_new**2, axis=1)
        # Near the minimum the decrease the linear model predicts falls below what rounding
        # lets the cost resolve ("flat"); then the step is a plain Gauss-Newton step, taken
        # unless the cost grows beyond rounding, and iterations go on until the step is tiny.
        flat = predicted <= _ROUNDING * cost[a]
        grew = cost_new > cost[a] * (1 + np.where(flat, _ROUNDING, 0.0))
        ok = ~grew & ~bad_new & np.isfinite(cost_new)
        iterations[a] += 1
        # convergence: a step that is tiny relative to the parameters, each parameter scaled by
        # the norm of its Jacobian column (the scaling MINPACK uses)
        scale = np.sqrt(diag)
        step_small = np.linalg.norm(delta * scale, axis=1) <= xtol * (
            np.linalg.norm(values(sa) * scale, axis=1) + xtol)
        acc = a[ok]
        for k in state:
            state[k][acc] = trial[k][ok]
        r[acc], J[acc], cost[acc] = r_new[ok], J_new[ok], cost_new[ok]
        lam[acc] = np.maximum(lam[acc] / 10, 1e-12)
        rej = a[~ok]
        lam[rej] = lam[rej] * 10
        done = (step_small & ok) | (lam[a] > 1e16)
        active[a[done]] = False
    return state, cost, ~active, iterations


# ---------------------------------------------------------------- batched linear start


def batched_projection_start(world, images, normalize=True):
    r"""The projection matrix method (§3) for many trials at once.

    The same estimate as :func:`calibkit.calibrate_projection` per trial (SVD of eq. 33, by
    default after Hartley-normalising both point sets, then the decomposition of §3.2),
    computed by :func:`calibkit.calibrate_projection` on the stack of trials; used as the start
    of :func:`refine_batch` when none is given.

    Parameters
    ----------
    world : (N, 3) or (trials, N, 3) array_like
    images : (trials, N, 2) array_like
    normalize : bool
        Hartley normalisation, as for :func:`calibkit.calibrate_projection`.

    Returns
    -------
    dict
        Stacked ``fx, fy, ox, oy`` (trials,), ``R`` (trials, 3, 3), ``T`` (trials, 3), and
        ``k1 = k2 = p1 = p2 = k3 = 0``.

    Raises
    ------
    CalibrationError
        If a trial's estimate is not a camera (a singular M, ``f^2 <= 0`` or points behind it).
    """
    images = _as_images(images)
    trials, n = images.shape[:2]
    world = _as_world(world, trials, n)
    camera = calibrate_projection(np.broadcast_to(world, (trials, n, 3)), images,
                                  normalize).camera
    params = {k: getattr(camera, k) for k in _BATCH_KEYS}
    ok = camera.ok
    if not np.all(ok):
        raise CalibrationError(f"the projection matrix method fails in {int(np.sum(~ok))} "
                               f"trial(s): the estimated M is not the matrix of a camera with "
                               f"every point in front of it")
    params.update({k: np.zeros(trials) for k in DISTORTION_NAMES})
    return params
