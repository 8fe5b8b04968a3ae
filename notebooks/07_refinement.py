# %% [markdown]
# # 07 — Beyond the linear methods: refinement, distortion, and how good is good
#
# The two methods of the chapter end with a camera that solves a *linear* system as well as
# possible: eq. (6) for the direct method, eq. (33) for the projection matrix. Neither system
# measures what we care about, the distance in the image between where a control point was
# seen and where the camera says it should be. This notebook minimises that distance
# directly, adds the lens distortion the chapter set aside (§2.1, §2.6.2 question 3), and then
# asks how precise the result is — and whether any method could do better.
#
# **You will learn to**
#
# - write the reprojection error as a residual vector of the ten camera parameters, with the
#   rotation as a small turn (a rotation vector);
# - differentiate it (the Jacobian) and minimise it with Levenberg-Marquardt, starting from
#   either linear method;
# - add radial distortion $k_1, k_2$ and see its signature in the residuals;
# - check the result against OpenCV's `calibrateCamera`;
# - turn the residuals into standard errors and a covariance matrix, and read them;
# - compare every method with the Cramér-Rao bound, the best precision any unbiased method can
#   reach, by a Monte Carlo experiment.
#
# **You need** notebooks 00 (the camera model), 03 (the direct method), 05 (the projection
# matrix) and 06 (Monte Carlo experiments).

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $p$ | the ten camera parameters $(f_x, f_y, o_x, o_y, w_1, w_2, w_3, T_x, T_y, T_z)$ (plus $k_1$, $k_2$) | |
# > | $w = (w_1, w_2, w_3)$ | a small turn as a rotation vector, $R = \exp([w]_\times) R_0$ | 00: the rotation angles $\alpha, \beta, \gamma$ ("rot. angle a, b, c" in tables) |
# > | $r$, $J$ | the residual vector (length $2N$) and its Jacobian | 10: $r_1, r_2, r_3$ are the columns of $R$ |
# > | $\lambda$ | the damping of Levenberg-Marquardt | 10: Zhang's scale factors |
# > | $k_1, k_2$ | radial distortion (OpenCV's model) | 08: Tsai's $\kappa_1$ (a different model, Exercise 1 there) |
# > | $a, b$ | normalised coordinates $X/Z$, $Y/Z$ | |
# > | $\sigma$, $\hat\sigma$ | the noise per coordinate, and its estimate from the residuals | the RMS of the course is per *point*: about $\sqrt 2\,\sigma$ |
# > | efficiency | Cramér-Rao bound over mean squared error, per parameter | |

# %%
# %matplotlib inline
import cv2
import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial.transform import Rotation

import calibkit as ck
from calibkit.beyond.refine import (
    parameter_names,
    refine,
    reprojection_jacobian,
    reprojection_residuals,
)
from calibkit.beyond.uncertainty import covariance, efficiency_study, uncertainty_table

ck.plotting.use_style()
np.set_printoptions(precision=4, suppress=True)

# %% [markdown]
# ## 1. Two linear answers to one question
#
# The chapter's camera looks at the cube from 4.4 m (§5.2 b). We measure the 32 control points
# with 0.5 px of Gaussian noise in each coordinate (§5.2 c.iii) and calibrate twice: the
# direct method, given the true centre, and the projection matrix method.

# %%
camera = ck.chapter_camera()
world = ck.calibration_cube().points
rng = np.random.default_rng(7)
image = camera.project(world) + rng.normal(0.0, 0.5, (len(world), 2))

direct = ck.calibrate_direct(world, image, camera.center)
projection = ck.calibrate_projection(world, image)
print(f"reprojection RMS, direct (true centre): {direct.rms:.3f} px")
print(f"reprojection RMS, projection matrix:    {projection.rms:.3f} px")

# %% [markdown]
# Both fit the points to about half a pixel, yet they disagree with each other and with the
# truth. Which is better? The *reprojection RMS* is the natural judge: the square root of the
# mean squared distance between a measured point $x_i$ and its prediction
# $\pi(p; P_i)$ by eq. (1). Under Gaussian image noise, the camera that makes it smallest is
# the maximum-likelihood estimate. Neither linear method looks for that camera; each minimises
# its own algebraic error. So let us look for it ourselves.

# %% [markdown]
# ## 2. The residual vector
#
# Stack the prediction errors of all points into one vector of length $2N$,
#
# $$r(p) = \big(\hat x_1 - x_1,\ \hat y_1 - y_1,\ \hat x_2 - x_2,\ \dots\big),\qquad
#   E(p) = \|r(p)\|^2 = N \cdot \mathrm{RMS}^2,$$
#
# where $(\hat x_i, \hat y_i)$ is the prediction by eq. (1). The parameters $p$ are the ten of
# §1.2: $f_x, f_y, o_x, o_y$, three for the rotation, and $T$.
#
# **One convention for "RMS" and "noise".** In this course the reprojection RMS is *per
# point*: $\mathrm{RMS} = \sqrt{\frac1N \sum_i |r_i|^2}$, the typical length of a point's 2D
# residual $r_i = (\hat x_i - x_i, \hat y_i - y_i)$. The image noise $\sigma$ is *per
# coordinate*: each of $x_i$ and $y_i$ gets its own error of standard deviation $\sigma$. A
# point's error then has mean square $2\sigma^2$, and a perfect fit of $p$ parameters leaves
# $E \approx (2N - p)\,\sigma^2$, so
#
# $$\mathrm{RMS} \approx \sigma \sqrt{2}\,\sqrt{(2N - p)/(2N)}:$$
#
# about $0.65$ px for $\sigma = 0.5$ px, $N = 32$, $p = 10$. Compare an RMS with
# $\sigma\sqrt2$, not with $\sigma$.
#
# **The rotation.** Nine entries of $R$ are too many, and the angles $\alpha, \beta, \gamma$
# have gimbal lock. Instead we keep a reference rotation $R_0$ (the starting estimate) and
# describe the rotation as a small extra turn,
#
# $$R(w) = \exp([w]_\times)\, R_0,$$
#
# where $w$ is a *rotation vector*: its direction is the axis, its length the angle in
# radians, and $[w]_\times$ is the matrix of the cross product with $w$. At $w = 0$ we are at
# $R_0$; near the answer $w$ is small, and its three components are turns about the camera's
# own X, Y and Z axes. scipy builds $\exp([w]_\times)$ for us:
# `Rotation.from_rotvec(w).as_matrix()`.

# %%
w = np.array([0.0, 0.0, np.radians(90.0)])      # a quarter turn about the Z axis
print(np.round(Rotation.from_rotvec(w).as_matrix(), 6) + 0.0)

# %% [markdown]
# ## Exercise 1 — the residual vector (2 points)
#
# Write $r(p)$. The grader calls your function with parameter vectors of other cameras, every
# one with a turn $w \neq 0$.

# %% nbgrader={"grade": false, "grade_id": "nb07_residuals_solution", "locked": false, "schema_version": 3, "solution": true}
def residuals_student(params, R0, world, image):
    """The residual vector of the refinement, predicted minus measured.

    Parameters
    ----------
    params : (10,) ndarray
        (fx, fy, ox, oy, w1, w2, w3, Tx, Ty, Tz): the rotation is R = exp([w]x) R0, with w a
        rotation vector in radians.
    R0 : (3, 3) ndarray
        The reference rotation.
    world : (N, 3) ndarray
        Control points (mm).
    image : (N, 2) ndarray
        Their measured images (px).

    Returns
    -------
    (2N,) ndarray
        (x̂1 - x1, ŷ1 - y1, x̂2 - x2, ...), the predictions by eq. (1) (with its minus signs).
    """
    ### BEGIN SOLUTION
    fx, fy, ox, oy = params[:4]
    R = Rotation.from_rotvec(params[4:7]).as_matrix() @ R0
    P = world @ R.T + params[7:10]
    predicted = np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy - fy * P[:, 1] / P[:, 2]])
    return (predicted - image).ravel()
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb07_residuals_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb07.check_residuals(residuals_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb07.check_residuals(residuals_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# calibkit's version is `reprojection_residuals(camera, world, image)` in `calibkit.beyond.refine` (it
# returns *measured* minus predicted, the convention of `Calibration.residuals`; the sign does
# not move the minimum). At the projection estimate, $E$ is:

# %%
r = reprojection_residuals(projection.camera, world, image)
print(f"E = {r @ r:.3f} px^2 = N * RMS^2 = {len(world) * projection.rms**2:.3f} px^2")

# %% [markdown]
# ## 3. The Jacobian
#
# To walk downhill on $E$ we need how each residual changes with each parameter: the
# $2N \times 10$ Jacobian $J = \partial \hat x / \partial p$. It follows from the chain rule
# through $P = (X, Y, Z) = R P_w + T$. For the $x$ row of one point,
#
# $$\frac{\partial \hat x}{\partial f_x} = -\frac{X}{Z},\quad
#   \frac{\partial \hat x}{\partial o_x} = 1,\quad
#   \frac{\partial \hat x}{\partial P} = \Big(-\frac{f_x}{Z},\ 0,\ \frac{f_x X}{Z^2}\Big),$$
#
# and $\partial P / \partial T = I$. A small turn $w$ moves $q = R P_w$ (not $T$) by
# $w \times q$, so $\partial P / \partial w = -[q]_\times$, and the rotation entries are
# $\frac{\partial \hat x}{\partial P}(-[q]_\times)$, which equals $q \times \frac{\partial \hat
# x}{\partial P}$ written as a row. Analytic derivatives are exact and cheap; we check them
# against finite differences, as one always should.

# %%
J = reprojection_jacobian(projection.camera, world)
R0, h = projection.camera.R, 1e-6
p0 = np.array([projection.camera.fx, projection.camera.fy, projection.camera.ox,
               projection.camera.oy, 0.0, 0.0, 0.0, *projection.camera.T])


def predict(p):
    """Predicted image points (2N,) of the parameter vector p, with R = exp([w]x) R0."""
    cam = ck.Camera(*p[:4], Rotation.from_rotvec(p[4:7]).as_matrix() @ R0, p[7:10])
    return cam.project(world).ravel()


numeric = np.empty_like(J)
for j in range(10):
    e = np.zeros(10)
    e[j] = h * max(1.0, abs(p0[j]))
    numeric[:, j] = (predict(p0 + e) - predict(p0 - e)) / (2 * e[j])
worst = np.max(np.abs(J - numeric) / np.abs(numeric).max(axis=0))
print("columns:", parameter_names(0))
print(f"analytic and finite-difference Jacobians agree, worst relative error < 1e-6: "
      f"{worst < 1e-6}")

# %% [markdown]
# ## Exercise 2 — one row of the Jacobian (2 points)
#
# Write the row of $\hat x$ for one point, in the order
# $(f_x, f_y, o_x, o_y, w_1, w_2, w_3, T_x, T_y, T_z)$, at $w = 0$ (the turn is about the
# camera's current rotation `camera.R`).

# %% nbgrader={"grade": false, "grade_id": "nb07_jacobian_solution", "locked": false, "schema_version": 3, "solution": true}
def jacobian_row_student(camera, point):
    """Derivatives of the predicted x_im of one world point with respect to the parameters.

    Parameters
    ----------
    camera : calibkit.Camera
        Without distortion; the rotation parameters are a small turn w about its axes,
        R = exp([w]x) camera.R, at w = 0.
    point : (3,) ndarray
        The world point (mm).

    Returns
    -------
    (10,) ndarray
        d x_im / d (fx, fy, ox, oy, w1, w2, w3, Tx, Ty, Tz).
    """
    ### BEGIN SOLUTION
    q = camera.R @ point
    X, Y, Z = q + camera.T
    dP = np.array([-camera.fx / Z, 0.0, camera.fx * X / Z**2])
    return np.concatenate([[-X / Z, 0.0, 1.0, 0.0], np.cross(q, dP), dP])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb07_jacobian_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb07.check_jacobian_row(jacobian_row_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb07.check_jacobian_row(jacobian_row_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 4. Levenberg-Marquardt
#
# With $r$ and $J$, a Gauss-Newton step solves the linearised problem
# $\min_\delta \|r + J\delta\|^2$, i.e. $J^T J\, \delta = -J^T r$ — the least-squares problem
# of §2.2.3 again, now once per iteration. Levenberg-Marquardt adds
# $\lambda\,\mathrm{diag}(J^T J)$ to $J^T J$: a large $\lambda$ takes short, safe steps
# downhill, a small one full Gauss-Newton steps, and $\lambda$ adapts to how well the
# linearisation predicted the last step. `calibkit.beyond.refine.refine` runs calibkit's own
# Levenberg-Marquardt on $r$ and $J$ (the solver that `refine_batch` runs on thousands of
# trials at once) and returns a `Calibration`.
#
# **Predict first.** Start the refinement once from the direct method's camera and once from
# the projection matrix method's. Will the two runs end at the same camera? Will the refined
# camera be closer to the truth than both linear ones in every parameter?

# %%
from_direct = refine(direct, world, image)
from_projection = refine(projection, world, image)
same = max(abs(from_direct.camera.fx - from_projection.camera.fx),
           abs(from_direct.camera.ox - from_projection.camera.ox))
print(f"refined RMS: {from_projection.rms:.4f} px (direct start: {from_direct.rms:.4f} px)")
print(f"the two starts reach the same minimum (f_x and o_x within 1e-6 px): {same < 1e-6}")
print("both runs converged (status > 0):",
      from_projection.info["status"] > 0 and from_direct.info["status"] > 0)
print()
print(ck.comparison_table(camera, {"direct": direct, "projection": projection,
                                   "refined": from_projection}, digits=2))

# %% [markdown]
# <details><summary>Answer</summary>The same camera from both starts, yes; closer to the
# truth in every parameter, no, as the table shows.</details>
#
# The refined RMS, 0.542 px, is lower than either linear one, as it must be: it is the
# minimum of the very quantity both report. Being closest to the *data* does not make it
# closest to the *truth* in one sample: look at $o_y$, 35-36 px off for both the projection
# and the refined estimate. From 4.4 m the cube simply does not pin the centre down better
# than that; section 6 puts a number on it. (The direct method was *given* the true centre,
# so its $o_x, o_y$ have no error — an advantage no real calibration has — and yet its $f_x$
# is 53 px off.)
#
# Refinement also repairs a poor start. Give the direct method a centre offset by
# $(-16, +14)$ px, 21 px from the truth, as an inaccurate orthocenter could (notebook 04),
# and refine:

# %%
offset = np.array([-16.0, 14.0])
wrong = ck.calibrate_direct(world, image, camera.center + offset)
repaired = refine(wrong, world, image)
print(f"direct method with a centre {np.hypot(*offset):.1f} px off: RMS {wrong.rms:.3f} px, "
      f"o = ({wrong.camera.ox:.1f}, {wrong.camera.oy:.1f})")
print(f"after refinement:                        RMS {repaired.rms:.3f} px, "
      f"o = ({repaired.camera.ox:.1f}, {repaired.camera.oy:.1f})")

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
for ax, result, title in [(axes[0], wrong, "direct method, centre 21 px off"),
                          (axes[1], repaired, "after refinement")]:
    ck.plotting.setup_image_axes(ax, camera, title=f"{title}: RMS {result.rms:.2f} px")
    ax.plot(*image.T, ".", color=ck.plotting.COLORS["measured"], label="measured points")
    ax.quiver(*image.T, *(-result.residuals.T), angles="xy", scale_units="xy", scale=0.02,
              color=ck.plotting.COLORS["accent"], width=0.004, label="residual x 50")
    ax.legend(loc="lower left")
plt.show()

# %% [markdown]
# The residuals are drawn 50 times longer. The two panels differ less than one might expect
# (0.64 against 0.54 px): the pose absorbs most of a wrong centre, which is why a wrong
# centre is hard to see in the residuals of the direct method, and why it pays to let the
# centre move. After refinement the camera is the same one as from the other starts.

# %% [markdown]
# ## 5. Radial distortion
#
# Real lenses bend rays more at the edge of the field than at its centre. The simplest model,
# OpenCV's, scales the normalised coordinates $a = X/Z$, $b = Y/Z$ by a factor that grows with
# the distance from the optical axis:
#
# $$a_d = a\,(1 + k_1 r^2 + k_2 r^4),\quad b_d = b\,(1 + k_1 r^2 + k_2 r^4),\quad
#   r^2 = a^2 + b^2,$$
#
# and then $x_{im} = o_x - f_x a_d$, $y_{im} = o_y - f_y b_d$. $k_1 < 0$ pulls the edges in
# (barrel), $k_1 > 0$ pushes them out (pincushion). `Camera(..., k1=, k2=)` projects this way,
# and `refine(..., radial=1)` (or `2`) estimates $k_1$ (and $k_2$) with the rest.
#
# The chapter's camera sees the cube in a narrow field ($r \le 0.14$), where distortion is
# weak and hard to tell apart from the focal length. A camera 2.5 m away sees more of it.
#
# **Predict first.** The camera below has $k_1 = -0.4$ and 0.2 px of noise. Refined without a
# distortion term, will its residuals look like noise, only larger, or will they show a
# pattern? Where in the image will they be largest?

# %%
near = ck.chapter_camera(distance=2500.0).replace(k1=-0.4)
image_near = near.project(world) + rng.normal(0.0, 0.2, (len(world), 2))
start = ck.calibrate_projection(world, image_near)
pinhole = refine(start, world, image_near, radial=0)
radial1 = refine(start, world, image_near, radial=1)
print(f"true k1 = {near.k1:.2f}; largest r on the cube = "
      f"{np.max(np.hypot(*(near.to_camera(world)[:, :2] / near.depths(world)[:, None]).T)):.3f}")
print(f"pinhole refinement:   RMS {pinhole.rms:.3f} px")
print(f"with k1:              RMS {radial1.rms:.3f} px, k1 = {radial1.camera.k1:.3f}")
print(f"noise alone would leave RMS ~ {0.2 * np.sqrt(2) * np.sqrt((64 - 11) / 64):.2f} px "
      f"(0.2 px per coordinate, 11 parameters)")
for face, on_face in (("X_w = 0", world[:, 0] == 0), ("Y_w = 0", world[:, 1] == 0)):
    r_face = pinhole.residuals[on_face]
    print(f"pinhole residuals on the face {face} (mean x_im {image_near[on_face, 0].mean():.0f}"
          f" px): RMS {np.sqrt(np.mean(np.sum(r_face**2, axis=1))):.2f} px")

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
for ax, result, title in [(axes[0], pinhole, "pinhole model"), (axes[1], radial1, "with $k_1$")]:
    ck.plotting.setup_image_axes(ax, near, title=f"{title}: RMS {result.rms:.2f} px")
    ax.plot(*image_near.T, ".", color=ck.plotting.COLORS["measured"], label="measured points")
    ax.quiver(*image_near.T, *(-result.residuals.T), angles="xy", scale_units="xy",
              scale=0.01, color=ck.plotting.COLORS["accent"], width=0.004,
              label="residual x 100")
    ax.legend(loc="lower left")
plt.show()

# %%
def neighbour_agreement(residuals, points):
    """Mean cosine between each point's residual and that of its nearest neighbour."""
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(d, np.inf)
    other = residuals[d.argmin(axis=1)]
    cos = np.sum(residuals * other, axis=1) / (np.linalg.norm(residuals, axis=1)
                                                * np.linalg.norm(other, axis=1))
    return float(np.mean(cos))


for label, result in (("pinhole", pinhole), ("with k1", radial1)):
    print(f"{label:<8} mean cosine between neighbouring residuals: "
          f"{neighbour_agreement(result.residuals, image_near):+.2f}")

# %% [markdown]
# Without $k_1$ the residuals (drawn 100 times longer) are more than twice what the noise
# alone leaves, and systematic: neighbouring points err the same way (the mean cosine between
# a point's residual and its nearest neighbour's is +0.45, against -0.11 with $k_1$, where
# what is left is noise), and they are larger
# on the face $Y_w = 0$, the right one in the image. The pinhole model has no way to bend its
# lines. With $k_1$ the RMS drops to what 0.2 px of noise per coordinate leaves by itself,
# and $k_1$ comes out near the true $-0.4$.
#
# ### The same minimum as OpenCV
#
# `cv2.calibrateCamera` minimises the same error with the same model when told to: our target
# is not flat, so it needs an initial guess (`CALIB_USE_INTRINSIC_GUESS`, and we also pass the
# pose, `CALIB_USE_EXTRINSIC_GUESS`), no tangential terms (`CALIB_ZERO_TANGENT_DIST`), no
# $k_3$ and here no $k_2$ (`CALIB_FIX_K3`, `CALIB_FIX_K2`). OpenCV's frame differs from the
# chapter's by a half turn about the optical axis; `Camera.to_opencv` and `from_opencv` map
# between them.

# %%
K, R_cv, t_cv = start.camera.to_opencv()
flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_USE_EXTRINSIC_GUESS
         | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K3 | cv2.CALIB_FIX_K2)
rms_cv, K_cv, dist_cv, rvecs, tvecs = cv2.calibrateCamera(
    [world], [image_near], (512, 512), K.copy(), np.zeros(5), [cv2.Rodrigues(R_cv)[0]],
    [t_cv.reshape(3, 1)], flags=flags,
    criteria=(cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 1000, 1e-16))
opencv_camera = ck.Camera.from_opencv(K_cv, rvecs[0], tvecs[0], dist_cv.ravel()[:4])
ours = np.array([radial1.camera.fx, radial1.camera.fy, radial1.camera.ox, radial1.camera.oy,
                 *radial1.camera.T, radial1.camera.k1])
theirs = np.array([opencv_camera.fx, opencv_camera.fy, opencv_camera.ox, opencv_camera.oy,
                   *opencv_camera.T, opencv_camera.k1])
print(f"OpenCV RMS {rms_cv:.4f} px, ours {radial1.rms:.4f} px; "
      f"equal to 1e-6 (relative): {abs(rms_cv - radial1.rms) < 1e-6 * rms_cv}")
print(f"every parameter equal to 1e-4 (relative): "
      f"{np.all(np.abs(ours - theirs) <= 1e-4 * np.abs(theirs))}")

# %% [markdown]
# ## 6. How good is good: standard errors
#
# A refined camera is an estimate; another photograph, with other noise, would give another.
# How far would it move? Linearise: a small change $n$ of the measurements moves the
# least-squares solution by $\delta = -(J^TJ)^{-1}J^T n$. If each coordinate carries
# independent noise of variance $\sigma^2$, the covariance of the estimate is
#
# $$\Sigma = \sigma^2 (J^T J)^{-1}.$$
#
# We do not know $\sigma$, but the residuals do: $\hat\sigma^2 = \|r\|^2/(2N - p)$, with
# $2N - p$ degrees of freedom ($2N = 64$ coordinates, $p = 10$ parameters, so 54). The square
# roots of the diagonal of $\Sigma$ are the *standard errors*. Classic calibration toolboxes
# (Bouguet's, Heikkilä's) print three of them, $\pm 3\sigma$, beside each parameter;
# `uncertainty_table` does the same, with the rotation as the chapter's angles.

# %%
cov = covariance(from_projection, world, image)
print(f"estimated noise: {cov.sigma:.3f} px per coordinate (the truth: 0.5 px)")
print()
print(uncertainty_table(from_projection, world, image, digits=3))

# %% [markdown]
# The noise estimate, 0.417 px, is low for a true 0.5 px: with 54 degrees of freedom
# $\hat\sigma$ itself is uncertain by about 10 %, and this sample is unlucky. Now read the first
# line: $f_x = 903.7 \pm 68.8$ px, nearly 8 % at three sigma, so the 27 px error of this
# estimate is unremarkable. Why so uncertain, when the image is fitted to half a pixel? The
# standard errors tell only half of the story; the other half is in the off-diagonal entries,
# the *correlations* $\Sigma_{ij}/(\sigma_i\sigma_j)$.

# %%
corr = cov.correlation()
fig, ax = plt.subplots(figsize=(6.2, 5.2))
im = ax.imshow(corr, cmap="RdBu_r", vmin=-1, vmax=1)
ax.set_xticks(range(10), cov.names)
ax.set_yticks(range(10), cov.names)
ax.set_title("correlation of the refined parameters")
ax.grid(False)
fig.colorbar(im, ax=ax, label="correlation coefficient")
plt.show()
print(f"correlation of fx and Tz: {corr[0, 9]:.3f}")
print(f"correlation of ox and Tx: {corr[2, 7]:.3f}")

# %% [markdown]
# Three blocks stand out: $f_x, f_y, T_z$; $o_x, w_2, T_x$; and $o_y, w_1, T_y$. In the
# second block, moving the centre sideways, panning the camera a little and shifting it
# sideways all slide the image of a distant cube the same way; the third is the same story
# vertically. Only the roll $w_3$, a turn about the optical axis, has nothing to trade with.
# The first block is the subject of the question below.

# %% [markdown]
# ## Exercise 3 — reading a covariance (2 points)
#
# A correlation near $+1$ means that two parameters err together. Then a combination of them
# can be far better known than either. Given the covariance matrix $\Sigma$ of the parameters
# $(f_x, f_y, o_x, o_y, w_1, w_2, w_3, T_x, T_y, T_z)$, possibly followed by distortion terms
# $k_1$ (and $k_2$), and the values of $f_x$ and $T_z$, return
#
# - the standard error of the ratio $f_x/T_z$ (in px/mm), to first order: for a function $g$
#   of the parameters, $\mathrm{var}\,g \approx \nabla g^T\, \Sigma\, \nabla g$;
# - the correlation of $f_x$ and $T_z$.

# %% nbgrader={"grade": false, "grade_id": "nb07_reading_solution", "locked": false, "schema_version": 3, "solution": true}
def ratio_error_student(matrix, fx, Tz):
    """How well the covariance says f_x / T_z is known, and how f_x and T_z are correlated.

    Parameters
    ----------
    matrix : (p, p) ndarray
        Covariance of (fx, fy, ox, oy, w1, w2, w3, Tx, Ty, Tz[, k1[, k2]]), p = 10, 11 or 12.
    fx : float
        The focal length f_x (px).
    Tz : float
        The translation T_z (mm).

    Returns
    -------
    (standard_error, correlation) : two floats
        The standard error of fx / Tz (px/mm) and the correlation coefficient of fx and Tz.
    """
    ### BEGIN SOLUTION
    C = np.asarray(matrix, dtype=float)
    grad = np.array([1.0 / Tz, -fx / Tz**2])              # d(fx/Tz)/d(fx, Tz)
    block = C[np.ix_([0, 9], [0, 9])]
    return float(np.sqrt(grad @ block @ grad)), float(block[0, 1] / np.sqrt(block[0, 0]
                                                                           * block[1, 1]))
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb07_reading_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb07.check_reading(ratio_error_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb07.check_reading(ratio_error_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# For the refined camera of section 4 the library's numbers say the same: the ratio is known
# several times better, relatively, than $f_x$ alone.

# %%
c_fx = from_projection.camera
se = cov.standard_errors
grad = np.array([1.0 / c_fx.T[2], -c_fx.fx / c_fx.T[2] ** 2])
se_ratio = np.sqrt(grad @ cov.matrix[np.ix_([0, 9], [0, 9])] @ grad)
print(f"f_x known to {100 * se[0] / c_fx.fx:.1f} %, T_z to {100 * se[9] / c_fx.T[2]:.1f} %, "
      f"f_x/T_z to {100 * se_ratio * c_fx.T[2] / c_fx.fx:.2f} %")

# %% [markdown]
# **Question (written, 2 points).** The correlation of $f_x$ and $T_z$ is 0.99 here. Explain in
# two or three sentences, from eq. (1), why it is so close to $+1$. Then predict: if the camera
# came to 2.6 m or to 1.8 m from the cube (same target, same noise), would the correlation
# rise or fall, and roughly how much? Check your prediction with
# `ck.uncertainty.cramer_rao_bound(ck.chapter_camera(distance=...), world, 0.5).correlation()`
# and report the numbers.

# %% [markdown] nbgrader={"grade": true, "grade_id": "nb07_correlation_answer", "locked": false, "points": 2, "schema_version": 3, "solution": true}
# **Model answer.** By eq. (1), $x_{im} - o_x = -f_x X/Z$ with $Z = T_z + R_3 \cdot P_w$. The
# cube is small against its distance, so $Z \approx T_z$ for every point and the image depends
# almost only on $f_x/T_z$: a longer focal length with a proportionally larger distance gives
# nearly the same pixels, and the two errors move together. Only the spread of the depths
# across the cube (about 1 m against 4 m) tells them apart. Closer, the relative depth
# differences grow, so the correlation falls: the bound gives 0.993 at the chapter's distance,
# 0.980 at 2.6 m and 0.953 at 1.8 m (a deeper target or a wider lens would work the same way).

# %% [markdown]
# ## 7. The Cramér-Rao bound: could any method do better?
#
# The same formula evaluated at the **true** camera with the **true** noise,
# $\sigma^2 (J^T J)^{-1}$, is the Cramér-Rao bound: no unbiased estimator, however clever, has
# a smaller variance. An estimator's *efficiency* is bound over mean squared error, per
# parameter. For an *unbiased* estimator 1 is the best possible; maximum likelihood — our
# refinement — reaches 1 as the noise goes to zero, and the linear methods do not aim at it.
# For a biased one the number can exceed 1, which is the caution that follows.
#
# A caution about "best". The bound limits the variance of *unbiased* estimators. A biased
# estimator can have a mean squared error below the bound (shrinking towards a lucky guess
# does it), so an efficiency above 1 is possible and does not mean "better than the best".
# Read an efficiency near 1 as "as good as the unbiased best", and always look at the bias
# too: the direct method's is large (notebook 06).
#
# For the comparison the rotation must be described the same way everywhere: an estimate's
# rotation error is the rotation vector $w$ of $R_{est} R_{true}^T$, the small turn (about the
# camera's axes) that carries the truth to the estimate — the $w$ of the bound.
#
# **Predict first.** Which method will come closest to the bound (efficiency near 1), and
# for which parameter will the projection matrix method lose most?
#
# A Monte Carlo run: 4000 noisy images of the cube, each calibrated by the direct method (true
# centre, 1000 of them), the projection matrix method with and without Hartley normalisation,
# and the refinement. The refinement of all trials runs at once, as stacked arrays
# (`refine_batch`), which is several times faster than calling OpenCV once per trial.

# %%
study = efficiency_study(camera, world, sigma=0.5, trials=4000, seed=2024, linear_trials=1000)
columns = {"refined": "refined", "direct (true centre)": "direct (a)",
           "projection": "projection", "projection (raw)": "proj. raw"}
ratio = study.predicted_over_observed()
print("efficiency = bound / mean squared error, per parameter (w1..w3 in degrees)")
print(f"{'':<6}{'bound sd':>10}" + "".join(f"{c:>12}" for c in columns.values())
      + f"{'pred/obs':>10}")
for name in study.names:
    scale = np.degrees(1.0) if name.startswith("w") else 1.0
    cells = [study.efficiencies[m].get(name) for m in columns]
    print(f"{name:<6}{study.bound.as_dict()[name] * scale:>10.2f}"
          + "".join(f"{'known':>12}" if e is None else f"{e:>12.2f}" for e in cells)
          + f"{ratio[name]:>10.2f}")
known = study.bound_known_center.as_dict()
print("the bound for a method that is told the centre (the direct method's yardstick):")
print("  " + ", ".join(f"{n} {known[n] * (np.degrees(1.0) if n.startswith('w') else 1.0):.2f}"
                       for n in study.names if n in known))

# %% [markdown]
# Read the columns. The refined estimate comes close to the bound everywhere (its column is
# near 1; with 4000 trials an efficiency is uncertain by about $\pm 0.02$). The projection
# method is
# nearly as good for $f_x, f_y, T_z$ but loses 20-25 % on $o_x, T_x$ and 70 % on the roll
# $w_3$. The direct method, scored against the bound that knows the centre (the last lines
# above; for $f_x$ 28.46 px instead of 29.47), is far
# behind on most parameters even though it was handed the true centre (its $f_x$ is also
# biased, by about $-40$ px; see the histogram below). Normalisation helps the projection
# method, a little.
#
# The last column divides the *predicted* standard error (from each trial's own residuals
# and Jacobian) by the observed spread: within a few per cent of 1, so the $\pm 3\sigma$ table
# of section 6 can be trusted.
#
# One caution. At 0.5 px the linearisation behind the bound is not yet exact ($f_x$ is
# uncertain by 3 %), so efficiencies a little below 1, the roll's in particular (its bound
# is 25 times tighter than that of the other two turns), show second-order effects as much as
# the method; how far below even depends on how the rotation is written down.

# %%
d_ref = study.deviations["refined"][:, 0]
d_proj = study.deviations["projection"][:, 0]
d_dir = study.deviations["direct (true centre)"][:, 0]
s_crb = study.bound.as_dict()["fx"]
bins = np.linspace(-150, 150, 61)
grid = np.linspace(-150, 150, 301)
fig, ax = plt.subplots(figsize=(8, 4.4))
ax.hist(d_dir, bins, density=True, histtype="step", lw=1.6, label="direct (true centre)")
ax.hist(d_proj, bins, density=True, histtype="step", lw=1.6, label="projection")
ax.hist(d_ref, bins, density=True, histtype="step", lw=1.6, label="refined")
ax.plot(grid, np.exp(-0.5 * (grid / s_crb) ** 2) / (s_crb * np.sqrt(2 * np.pi)), "k--",
        label=f"Cramér-Rao bound, $\\sigma$ = {s_crb:.1f} px")
ax.set_xlabel("$f_x$ estimate minus truth (px)")
ax.set_ylabel("probability density (1/px)")
ax.set_title("spread of $f_x$ over 4000 trials (1000 for the direct method), 0.5 px noise")
ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))       # beside the histograms
plt.show()

# %% [markdown]
# ## Summary
#
# - The linear methods minimise algebraic errors. Minimising the reprojection error over all
#   ten parameters (plus distortion) gives the maximum-likelihood camera; either linear method
#   is a good enough start, and a wrong image centre is repaired on the way.
# - The rotation is refined as a small turn $w$ on top of a reference rotation, with the
#   Jacobian $-[R P_w]_\times$: no angles, no gimbal lock.
# - Radial distortion leaves a radial pattern in the residuals; $k_1$ (and $k_2$) remove it.
#   The result equals OpenCV's `calibrateCamera` on the same model.
# - $\hat\sigma^2 (J^T J)^{-1}$ gives standard errors that match the observed spread; at the
#   truth it is the Cramér-Rao bound, which the refinement nearly reaches at 0.5 px and the
#   linear methods do not.
#
# ### Self-check
#
# 1. A refined camera has an RMS of 0.70 px on 32 points with 0.5 px of noise per coordinate. Is
#    the model fine, or is something missing?
#    <details><summary>Answer</summary>Fine: noise alone leaves about $0.5\sqrt2\sqrt{54/64} \approx
#    0.65$ px per point; the RMS is per point, the noise per coordinate.</details>
# 2. Why is the turn refined as $R = \exp([w]_\times) R_0$ with $w$ near 0, and not as the three
#    angles $\alpha, \beta, \gamma$?
#    <details><summary>Answer</summary>Angles have gimbal lock and mix the axes; a small turn about
#    the camera's own axes is well behaved everywhere and its Jacobian is simply $-[R
#    P_w]_\times$.</details>
# 3. After a pinhole fit, the measured points near the edges of the image lie farther from the
#    centre than the predicted ones, and the residuals are small in the middle. What do you add to
#    the model, and what sign do you expect?
#    <details><summary>Answer</summary>Radial distortion $k_1$ (then $k_2$). The lens pushes the
#    edges out: pincushion, $k_1 > 0$. Edges pulled in (barrel, the pattern of section 5) would mean
#    $k_1 < 0$.</details>
# 4. An estimator has efficiency 1.1 for $f_x$. Is it better than the best possible?
#    <details><summary>Answer</summary>No: the bound holds for unbiased estimators. A value above 1
#    means a biased estimator whose bias happens to pay here; look at its bias.</details>
#
# ### Common mistakes (what the feedback of the exercises names)
#
# - Measured minus predicted where the text asks for predicted minus measured, or an (N, 2)
#   array instead of the flat vector $(x_1, y_1, x_2, \dots)$.
# - The small turn on the wrong side ($R_0 \exp([w]_\times)$), or $w$ read as degrees.
# - OpenCV's $x = o_x + f_x X/Z$ instead of the chapter's minus sign.
# - $P = R P_w + T$ in place of $q = R P_w$ in the rotation columns of the Jacobian.
# - Propagating an error to $f_x/T_z$ without the covariance term, or with its sign wrong.
# - Variances for standard errors, or a correlation divided by the variances.
# - Comparing a per-point RMS with a per-coordinate noise level.
#
# **What comes next.** Notebook 08 leaves the virtual cube: a college building photographed
# three times, a real two-plane target with a real lens, and a synthetic data set with a
# known truth in Tsai's distortion model.
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §2.1 and §2.6.2 (what the linear methods leave out: distortion, the best fit to the pixels).
# - E. Trucco and A. Verri, *Introductory Techniques for 3-D Computer Vision*, Prentice Hall
#   1998, ch. 6 (camera calibration: the direct method and the projection matrix).
# - R. Y. Tsai, "A versatile camera calibration technique for high-accuracy 3D machine vision
#   metrology using off-the-shelf TV cameras and lenses", *IEEE J. Robotics and Automation*
#   3(4), 1987.
# - R. I. Hartley, "In defense of the eight-point algorithm", *IEEE PAMI* 19(6), 1997
#   (normalising the data before the SVD).
# - J. Heikkilä and O. Silvén, "A four-step camera calibration procedure with implicit image
#   correction", *CVPR* 1997.
# - Z. Zhang, "A flexible new technique for camera calibration", *IEEE PAMI* 22(11), 2000.
# - R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., Cambridge
#   University Press 2004, ch. 7 (computing the camera matrix) and 8 (more single-view
#   geometry: vanishing points, the image of the absolute conic).
# - J.-Y. Bouguet, *Camera Calibration Toolbox for Matlab*, Caltech.
# - OpenCV, the `calib3d` module (camera calibration and 3D reconstruction).
# - K. Levenberg (1944) and D. W. Marquardt, "An algorithm for least-squares estimation of
#   nonlinear parameters", *J. SIAM* 11(2), 1963.
#
# **Further research (leaves the chapter).** Our refinement treats the 3D points as exact. Real
# targets are not (notebook 06, section 5): read how *bundle adjustment* with uncertain
# control points (Hartley and Zisserman, appendix A6; mrcal's documentation on "board
# deformation") adds the 3D coordinates as parameters with a prior of their tolerance, then
# extend `refine` for the cube with 1 mm of 3D noise and compare its $f_x$ spread with this
# notebook's. When does modelling the target's error pay off?
