r"""The chapter's pinhole camera (§1.2, eq. 1, 2, 31) and its mapping to OpenCV's.

Conventions
-----------
World points :math:`P_w` (mm) map to camera coordinates by :math:`P = R P_w + T`, then to pixels
by eq. (1):

.. math::
    x_{im} - o_x = -f_x \frac{X}{Z}, \qquad y_{im} - o_y = -f_y \frac{Y}{Z},

with effective focal lengths :math:`f_x = f/s_x`, :math:`f_y = f/s_y` in pixels (eq. 2) and the
aspect ratio :math:`\alpha = f_x/f_y = s_y/s_x`.  Points in front of the camera have
:math:`Z > 0`.  Because of the minus signs, the camera's X axis points to the *left* of the
image and its Y axis *up* (image rows grow downwards).

OpenCV writes :math:`x = f_x X/Z + c_x` with :math:`K = [[f_x, 0, c_x], [0, f_y, c_y], [0, 0, 1]]`.
The two models differ by a half turn about the optical axis: with :math:`D = diag(-1, -1, 1)`,
:math:`R_{cv} = D R` and :math:`t_{cv} = D T`, while :math:`f_x, f_y, o_x = c_x, o_y = c_y` agree.

Rotation angles: ``rotation_from_angles(alpha, beta, gamma)`` turns by ``alpha`` about the
world X axis, then ``beta`` about Y, then ``gamma`` about Z (fixed axes), i.e.
:math:`R = R_z(\gamma) R_y(\beta) R_x(\alpha)`, scipy's ``Rotation.from_euler("xyz", ...)``.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from ._validate import as_matrix, as_points, as_vector

#: Half turn about the optical axis between the chapter's camera frame and OpenCV's.
D = np.diag([-1.0, -1.0, 1.0])

#: How far ``R^T R`` may be from the identity for ``R`` to count as a rotation.
ROTATION_ATOL = 1e-6

#: Below this ``cos(beta)`` the angles are computed by :func:`_angles_near_gimbal_lock`.
#: scipy's ``as_euler`` declares gimbal lock whenever ``|beta -+ pi/2| <= 1e-7`` and then drops
#: the remaining ``cos(beta)``-sized part of the turn, so its angles reproduce ``R`` only to
#: ~1e-7 in that band.
GIMBAL_LOCK_COS = 1e-5

#: At or below this ``cos(beta)``, ``gamma`` is set to 0 (the documented convention at lock);
#: the rotation then changes by at most ~2e-12.
_EXACT_LOCK_COS = 1e-12


#: OpenCV's five distortion coefficients, in its order.
DISTORTION_NAMES = ("k1", "k2", "p1", "p2", "k3")


def distort_normalized(a, b, dist):
    r"""OpenCV's distortion of normalised coordinates ``(a, b)`` in its own camera frame.

    .. math::
        r^2 = a^2 + b^2, \quad d = 1 + k_1 r^2 + k_2 r^4 + k_3 r^6, \\
        a_d = a d + 2 p_1 a b + p_2 (r^2 + 2 a^2), \quad
        b_d = b d + p_1 (r^2 + 2 b^2) + 2 p_2 a b.

    Parameters
    ----------
    a, b : array_like
        :math:`X_{cv}/Z, Y_{cv}/Z`.
    dist : (5,) array_like
        ``(k1, k2, p1, p2, k3)``.

    Returns
    -------
    a_d, b_d : ndarray
    """
    k1, k2, p1, p2, k3 = dist
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if not (k1 or k2 or p1 or p2 or k3):
        return a, b
    r2 = a * a + b * b
    d = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    return (a * d + 2 * p1 * a * b + p2 * (r2 + 2 * a * a),
            b * d + p1 * (r2 + 2 * b * b) + 2 * p2 * a * b)


def _check_rotation(R, name="R"):
    R = as_matrix(R, name, (3, 3))
    err = np.abs(R.T @ R - np.eye(3)).max()
    if err > ROTATION_ATOL:
        raise ValueError(f"{name} must be a rotation matrix: max |R^T R - I| = {err:.3g} "
                         f"exceeds {ROTATION_ATOL:g}")
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    det = a * (e * i - f * h) + b * (f * g - d * i) + c * (d * h - e * g)   # R_1 . (R_2 x R_3)
    if det < 0:
        raise ValueError(f"{name} must be a proper rotation (det R = +1); got det R = {det:.6f} "
                         f"(a reflection)")
    return R


def rotation_from_angles(alpha, beta, gamma, degrees=False):
    r"""Rotation matrix :math:`R = R_z(\gamma) R_y(\beta) R_x(\alpha)` from three angles.

    Parameters
    ----------
    alpha, beta, gamma : float
        Turns about the fixed world X, Y and Z axes, applied in that order.
    degrees : bool
        Angles in degrees instead of radians.

    Returns
    -------
    (3, 3) ndarray
        A proper rotation.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> R = ck.rotation_from_angles(0.0, 0.0, np.pi / 2)     # a quarter turn about z
    >>> print(np.round(R @ [1.0, 0.0, 0.0], 6))             # x goes to y
    [0. 1. 0.]
    >>> bool(np.isclose(np.linalg.det(R), 1.0))
    True
    """
    angles = as_vector([alpha, beta, gamma], "angles", 3)
    return Rotation.from_euler("xyz", angles, degrees=degrees).as_matrix()


def angles_from_rotation(R, degrees=False):
    r"""The angles ``(alpha, beta, gamma)`` of :func:`rotation_from_angles` for a rotation ``R``.

    ``beta`` lies in :math:`[-\pi/2, \pi/2]`.  At gimbal lock (:math:`\beta = \pm\pi/2`) only
    :math:`\alpha \mp \gamma` is determined; then ``gamma`` is set to 0 and ``alpha`` carries
    the whole turn, so ``rotation_from_angles(*angles_from_rotation(R))`` still equals ``R``.

    Parameters
    ----------
    R : (3, 3) array_like
        A proper rotation; a reflection is rejected.
    degrees : bool

    Returns
    -------
    (3,) ndarray

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> R = ck.rotation_from_angles(10, -20, 30, degrees=True)
    >>> print(np.round(ck.angles_from_rotation(R, degrees=True), 6))
    [ 10. -20.  30.]
    """
    R = _check_rotation(R)
    rotation = Rotation.from_matrix(R)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's gimbal-lock notice
        angles = rotation.as_euler("xyz")
    R = rotation.as_matrix()
    cos_beta = np.hypot(R[0, 0], R[1, 0])
    if cos_beta < GIMBAL_LOCK_COS:
        angles = _angles_near_gimbal_lock(R, cos_beta)
    return np.degrees(angles) if degrees else angles


def _angles_near_gimbal_lock(R, cos_beta):
    r"""Angles of :math:`R = R_z(\gamma) R_y(\beta) R_x(\alpha)` for :math:`\cos\beta \approx 0`.

    There :math:`r_{12} - r_{23} = (1 + \sin\beta)\sin(\alpha - \gamma)`,
    :math:`r_{13} + r_{22} = (1 + \sin\beta)\cos(\alpha - \gamma)`,
    :math:`r_{12} + r_{23} = (\sin\beta - 1)\sin(\alpha + \gamma)` and
    :math:`r_{13} - r_{22} = (\sin\beta - 1)\cos(\alpha + \gamma)`: the combination that ``R``
    determines well (``alpha - gamma`` near :math:`\beta = \pi/2`, ``alpha + gamma`` near
    :math:`-\pi/2`) comes from entries of size 1, and ``gamma`` alone, which only enters
    through terms of size :math:`\cos\beta`, from :math:`r_{21}, r_{11} = \cos\beta (\sin\gamma,
    \cos\gamma)`.
    """
    beta = np.arctan2(-R[2, 0], cos_beta)
    gamma = 0.0 if cos_beta <= _EXACT_LOCK_COS else np.arctan2(R[1, 0], R[0, 0])
    if beta > 0:
        alpha = np.arctan2(R[0, 1] - R[1, 2], R[0, 2] + R[1, 1]) + gamma
    else:
        alpha = np.arctan2(-(R[0, 1] + R[1, 2]), R[1, 1] - R[0, 2]) - gamma
    alpha = np.arctan2(np.sin(alpha), np.cos(alpha))     # wrap to (-pi, pi]
    return np.array([alpha, beta, gamma])


def look_at(eye, target, up=(0.0, 0.0, 1.0)):
    r"""Rotation and translation of a camera at ``eye`` whose optical axis points at ``target``.

    The rows of ``R`` are the camera's axes in world coordinates: X to the image's left, Y to
    the image's top (the world's ``up`` appears upwards), Z along the optical axis.

    Parameters
    ----------
    eye, target : (3,) array_like
        Centre of projection and a point to look at, in world coordinates (mm).
    up : (3,) array_like
        World direction that should appear upwards in the image.

    Returns
    -------
    R : (3, 3) ndarray
    T : (3,) ndarray
        ``T = -R @ eye``.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> R, T = ck.look_at(eye=(0.0, -1000.0, 0.0), target=(0.0, 0.0, 0.0))
    >>> print(np.round(R @ [0.0, 0.0, 0.0] + T, 6) + 0.0)   # the target: 1 m ahead, on the axis
    [   0.    0. 1000.]
    >>> ck.look_at(eye=(0.0, 0.0, 1000.0), target=(0.0, 0.0, 0.0))   # looking straight down z
    Traceback (most recent call last):
        ...
    ValueError: the viewing direction is parallel to up; ...
    """
    eye = as_vector(eye, "eye", 3)
    target = as_vector(target, "target", 3)
    up = as_vector(up, "up", 3)
    z = target - eye
    if np.linalg.norm(z) == 0:
        raise ValueError("eye and target must differ")
    z /= np.linalg.norm(z)
    left = np.cross(up, z)
    if np.linalg.norm(left) < 1e-9 * np.linalg.norm(up):
        raise ValueError("the viewing direction is parallel to up; choose another up vector")
    left /= np.linalg.norm(left)
    y = np.cross(z, left)
    R = np.vstack([left, y, z])
    return R, -R @ eye


@dataclasses.dataclass(frozen=True, eq=False)
class Camera:
    r"""A pinhole camera in the chapter's model (eq. 1).

    Parameters
    ----------
    fx, fy : float
        Effective focal lengths :math:`f/s_x, f/s_y` in pixels (eq. 2), both positive.
    ox, oy : float
        Image centre (principal point) in pixels.
    R : (3, 3) array_like
        World-to-camera rotation, a proper rotation.
    T : (3,) array_like
        World-to-camera translation in mm: :math:`P = R P_w + T`.
    k1, k2 : float, optional
        Radial distortion, applied OpenCV's way to the normalised coordinates
        :math:`(X/Z, Y/Z)`: both are multiplied by :math:`1 + k_1 r^2 + k_2 r^4 (+ k_3 r^6)` with
        :math:`r^2 = (X/Z)^2 + (Y/Z)^2`.  The chapter neglects distortion (§2.1); the default 0
        is its model.
    p1, p2, k3 : float, optional
        The rest of OpenCV's five-coefficient model ``(k1, k2, p1, p2, k3)``: tangential terms
        ``p1, p2`` and a third radial term ``k3``, default 0.  The tangential terms are defined
        in OpenCV's camera frame, :math:`a = X_{cv}/Z`, :math:`b = Y_{cv}/Z`:
        :math:`a_d = a\,d + 2 p_1 a b + p_2 (r^2 + 2a^2)`,
        :math:`b_d = b\,d + p_1 (r^2 + 2b^2) + 2 p_2 a b`, pixels
        :math:`(o_x + f_x a_d, o_y + f_y b_d)`.  In the chapter's frame :math:`a = -X/Z`,
        :math:`b = -Y/Z` (the half turn ``D``), so the radial part is unchanged and the
        coefficients are exactly OpenCV's: :meth:`to_opencv` and :meth:`from_opencv` pass them
        through.

    Notes
    -----
    The arrays are stored read-only, so a ``Camera`` never changes once made.

    Examples
    --------
    >>> import numpy as np, calibkit as ck
    >>> cam = ck.Camera(fx=800, fy=800, ox=320, oy=240, R=np.eye(3), T=[0.0, 0.0, 1000.0])
    >>> print(cam.project([[0.0, 0.0, 0.0], [100.0, 50.0, 0.0]]))   # eq. (1): x_im - o_x = -f_x X/Z
    [[320. 240.]
     [240. 200.]]
    >>> print(cam.aspect_ratio, cam.center)
    1.0 [320. 240.]
    """

    fx: float
    fy: float
    ox: float
    oy: float
    R: np.ndarray
    T: np.ndarray
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0
    k3: float = 0.0

    def __post_init__(self):
        for name in ("fx", "fy", "ox", "oy", "k1", "k2", "p1", "p2", "k3"):
            value = getattr(self, name)
            if not np.isscalar(value) and np.ndim(value) != 0:
                raise ValueError(f"{name} must be a number; got {type(value).__name__}")
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{name} must be finite; got {value}")
            object.__setattr__(self, name, value)
        for name in ("fx", "fy"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive; got {getattr(self, name)}")
        R = _check_rotation(self.R).copy()
        T = as_vector(self.T, "T", 3).copy()
        R.flags.writeable = False
        T.flags.writeable = False
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "T", T)

    @classmethod
    def _from_rotation(cls, fx, fy, ox, oy, R, T):
        """``Camera(fx, fy, ox, oy, R, T)`` for an ``R`` that a method has just made a rotation
        (:func:`calibkit.nearest_orthogonal`) and a finite ``T`` (3,): only the numbers are
        checked again, which keeps one calibration fast.  Raises as ``Camera`` does."""
        if not (fx > 0 and fy > 0 and math.isfinite(fx + fy + ox + oy)):
            return cls(fx, fy, ox, oy, R, T)                  # the error Camera gives
        camera = object.__new__(cls)
        for name, value in (("fx", fx), ("fy", fy), ("ox", ox), ("oy", oy)):
            object.__setattr__(camera, name, float(value))
        for name in DISTORTION_NAMES:
            object.__setattr__(camera, name, 0.0)
        for name, value in (("R", R), ("T", T)):
            value = np.array(value, dtype=float)               # a copy, stored read-only
            value.flags.writeable = False
            object.__setattr__(camera, name, value)
        return camera

    # -- construction ---------------------------------------------------------------------

    @classmethod
    def from_sensor(cls, focal_length, pixel_size, image_size, R, T, center=None):
        r"""A camera from its data sheet: focal length, pixel size and image size (eq. 2).

        Parameters
        ----------
        focal_length : float
            Focal length ``f`` in mm.
        pixel_size : (2,) array_like
            ``(s_x, s_y)`` in mm per pixel (sensor width / columns, height / rows).
        image_size : (2,) array_like
            ``(width, height)`` in pixels.
        R, T
            Pose, as for :class:`Camera`.
        center : (2,) array_like, optional
            Image centre; defaults to the middle of the frame, ``(width/2, height/2)``.

        Returns
        -------
        Camera
            With :math:`f_x = f/s_x`, :math:`f_y = f/s_y`.

        Examples
        --------
        >>> import calibkit as ck
        >>> import numpy as np
        >>> pixel = (8.8 / 512, 6.6 / 512)                          # mm: the chapter's sensor
        >>> cam = ck.Camera.from_sensor(16.0, pixel, (512, 512), np.eye(3), [0, 0, 4000])
        >>> print(round(cam.fx, 3), round(cam.fy, 3), cam.center)
        930.909 1241.212 [256. 256.]
        """
        f = float(focal_length)
        if not np.isfinite(f) or f <= 0:
            raise ValueError(f"focal_length must be positive and finite; got {focal_length}")
        sx, sy = as_vector(pixel_size, "pixel_size", 2)
        if sx <= 0 or sy <= 0:
            raise ValueError(f"pixel_size must be positive; got ({sx}, {sy})")
        w, h = as_vector(image_size, "image_size", 2)
        if w <= 0 or h <= 0:
            raise ValueError(f"image_size must be positive; got ({w}, {h})")
        ox, oy = (w / 2, h / 2) if center is None else as_vector(center, "center", 2)
        return cls(f / sx, f / sy, ox, oy, R, T)

    @classmethod
    def from_opencv(cls, K, R, t, dist=None):
        r"""A camera from OpenCV's ``K``, ``R`` and ``t`` (``R`` may be a Rodrigues vector).

        Applies :math:`R = D R_{cv}`, :math:`T = D t_{cv}` with :math:`D = diag(-1, -1, 1)`.
        ``dist`` are OpenCV's distortion coefficients ``(k1, k2[, p1, p2[, k3]])``; missing
        ones are 0.  OpenCV's longer models (rational, thin prism, tilted) are not modelled.

        Raises
        ------
        ValueError
            If ``K`` has skew or its last row is not ``(0, 0, 1)``: the chapter's model has
            neither.

        Examples
        --------
        >>> import numpy as np, calibkit as ck
        >>> cam = ck.chapter_camera()
        >>> back = ck.Camera.from_opencv(*cam.to_opencv())
        >>> world = ck.calibration_cube().points
        >>> bool(np.allclose(back.project(world), cam.project(world)))
        True
        """
        K = as_matrix(K, "K", (3, 3))
        if K[0, 1] != 0 or K[1, 0] != 0 or not np.allclose(K[2], [0, 0, 1]):
            raise ValueError(f"K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]; got {K.tolist()}")
        R = np.asarray(R, dtype=float)
        if R.size == 3:
            R = Rotation.from_rotvec(R.reshape(3)).as_matrix()
        R = _check_rotation(R, "R")
        t = as_vector(np.asarray(t, dtype=float).reshape(-1), "t", 3)
        coefficients = np.zeros(5)
        if dist is not None:
            dist = np.asarray(dist, dtype=float).reshape(-1)
            if dist.size not in (2, 4, 5) or not np.all(np.isfinite(dist)):
                raise ValueError(f"dist must hold 2, 4 or 5 finite OpenCV coefficients "
                                 f"(k1, k2[, p1, p2[, k3]]); got {dist.tolist()}")
            coefficients[:dist.size] = dist
        return cls(K[0, 0], K[1, 1], K[0, 2], K[1, 2], D @ R, D @ t, *coefficients)

    def replace(self, **changes):
        """A copy with some fields changed, e.g. ``cam.replace(ox=260.0)``."""
        return dataclasses.replace(self, **changes)

    # -- reading ----------------------------------------------------------------------------

    @property
    def aspect_ratio(self):
        r"""The chapter's :math:`\alpha = f_x / f_y = s_y / s_x`."""
        return self.fx / self.fy

    @property
    def center(self):
        """Image centre ``(ox, oy)`` as an array."""
        return np.array([self.ox, self.oy])

    @property
    def position(self):
        """Centre of projection in world coordinates, :math:`-R^T T`."""
        return -self.R.T @ self.T

    def angles(self, degrees=False):
        """Rotation angles ``(alpha, beta, gamma)`` of ``R``; see :func:`angles_from_rotation`.

        Examples
        --------
        >>> import numpy as np, calibkit as ck
        >>> R = ck.rotation_from_angles(0.1, 0.2, 0.3)
        >>> cam = ck.Camera(fx=800, fy=800, ox=320, oy=240, R=R, T=[0, 0, 1000])
        >>> print(np.round(cam.angles(), 6))
        [0.1 0.2 0.3]
        """
        return angles_from_rotation(self.R, degrees=degrees)

    def to_camera(self, world):
        """Camera coordinates :math:`P = R P_w + T` of world points, shape (N, 3)."""
        world = as_points(world, "world", 3)
        return world @ self.R.T + self.T

    def depths(self, world):
        """Depth ``Z`` of each world point in the camera frame (positive in front)."""
        return as_points(world, "world", 3) @ self.R[2] + self.T[2]

    def project(self, world):
        r"""Pixel coordinates of world points by eq. (1) (and radial distortion, if any).

        Parameters
        ----------
        world : (N, 3) array_like
            Points in mm.

        Returns
        -------
        (N, 2) ndarray
            ``(x_im, y_im)`` per point.

        Raises
        ------
        ValueError
            If a point is not in front of the camera (``Z <= 0``): it has no image.

        Examples
        --------
        >>> import numpy as np, calibkit as ck
        >>> cam = ck.Camera(fx=800, fy=800, ox=320, oy=240, R=np.eye(3), T=[0.0, 0.0, 1000.0])
        >>> print(cam.project([[100.0, 0.0, 0.0]]))              # x_im = o_x - f_x X/Z
        [[240. 240.]]
        >>> cam.project([100.0, 0.0, 0.0])
        Traceback (most recent call last):
            ...
        ValueError: world must have shape (N, 3) world points (X, Y, Z); ...
        """
        P = self.to_camera(world)
        behind = P[:, 2] <= 0
        if behind.any():
            raise ValueError(f"{int(behind.sum())} of {len(P)} points are not in front of the "
                             f"camera (Z <= 0); they have no image")
        ab = -P[:, :2] / P[:, 2:]                     # a = -X/Z, b = -Y/Z, as in eq. (1)
        if self.has_distortion:
            ab = np.column_stack(distort_normalized(ab[:, 0], ab[:, 1], self.dist_coeffs))
        return ab * [self.fx, self.fy] + [self.ox, self.oy]

    def projection_matrix(self):
        r"""The 3 x 4 projection matrix ``M`` of eq. (31).

        :math:`M = K_{ch} [R | T]` with
        :math:`K_{ch} = [[-f_x, 0, o_x], [0, -f_y, o_y], [0, 0, 1]]`,
        so that :math:`(u, v, w)^T = M (X_w, Y_w, Z_w, 1)^T` and :math:`x_{im} = u/w`,
        :math:`y_{im} = v/w` (eq. 30), with :math:`w = Z` and :math:`\det M_{:, :3} = f_x f_y > 0`.
        M is linear: it ignores ``k1, k2``.

        Examples
        --------
        >>> import numpy as np, calibkit as ck
        >>> cam = ck.chapter_camera()
        >>> M = cam.projection_matrix()
        >>> world = ck.calibration_cube().points[:3]
        >>> xyw = np.c_[world, np.ones(3)] @ M.T
        >>> bool(np.allclose(xyw[:, :2] / xyw[:, 2:], cam.project(world)))
        True
        """
        K = np.array([[-self.fx, 0, self.ox], [0, -self.fy, self.oy], [0, 0, 1.0]])
        return K @ np.column_stack([self.R, self.T])

    def to_opencv(self):
        r"""OpenCV's ``(K, R, t)`` for this camera: :math:`R_{cv} = D R`, :math:`t_{cv} = D T`.

        ``cv2.projectPoints(world, rvec, t, K, cam.dist_coeffs)`` with
        ``rvec = Rotation.from_matrix(R).as_rotvec()`` then gives the same pixels as
        :meth:`project`.  (Prefer scipy's ``as_rotvec`` to ``cv2.Rodrigues`` here: ``R_cv`` is
        near a half turn whenever the chapter's ``R`` is near the identity, and OpenCV's
        matrix-to-vector conversion loses up to 1e-3 rad there.)

        Examples
        --------
        >>> import numpy as np, calibkit as ck
        >>> cam = ck.chapter_camera()
        >>> K, R_cv, t_cv = cam.to_opencv()
        >>> print(K.round(2).tolist())
        [[930.91, 0.0, 256.0], [0.0, 1241.21, 256.0], [0.0, 0.0, 1.0]]
        >>> bool(np.allclose(R_cv, np.diag([-1, -1, 1]) @ cam.R))   # a half turn about the axis
        True
        """
        K = np.array([[self.fx, 0, self.ox], [0, self.fy, self.oy], [0, 0, 1.0]])
        return K, D @ self.R, D @ self.T

    @property
    def dist_coeffs(self):
        """OpenCV's distortion coefficients ``(k1, k2, p1, p2, k3)``."""
        return np.array([self.k1, self.k2, self.p1, self.p2, self.k3])

    @property
    def has_distortion(self):
        """Whether any distortion coefficient is non-zero."""
        return any((self.k1, self.k2, self.p1, self.p2, self.k3))

    def __repr__(self):
        a = np.degrees(self.angles())
        return (f"Camera(fx={self.fx:.4g}, fy={self.fy:.4g}, ox={self.ox:.4g}, oy={self.oy:.4g}, "
                f"angles_deg=({a[0]:.4g}, {a[1]:.4g}, {a[2]:.4g}), "
                f"T=({self.T[0]:.4g}, {self.T[1]:.4g}, {self.T[2]:.4g})"
                + "".join(f", {n}={getattr(self, n):.4g}" for n in DISTORTION_NAMES
                          if getattr(self, n)) + ")")

    def __eq__(self, other):
        if not isinstance(other, Camera):
            return NotImplemented
        return (self.fx, self.fy, self.ox, self.oy) == (other.fx, other.fy, other.ox, other.oy) \
            and np.array_equal(self.dist_coeffs, other.dist_coeffs) \
            and np.array_equal(self.R, other.R) and np.array_equal(self.T, other.T)

    __hash__ = None


#: The chapter's project camera (§5.2 b): f = 16 mm, 8.8 x 6.6 mm sensor, 512 x 512 pixels.
CHAPTER_FOCAL_LENGTH = 16.0
CHAPTER_IMAGE_SIZE = (512, 512)
CHAPTER_PIXEL_SIZE = (8.8 / 512, 6.6 / 512)


def chapter_camera(distance=4400.0, tilt=30.0, azimuth=40.0, target=(500.0, 500.0, 450.0),
                   center=None):
    r"""The virtual camera of the chapter's programming project (§5.2 b).

    f = 16 mm, a 512 x 512 image with centre (256, 256) and an 8.8 x 6.6 mm sensor, so the pixel
    size is (8.8/512, 6.6/512) mm and :math:`f_x \approx 930.9`, :math:`f_y \approx 1241.2`,
    :math:`\alpha = 0.75`.  It stands ``distance`` mm from ``target`` (by default the centre of
    a point just below the centre of the 1 m cube of :func:`calibkit.calibration_cube`), looks
    down at it with a ``tilt`` in degrees,
    from ``azimuth`` degrees between the two chessboard faces, so that both faces and the whole
    cube are in the image.

    ``center`` moves the principal point :math:`(o_x, o_y)` off the middle of the frame, as in
    real cameras (the frame centre is not the principal point); by default it is the middle,
    (256, 256).

    Returns
    -------
    Camera

    Examples
    --------
    >>> import calibkit as ck
    >>> cam = ck.chapter_camera()
    >>> print(round(cam.fx, 2), round(cam.fy, 2), cam.center)
    930.91 1241.21 [256. 256.]
    >>> bool((cam.depths(ck.calibration_cube().points) > 0).all())
    True
    """
    target = as_vector(target, "target", 3)
    t, a = np.radians(tilt), np.radians(azimuth)
    direction = np.array([-np.sin(a) * np.cos(t), -np.cos(a) * np.cos(t), np.sin(t)])
    R, T = look_at(target + distance * direction, target)
    return Camera.from_sensor(CHAPTER_FOCAL_LENGTH, CHAPTER_PIXEL_SIZE, CHAPTER_IMAGE_SIZE, R, T,
                              center=center)
