r"""How good is good: covariance, standard errors and the Cramér-Rao bound of a calibration.

Linearise the projection at the estimate, :math:`x(p + \delta) \approx x(p) + J \delta`, with
:math:`J` the (2N, p) Jacobian of :func:`calibkit.beyond.refine.reprojection_jacobian`.  If every
image
coordinate carries independent Gaussian noise of standard deviation :math:`\sigma`, the
least-squares estimate has the covariance

.. math:: \Sigma = \sigma^2 (J^T J)^{-1},

and :math:`\sigma^2` itself is estimated from the residuals :math:`r` of the fit,
:math:`\hat\sigma^2 = \|r\|^2 / (2N - p)` (``2N - p`` degrees of freedom: 2N coordinates, p
parameters).  The square roots of the diagonal are the *standard errors*; classic toolboxes
(Bouguet's, Heikkilä's) print three of them, :math:`\pm 3\sigma`, next to each parameter.

The same matrix evaluated at the *true* camera, with the true noise level, is the
**Cramér-Rao bound**: no unbiased estimator can have a smaller covariance, and the refined
(maximum-likelihood) estimate reaches it when the noise is small.  The linear methods of the
chapter minimise an algebraic error instead, and fall short of it; their *efficiency*
:math:`\mathrm{CRB}_{ii} / \mathrm{MSE}_i` (1 is the best possible) says by how much.

The rotation
------------
Bound, covariance and Monte Carlo spread must describe the *same* rotation parameters.  calibkit
uses the rotation vector ``w`` of a small turn about the camera axes: ``R = exp([w]_x) R_ref``.
For the bound, ``R_ref`` is the true ``R``; an estimate's deviation is
``w = rotvec(R_est R_true^T)``; for an estimate's own covariance, ``R_ref = R_est``.
:meth:`ParameterCovariance.table` converts ``w`` to the chapter's angles
``alpha, beta, gamma`` for display (first-order propagation).

References
----------
.. [1] R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., ch. 5
       (covariance of an estimate, the Cramér-Rao bound).
.. [2] J.-Y. Bouguet, *Camera Calibration Toolbox for Matlab*: "uncertainties ... approximately
       three times the standard deviations".
.. [3] S. M. Kay, *Fundamentals of Statistical Signal Processing: Estimation Theory*, ch. 3.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from ..chapter._validate import as_pairs, as_points
from ..chapter.camera import Camera, angles_from_rotation
from ..chapter.result import Calibration
from .refine import (
    PARAMETER_UNITS,
    _check_radial,
    _exp,
    batched_projection_start,
    parameter_names,
    project_with_jacobian,
    refine_batch,
    reprojection_jacobian,
)

__all__ = ["ParameterCovariance", "covariance", "standard_errors", "uncertainty_table",
           "cramer_rao_bound", "parameter_deviations", "efficiency", "EfficiencyStudy",
           "efficiency_study", "CHAPTER_PARAMETERS"]


def _inverse_normal_matrix(J):
    """(J^T J)^{-1} by the SVD of J with its columns scaled to unit length (stable)."""
    norms = np.linalg.norm(J, axis=-2)
    if np.any(norms == 0):
        raise ValueError("a column of the Jacobian is zero: that parameter does not affect the "
                         "image and cannot be estimated")
    Js = J / norms[..., None, :]
    _, s, Vt = np.linalg.svd(Js, full_matrices=False)
    if np.any(s[..., -1] <= s[..., 0] * 1e-12):
        raise ValueError(f"the Jacobian is rank-deficient (sigma_p/sigma_1 = "
                         f"{float(np.min(s[..., -1] / s[..., 0])):.3g}): the parameters are not "
                         f"all determined by these data")
    inv = np.einsum("...ki,...k,...kj->...ij", Vt, 1 / s**2, Vt)
    return inv / (norms[..., :, None] * norms[..., None, :])


@dataclasses.dataclass(frozen=True, eq=False)
class ParameterCovariance:
    r"""The covariance of a camera's parameters, estimated from a fit or bounded from below.

    Attributes
    ----------
    camera : Camera
        Where it was evaluated (the estimate, or the truth for a bound).
    names : tuple of str
        Parameters, in the order of ``matrix``: a subset of ``fx, fy, ox, oy, w1, w2, w3, Tx,
        Ty, Tz, k1, k2`` (``w`` a small turn about the camera axes, radians; see the module
        notes).
    matrix : (p, p) ndarray
        :math:`\sigma^2 (J^T J)^{-1}`.
    sigma : float
        Noise level per image coordinate (px): estimated from the residuals, or given.
    dof : int or None
        Degrees of freedom ``2N - p`` of the estimate of ``sigma``; None when it was given.
    kind : str
        ``"estimate"`` (from a fit's residuals) or ``"bound"`` (Cramér-Rao, at the truth).
    fixed : tuple of str
        Parameters treated as known (left out of ``names``), e.g. the centre.
    """

    camera: Camera
    names: tuple
    matrix: np.ndarray
    sigma: float
    dof: int | None
    kind: str
    fixed: tuple = ()

    @property
    def standard_errors(self):
        """Standard error of each parameter, :math:`\\sqrt{\\Sigma_{ii}}`, in ``names`` order."""
        return np.sqrt(np.diag(self.matrix))

    def as_dict(self):
        """``{name: standard error}``."""
        return dict(zip(self.names, (float(v) for v in self.standard_errors), strict=True))

    def correlation(self):
        r"""The correlation matrix :math:`\Sigma_{ij} / \sqrt{\Sigma_{ii}\Sigma_{jj}}`."""
        s = self.standard_errors
        return self.matrix / np.outer(s, s)

    def values(self):
        """The parameter values in ``names`` order (the rotation vector is 0 at ``camera``)."""
        c = self.camera
        allv = dict(fx=c.fx, fy=c.fy, ox=c.ox, oy=c.oy, w1=0.0, w2=0.0, w3=0.0, Tx=c.T[0],
                    Ty=c.T[1], Tz=c.T[2], k1=c.k1, k2=c.k2)
        return np.array([allv[n] for n in self.names])

    def chapter_parameters(self):
        r"""Values and covariance of the chapter's parameters, by first-order propagation.

        The rotation vector becomes the angles ``alpha, beta, gamma`` of
        :func:`calibkit.rotation_from_angles` (degrees), and the aspect ratio
        :math:`\alpha = f_x/f_y` is added after ``fy`` when both are present.

        Returns
        -------
        names : tuple of str
        values : (q,) ndarray
        covariance : (q, q) ndarray
        """
        names = list(self.names)
        values = list(self.values())
        G = np.eye(len(names))
        c = self.camera
        if {"w1", "w2", "w3"} <= set(names):
            i = names.index("w1")
            angles = np.degrees(angles_from_rotation(c.R))
            G[i:i + 3, i:i + 3] = np.degrees(_angle_jacobian(c.R))
            names[i:i + 3] = ["alpha", "beta", "gamma"]
            values[i:i + 3] = list(angles)
        if "fx" in names and "fy" in names:
            ix, iy = names.index("fx"), names.index("fy")
            g = np.zeros(len(names))
            g[ix], g[iy] = 1 / c.fy, -c.fx / c.fy**2
            G = np.vstack([G[:iy + 1], g, G[iy + 1:]])
            names.insert(iy + 1, "aspect_ratio")
            values.insert(iy + 1, c.aspect_ratio)
        return tuple(names), np.array(values), G @ self.matrix @ G.T

    def table(self, k=3, digits=4):
        r"""A plain-text table: each parameter's value and :math:`\pm k\sigma` (default 3).

        Rotation as the chapter's angles in degrees; the aspect ratio :math:`f_x/f_y` is added.
        """
        names, values, cov = self.chapter_parameters()
        errors = k * np.sqrt(np.diag(cov))
        units = dict(PARAMETER_UNITS, alpha="deg", beta="deg", gamma="deg", aspect_ratio="")
        labels = dict(aspect_ratio="fx/fy", alpha="rot. angle a", beta="rot. angle b",
                      gamma="rot. angle c")
        head = "bound" if self.kind == "bound" else "estimate"
        width = max(12, digits + 9)
        lines = [f"{'parameter':<14}{'unit':<6}{head:>{width}}   {f'+/- {k} sigma':>{width}}",
                 "-" * (20 + 2 * width + 3)]
        for name, value, err in zip(names, values, errors, strict=True):
            lines.append(f"{labels.get(name, name):<14}{units.get(name, ''):<6}"
                         f"{value:>{width}.{digits}f} +/-{err:>{width}.{digits}f}")
        how = (f"estimated from the residuals, {self.dof} degrees of freedom"
               if self.dof is not None else "given")
        lines.append(f"noise sigma = {self.sigma:.4f} px per coordinate ({how})")
        if self.fixed:
            lines.append(f"held fixed (known): {', '.join(self.fixed)}")
        return "\n".join(lines)

    def __repr__(self):
        se = ", ".join(f"{n}={v:.3g}" for n, v in self.as_dict().items())
        return f"ParameterCovariance(kind={self.kind!r}, sigma={self.sigma:.3g}, {se})"


def _angle_jacobian(R):
    r""":math:`\partial(\alpha, \beta, \gamma) / \partial w` at ``R`` (radians per radian).

    ``w`` is the small turn of ``exp([w]_x) R``; the angles are those of
    :func:`calibkit.angles_from_rotation`.  Central differences, step 1e-6.
    """
    D = np.zeros((3, 3))
    h = 1e-6
    for j in range(3):
        dw = np.zeros(3)
        dw[j] = h
        step = angles_from_rotation(_exp(dw) @ R) - angles_from_rotation(_exp(-dw) @ R)
        D[:, j] = ((step + np.pi) % (2 * np.pi) - np.pi) / (2 * h)
    return D


def _radial_of(calibration, radial):
    if radial is None:
        radial = calibration.info.get("radial", 0) if isinstance(calibration, Calibration) else 0
    return _check_radial(radial)


def _select(J, names, fixed):
    fixed = tuple(fixed)
    unknown = [f for f in fixed if f not in names]
    if unknown:
        raise ValueError(f"fixed names parameters that are not estimated: {unknown}; choose "
                         f"from {list(names)}")
    keep = [i for i, n in enumerate(names) if n not in fixed]
    return J[:, keep], tuple(names[i] for i in keep), fixed


def covariance(calibration, world, image, radial=None, fixed=()):
    r"""Covariance :math:`\hat\sigma^2 (J^T J)^{-1}` of a calibration's parameters.

    Parameters
    ----------
    calibration : Calibration or Camera
        The estimate, normally from :func:`calibkit.beyond.refine` (the formula assumes the estimate
        minimises the reprojection error; for a linear estimate it describes the refined one
        only roughly).
    world : (N, 3) array_like
    image : (N, 2) array_like
        The data it was fitted to.
    radial : {0, 1, 2}, optional
        Distortion terms that were estimated; by default the calibration's ``info["radial"]``
        (0 when absent).
    fixed : sequence of str, optional
        Parameters that were held fixed (not estimated).

    Returns
    -------
    ParameterCovariance
        ``kind="estimate"``, ``sigma`` :math:`= \sqrt{\|r\|^2 / (2N - p)}`, ``dof = 2N - p``.

    Raises
    ------
    ValueError
        Bad shapes, ``2N <= p`` (no degrees of freedom left to estimate the noise), or a
        rank-deficient Jacobian.
    """
    camera = calibration.camera if isinstance(calibration, Calibration) else calibration
    if not isinstance(camera, Camera):
        raise TypeError(f"calibration must be a Calibration or a Camera; got "
                        f"{type(calibration).__name__}")
    radial = _radial_of(calibration, radial)
    world, image = as_pairs(world, image, min_points=1, method="covariance")
    J, names, fixed = _select(reprojection_jacobian(camera, world, radial),
                              parameter_names(radial), fixed)
    dof = 2 * len(world) - len(names)
    if dof <= 0:
        raise ValueError(f"{len(world)} points give 2N = {2 * len(world)} coordinates for "
                         f"{len(names)} parameters: no degrees of freedom left to estimate the "
                         f"noise (need 2N > p)")
    r = image - camera.project(world)
    sigma2 = float(np.sum(r**2)) / dof
    return ParameterCovariance(camera, names, sigma2 * _inverse_normal_matrix(J),
                               float(np.sqrt(sigma2)), dof, "estimate", fixed)


def standard_errors(calibration, world, image, radial=None, fixed=()):
    """Standard error of each parameter, ``{name: sigma}`` (see :func:`covariance`)."""
    return covariance(calibration, world, image, radial, fixed).as_dict()


def uncertainty_table(calibration, world, image, radial=None, k=3, digits=4):
    r"""The classic toolbox report: every parameter with :math:`\pm k\sigma` (k = 3).

    Returns
    -------
    str
        See :meth:`ParameterCovariance.table`.
    """
    return covariance(calibration, world, image, radial).table(k=k, digits=digits)


def cramer_rao_bound(camera, world, sigma, radial=0, fixed=()):
    r"""The Cramér-Rao bound :math:`\sigma^2 (J^T J)^{-1}` at the true camera.

    Parameters
    ----------
    camera : Camera
        The truth.
    world : (N, 3) array_like
        The control points.
    sigma : float
        Standard deviation of the image noise per coordinate (px), positive.
    radial : {0, 1, 2}
        Distortion terms estimated along with the ten parameters.
    fixed : sequence of str, optional
        Parameters an estimator knows in advance, e.g. ``("ox", "oy")`` for the direct method
        given the true centre: its fair bound leaves them out (a known parameter can only help
        the others).

    Returns
    -------
    ParameterCovariance
        ``kind="bound"``, ``dof=None``.
    """
    if not isinstance(camera, Camera):
        raise TypeError(f"camera must be a Camera; got {type(camera).__name__}")
    sigma = float(sigma)
    if not np.isfinite(sigma) or sigma <= 0:
        raise ValueError(f"sigma must be a positive noise level in pixels; got {sigma}")
    radial = _check_radial(radial)
    world = as_points(world, "world", 3)
    J, names, fixed = _select(reprojection_jacobian(camera, world, radial),
                              parameter_names(radial), fixed)
    return ParameterCovariance(camera, names, sigma**2 * _inverse_normal_matrix(J), sigma, None,
                               "bound", fixed)


# ------------------------------------------------------------------------- Monte Carlo


def _stacked(estimates):
    if isinstance(estimates, dict):
        s = {k: np.asarray(estimates[k], dtype=float) for k in ("fx", "fy", "ox", "oy", "R", "T")}
        for k in ("k1", "k2"):
            s[k] = np.asarray(estimates.get(k, np.zeros(len(s["fx"]))), dtype=float)
        return s
    cams = [e.camera if isinstance(e, Calibration) else e for e in estimates]
    return {k: np.array([getattr(c, k) for c in cams])
            for k in ("fx", "fy", "ox", "oy", "R", "T", "k1", "k2")}


def parameter_deviations(estimates, truth, radial=0):
    r"""Estimate minus truth for every trial, in the parametrisation of the bound.

    Parameters
    ----------
    estimates : dict of stacked arrays (as :func:`calibkit.refine_batch` returns) or a
        sequence of Camera / Calibration
    truth : Camera
    radial : {0, 1, 2}
        How many distortion columns to include.

    Returns
    -------
    (trials, 10 + radial) ndarray
        Columns :func:`calibkit.beyond.refine.parameter_names` ``(radial)``; the rotation columns
        are
        ``rotvec(R_est R_true^T)`` (radians), the turn that carries the true rotation to the
        estimate, which is the ``w`` of :func:`cramer_rao_bound`.
    """
    radial = _check_radial(radial)
    s = _stacked(estimates)
    w = Rotation.from_matrix(s["R"] @ truth.R.T).as_rotvec()
    cols = [s["fx"] - truth.fx, s["fy"] - truth.fy, s["ox"] - truth.ox, s["oy"] - truth.oy,
            w[:, 0], w[:, 1], w[:, 2], *(s["T"] - truth.T).T, s["k1"] - truth.k1,
            s["k2"] - truth.k2]
    return np.column_stack(cols[:10 + radial])


def efficiency(deviations, bound, names=None):
    r"""Efficiency :math:`\mathrm{CRB}_{ii} / \mathrm{MSE}_i` of each parameter.

    Parameters
    ----------
    deviations : (trials, p) array_like
        From :func:`parameter_deviations` (columns ``names``).
    bound : ParameterCovariance
        The Cramér-Rao bound; only its parameters are scored.
    names : sequence of str, optional
        Column names of ``deviations``; by default ``parameter_names(p - 10)``.

    Returns
    -------
    dict
        ``{name: efficiency}``; the mean squared error is about the truth (it includes any
        bias), so 1 means the estimate is as good as any unbiased estimate can be.
    """
    d = np.asarray(deviations, dtype=float)
    names = tuple(names) if names is not None else parameter_names(d.shape[1] - 10)
    mse = np.mean(d**2, axis=0)
    crb = dict(zip(bound.names, np.diag(bound.matrix), strict=True))
    return {n: float(crb[n] / mse[i]) for i, n in enumerate(names) if n in crb}


@dataclasses.dataclass(frozen=True, eq=False)
class EfficiencyStudy:
    r"""A Monte Carlo comparison of the estimators with the Cramér-Rao bound.

    Attributes
    ----------
    names : tuple of str
        Parameters ``fx, fy, ox, oy, w1, w2, w3, Tx, Ty, Tz``.
    bound : ParameterCovariance
        The bound for estimating all ten parameters.
    bound_known_center : ParameterCovariance
        The bound when ``ox, oy`` are known (fair for the direct method with the true centre).
    deviations : dict of str -> (trials, 10) ndarray
        Estimate minus truth per method: ``"refined"``, ``"direct (true centre)"``,
        ``"projection"``, ``"projection (raw)"``.
    efficiencies : dict of str -> dict
        Per method, ``{name: CRB_ii / MSE_i}`` (the direct method against
        ``bound_known_center``, without ``ox, oy``), with the plain Monte Carlo MSE.
    refined_efficiency_cv : dict
        The refined estimate's efficiency with a control variate: the first-order deviation
        :math:`\delta^{lin}_t = (J^T J)^{-1} J^T n_t` of each trial's noise ``n_t`` (J at the
        truth) has mean square exactly the bound, and follows the actual deviation closely, so
        :math:`\mathrm{MSE}_i = \mathrm{CRB}_{ii} + \mathrm{mean}_t(d_{ti}^2 -
        (\delta^{lin}_{ti})^2)` is unbiased with a far smaller sampling error (about 0.3 %
        instead of 1.4 % for 10 000 trials on the chapter cube).
    observed : dict of str -> (10,) ndarray
        RMS deviation from the truth per method (the observed spread).
    predicted : (10,) ndarray
        The refined estimate's predicted standard errors,
        :math:`\sqrt{\mathrm{mean}_t\, \hat\sigma_t^2 [(J_t^T J_t)^{-1}]_{ii}}` over the
        trials, each from its own residuals and Jacobian.
    sigma : float
    trials : dict of str -> int
        Number of trials per method.
    converged : int
        Refined trials that met the convergence test.
    refined_variance_efficiency_cv : dict
        :math:`\mathrm{CRB}_{ii} / \mathrm{var}_i`: the same with the variance about the mean
        (the *spread*) instead of the mean square error about the truth, with the same control
        variate: :math:`\mathrm{var}_i = \mathrm{MSE}_i - \bar b_i^2`,
        :math:`\bar b_i = \mathrm{mean}_t(d_{ti} - \delta^{lin}_{ti})`.
    chapter_efficiency_cv : dict
        The refined estimate's efficiency, with the same control variate, in the chapter's
        own ten parameters (§3: ``fx, fy, ox, oy, alpha, beta, gamma, Tx, Ty, Tz``), the
        angles of :func:`calibkit.rotation_from_angles` in place of ``w``; their bound is the
        bound in ``w`` carried over by the Jacobian of the angles at the truth.  None when the
        true rotation is at gimbal lock, where the angles are not differentiable.
    image_efficiency_cv : float
        A summary that does not depend on how the parameters are named:
        :math:`p\sigma^2 / E\|x(\hat\theta) - x(\theta_0)\|^2`, the error of the predicted
        image points of the refined camera, control variate :math:`\|J\delta^{lin}_t\|^2`
        (whose mean is exactly :math:`p\sigma^2`).  1 means that the estimate's image is as
        good as the bound allows in every direction of the model, whatever the coordinates.

    Notes
    -----
    Per-parameter efficiencies at finite noise depend on the coordinates (the *chart*) in which
    the parameters are written, beyond first order.  Coordinates that agree to first order at
    the truth have the same bound but differ by second-order terms: for the rotation, small
    turns applied in the order x, y, z about the camera axes differ from the rotation vector
    ``w`` by :math:`w_1 w_2 / 2` in the third component.  On the chapter cube at 0.5 px the roll
    bound (0.05 deg) is 20-25 times tighter than that of the tilts, so such products are
    comparable with the roll's spread and move its efficiency by several per cent either way
    (see ``tests/test_uncertainty.py``); :attr:`image_efficiency_cv` does not depend on them.
    :attr:`chapter_efficiency_cv` gives the numbers for the parameters the chapter and the
    course's uncertainty tables use.
    """

    names: tuple
    bound: ParameterCovariance
    bound_known_center: ParameterCovariance
    deviations: dict
    efficiencies: dict
    refined_efficiency_cv: dict
    observed: dict
    predicted: np.ndarray
    sigma: float
    trials: dict
    converged: int
    refined_variance_efficiency_cv: dict = None
    image_efficiency_cv: float = None
    chapter_efficiency_cv: dict = None

    def predicted_over_observed(self):
        """``{name: predicted / observed}`` for the refined estimate (1 is perfect)."""
        obs = self.observed["refined"]
        return {n: float(p / o) for n, p, o in zip(self.names, self.predicted, obs, strict=True)}

    def spread_over_bound(self):
        r"""``{name: observed std / CRB std}`` of the refined estimate, about its mean.

        :math:`\sqrt{\mathrm{var}_i / \mathrm{CRB}_{ii}}` from
        :attr:`refined_variance_efficiency_cv` (1 is the bound).
        """
        return {n: float(1 / np.sqrt(e)) for n, e in self.refined_variance_efficiency_cv.items()}

    def spread_table(self, digits=3):
        """The refined estimate against the bound: MSE, variance and standard-deviation ratios."""
        head = (f"{'parameter':<10}{'CRB std':>10}{'CRB / MSE':>11}{'CRB / var':>11}"
                f"{'std / CRB std':>15}{'pred/obs':>10}")
        lines = ["refined estimate against the Cramer-Rao bound (control variate)", head,
                 "-" * len(head)]
        crb, ratio, spread = self.bound.as_dict(), self.predicted_over_observed(), \
            self.spread_over_bound()
        for n in self.names:
            scale = np.degrees(1.0) if n.startswith("w") else 1.0
            lines.append(f"{n:<10}{crb[n] * scale:>10.{digits}f}"
                         f"{self.refined_efficiency_cv[n]:>11.{digits}f}"
                         f"{self.refined_variance_efficiency_cv[n]:>11.{digits}f}"
                         f"{spread[n]:>15.{digits}f}{ratio[n]:>10.{digits}f}")
        if self.chapter_efficiency_cv is not None:
            lines.append("in the chapter's parameters (angles alpha, beta, gamma in place of "
                         "w1..w3), CRB / MSE:")
            lines.append("  " + ", ".join(f"{n} {e:.{digits}f}"
                                          for n, e in self.chapter_efficiency_cv.items()))
        lines.append(f"image-space efficiency p sigma^2 / E|x(est) - x(true)|^2 = "
                     f"{self.image_efficiency_cv:.{digits}f} (independent of the parameters' "
                     f"coordinates)")
        lines.append(f"(per-parameter ratios depend on the coordinates at second order; w1..w3: "
                     f"rotation vector of R_est R_true^T, CRB std in degrees; sigma = "
                     f"{self.sigma:g} px; {self.trials['refined']} refined trials)")
        return "\n".join(lines)

    def table(self, digits=3):
        """Efficiencies of every method and the predicted/observed ratio, as text."""
        methods = list(self.efficiencies)
        width = max(12, max(len(m) for m in methods) + 2)
        head = f"{'parameter':<10}{'CRB std':>10}" + "".join(f"{m:>{width}}" for m in methods)
        head += f"{'refined cv':>12}{'pred/obs':>10}"
        lines = ["efficiency CRB / MSE (1 = as good as possible)", head, "-" * len(head)]
        ratio = self.predicted_over_observed()
        crb = self.bound.as_dict()
        for n in self.names:
            scale = np.degrees(1.0) if n.startswith("w") else 1.0
            row = f"{n:<10}{crb[n] * scale:>10.{digits}f}"
            for m in methods:
                e = self.efficiencies[m].get(n)
                row += f"{'known':>{width}}" if e is None else f"{e:>{width}.{digits}f}"
            lines.append(row + f"{self.refined_efficiency_cv[n]:>12.{digits}f}"
                         f"{ratio[n]:>10.{digits}f}")
        lines.append("(refined cv: the refined efficiency with the first-order control variate; "
                     "pred/obs: predicted over observed spread of the refined estimate)")
        lines.append(f"(w1..w3: small turns about the camera axes, CRB std in degrees; "
                     f"sigma = {self.sigma:g} px; trials: "
                     + ", ".join(f"{m} {t}" for m, t in self.trials.items()) + ")")
        return "\n".join(lines)


def _predicted_variances(s, world, images):
    """Per-trial sigma_hat^2 [(J^T J)^{-1}]_ii at the stacked estimates ``s`` (no distortion)."""
    pix, J, _ = project_with_jacobian(s["fx"], s["fy"], s["ox"], s["oy"], s["R"], s["T"],
                                      s["k1"], s["k2"], world, 0)
    trials, n = images.shape[:2]
    J = J.reshape(trials, 2 * n, 10)
    sigma2 = np.sum((pix - images) ** 2, axis=(1, 2)) / (2 * n - 10)
    inv = _inverse_normal_matrix(J)
    return sigma2[:, None] * np.diagonal(inv, axis1=1, axis2=2)


def efficiency_study(camera, world, sigma=0.5, trials=10000, seed=0, linear_trials=None):
    r"""Monte Carlo: how close each estimator comes to the Cramér-Rao bound.

    For each trial, Gaussian noise of ``sigma`` px is added to both coordinates of the exact
    image points; then the direct method with the true centre, the projection matrix method
    with and without Hartley normalisation, and the refinement (from the normalised projection
    estimate, :func:`calibkit.refine_batch`) are run.  Deviations from the truth are taken in
    the parametrisation of the bound (:func:`parameter_deviations`).

    Parameters
    ----------
    camera : Camera
        The truth (without distortion).
    world : (N, 3) array_like
    sigma : float
        Image noise per coordinate, px.
    trials : int
        Trials of the refinement and of the batched projection methods.
    seed : int
        Seed of ``numpy.random.default_rng``.
    linear_trials : int, optional
        Trials of the direct method, which runs one trial at a time (default
        ``min(trials, 2000)``); they are the first ``linear_trials`` of the same noise draws.
        0 leaves the direct method out.

    Returns
    -------
    EfficiencyStudy
    """
    world = as_points(world, "world", 3)
    trials = int(trials)
    if trials < 2:
        raise ValueError(f"trials must be at least 2; got {trials}")
    linear_trials = min(trials, 2000) if linear_trials is None else int(linear_trials)
    if not 0 <= linear_trials <= trials:
        raise ValueError(f"linear_trials must be between 0 and trials = {trials}; got "
                         f"{linear_trials}")
    from ..chapter.direct import calibrate_direct

    rng = np.random.default_rng(seed)
    exact = camera.project(world)
    images = exact + rng.normal(0.0, sigma, (trials,) + exact.shape)
    names = parameter_names(0)
    bound = cramer_rao_bound(camera, world, sigma)
    bound_c = cramer_rao_bound(camera, world, sigma, fixed=("ox", "oy"))

    projection = batched_projection_start(world, images)
    raw = batched_projection_start(world, images, normalize=False)
    refined = refine_batch(projection, world, images)
    deviations = {"refined": parameter_deviations(refined, camera)}
    counts = {"refined": trials}
    if linear_trials > 0:
        direct = [calibrate_direct(world, images[t], camera.center)
                  for t in range(linear_trials)]
        deviations["direct (true centre)"] = parameter_deviations(direct, camera)
        counts["direct (true centre)"] = linear_trials
    deviations["projection"] = parameter_deviations(projection, camera)
    deviations["projection (raw)"] = parameter_deviations(raw, camera)
    counts["projection"] = counts["projection (raw)"] = trials
    effs = {}
    for method, d in deviations.items():
        if method.startswith("direct"):
            keep = [i for i, n in enumerate(names) if n not in ("ox", "oy")]
            effs[method] = efficiency(d[:, keep], bound_c, [names[i] for i in keep])
        else:
            effs[method] = efficiency(d, bound, names)
    J = reprojection_jacobian(camera, world)
    linear = (images - exact).reshape(trials, -1) @ np.linalg.solve(J.T @ J, J.T).T
    crb = np.diag(bound.matrix)
    mse_cv = crb + np.mean(deviations["refined"] ** 2 - linear**2, axis=0)
    eff_cv = {n: float(crb[i] / mse_cv[i]) for i, n in enumerate(names)}
    bias_cv = np.mean(deviations["refined"] - linear, axis=0)        # E[linear] = 0 exactly
    var_cv = mse_cv - bias_cv**2
    eff_var_cv = {n: float(crb[i] / var_cv[i]) for i, n in enumerate(names)}
    pix = project_with_jacobian(refined["fx"], refined["fy"], refined["ox"], refined["oy"],
                                refined["R"], refined["T"], refined["k1"], refined["k2"], world,
                                0, jacobian=False)[0]
    image_err = np.sum((pix - exact) ** 2, axis=(1, 2))
    image_lin = np.sum((linear @ J.T) ** 2, axis=1)                   # mean exactly p sigma^2
    p_sigma2 = len(names) * float(sigma) ** 2
    image_eff = p_sigma2 / (p_sigma2 + float(np.mean(image_err - image_lin)))
    observed = {m: np.sqrt(np.mean(d**2, axis=0)) for m, d in deviations.items()}
    predicted = np.sqrt(np.mean(_predicted_variances(refined, world, images), axis=0))
    return EfficiencyStudy(names, bound, bound_c, deviations, effs, eff_cv, observed,
                           predicted, float(sigma), counts, int(np.sum(refined["converged"])),
                           eff_var_cv, image_eff,
                           _chapter_efficiency(camera, bound, deviations["refined"],
                                               refined["R"], linear))


#: The chapter's ten parameters (§3), in the order of
#: :func:`calibkit.beyond.refine.parameter_names`.
CHAPTER_PARAMETERS = ("fx", "fy", "ox", "oy", "alpha", "beta", "gamma", "Tx", "Ty", "Tz")


def _chapter_efficiency(truth, bound, deviations, R, linear):
    """CRB / MSE (control variate) with the angles alpha, beta, gamma in place of w."""
    from ..chapter.camera import GIMBAL_LOCK_COS

    if np.hypot(truth.R[0, 0], truth.R[1, 0]) < 1e3 * GIMBAL_LOCK_COS:
        return None
    T = np.eye(10)
    T[4:7, 4:7] = _angle_jacobian(truth.R)
    crb = np.diag(T @ bound.matrix @ T.T)
    # scipy's angles are angles_from_rotation's away from gimbal lock
    turn = Rotation.from_matrix(R).as_euler("xyz") - angles_from_rotation(truth.R)
    d = np.array(deviations, dtype=float)
    d[:, 4:7] = (turn + np.pi) % (2 * np.pi) - np.pi
    mse = crb + np.mean(d**2 - (linear @ T.T) ** 2, axis=0)
    return {n: float(crb[i] / mse[i]) for i, n in enumerate(CHAPTER_PARAMETERS)}

