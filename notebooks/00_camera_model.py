# %% [markdown]
# # 00 — The camera model: from a point on the cube to a pixel
#
# Calibration asks one question: given an image of a target whose 3D geometry we know, what are
# the camera's parameters? Before we can answer it we need the forward direction — how a camera
# with *known* parameters turns a world point into a pixel. That is this notebook.
#
# **You will learn to**
#
# - name the four coordinate systems of the camera model and the two groups of parameters
#   (chapter §1.2);
# - build the chapter's virtual calibration cube and virtual camera (§5.2 a-b), the data that
#   every later notebook calibrates;
# - project world points to pixels with eq. (1), and compute the effective focal lengths of
#   eq. (2) from a data sheet;
# - read the chapter's sign conventions and translate them to and from OpenCV's.
#
# **You need** Python and numpy (arrays, `@` for matrix products). No earlier notebook.
#
# Throughout the course points are *rows*: `world` has shape `(N, 3)` in mm, `image` has
# shape `(N, 2)` in pixels.

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $P_w = (X_w, Y_w, Z_w)$ | a world point, mm | 02-06: $(X_i, Y_i, Z_i)$ is control point $i$ in world coordinates |
# > | $P = (X, Y, Z)$ | the same point in camera coordinates, mm; $Z$ is its depth | 06: $Z_i$ the depth of point $i$ |
# > | $p = (x, y)$ | the point on the image plane, mm | 02-04: $(x, y)$ or $(x', y')$ are *pixels* measured from the centre; 05: raw pixels in eq. (32) |
# > | $(x_{im}, y_{im})$ | pixel coordinates, origin top-left | 10 (Zhang, OpenCV): $(u, v)$ |
# > | $f$; $f_x, f_y$ | focal length (mm); effective focal lengths $f/s_x$, $f/s_y$ (px, eq. 2) | 10 (Zhang): $\alpha, \beta$ stand for $f_x, f_y$ |
# > | $s_x, s_y$ | width and height of one pixel, mm | 03: $s$ is the sign of §2.4.3; 05: $s$ is the scale in $\hat M = sM$ |
# > | $o_x, o_y$ | the image centre, px | OpenCV: $c_x, c_y$; Zhang: $u_0, v_0$ |
# > | $\alpha$ | the aspect ratio $f_x/f_y = s_y/s_x$; in section 4 and Exercises 3-4 also the first rotation angle (code: `alpha`) | 10 (Zhang): $\alpha = f_x$ |
# > | $\beta, \gamma$ | the second and third rotation angles (only in section 4 and Exercises 3-4) | 02-03: $\gamma$ is the unknown scale of $\bar v$ (eq. 5, 20); 10: Zhang's $\beta = f_y$ and skew $\gamma$ |
# > | $R, T$ | rotation and translation, world to camera: $P = R P_w + T$ | OpenCV: $R_{cv} = DR$, $t_{cv} = DT$ (section 6) |
# > | $D$ | $\mathrm{diag}(-1, -1, 1)$, the half turn about the optical axis | |
# >
# > Comparison tables later in the course print the rotation angles as "rot. angle a, b, c" so
# > that "alpha" there always means $f_x/f_y$. The signs of every method are collected in
# > [Signs in one page](#signs-in-one-page), section 8 of this notebook.

# %%
# %matplotlib inline
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

import calibkit as ck

ck.plotting.use_style()
np.set_printoptions(precision=3, suppress=True)

# %% [markdown]
# ## 1. The problem (§1.1)
#
# A calibration target is an object with accurately known 3D points on it, the *control
# points*. We photograph it, find the control points in the image, and so obtain pairs
# $(X_w, Y_w, Z_w)_i \leftrightarrow (x_{im}, y_{im})_i$. From those pairs we want the camera.
#
# The chapter gives three rules of thumb for the target:
#
# - the control points must **not all lie in one plane**, and should cover the field of view
#   (notebook 02 shows what a plane does to the equations; the chapter's own suggested pose
#   covers less than half of it, see the errata at the end of this notebook);
# - the target must be built an order or two *more* accurately than the calibration we hope
#   for: 0.01 mm of tolerance for 0.1 mm of accuracy;
# - the image points must be located to better than a pixel (corner detection, line fitting).
#
# A cube with a chessboard on two of its faces satisfies the first rule with room to spare:
# the two faces are perpendicular.

# %% [markdown]
# ## 2. Four coordinate systems, two groups of parameters (§1.2)
#
# One physical point has four descriptions:
#
# | system | point | unit | where its origin is |
# |---|---|---|---|
# | world | $P_w = (X_w, Y_w, Z_w)$ | mm | a corner of the cube, chosen by us |
# | camera | $P = (X, Y, Z)$ | mm | the centre of projection; $Z$ along the optical axis |
# | image plane | $p = (x, y)$ | mm | where the optical axis meets the sensor |
# | pixel frame | $p_{im} = (x_{im}, y_{im})$ | px | the top-left pixel; rows grow downwards |
#
# Two groups of parameters link them:
#
# - **extrinsic** — where the camera is and where it looks: a rotation $R$ (3 angles) and a
#   translation $T = (T_x, T_y, T_z)$, with $P = R P_w + T$. Six numbers.
# - **intrinsic** — what the camera does with the light: the focal length $f$, the pixel size
#   $(s_x, s_y)$, the image centre $(o_x, o_y)$ (and lens distortion, which the chapter and
#   this course neglect). Only the ratios $f_x = f/s_x$ and $f_y = f/s_y$ appear in the
#   equations, so there are four numbers: $f_x, f_y, o_x, o_y$ — or $f_x$, the aspect ratio
#   $\alpha = f_x/f_y = s_y/s_x$, and the centre.
#
# Ten numbers in all. Chained together, they give eq. (1):
#
# $$x_{im} - o_x = -f_x \frac{r_{11}X_w + r_{12}Y_w + r_{13}Z_w + T_x}{r_{31}X_w + r_{32}Y_w + r_{33}Z_w + T_z},
# \qquad
# y_{im} - o_y = -f_y \frac{r_{21}X_w + r_{22}Y_w + r_{23}Z_w + T_y}{r_{31}X_w + r_{32}Y_w + r_{33}Z_w + T_z}.$$
#
# The numerators are the camera coordinates $X$ and $Y$, the common denominator is the depth
# $Z$. Keep the two minus signs in mind; section 6 explains them.

# %% [markdown]
# The chapter's Figure 2 is missing from our copy; the sketch below draws its lower half for
# the chapter's camera: the pixel frame with its origin in the top-left corner and
# $y_{im}$ pointing down, and the image plane in mm with its origin at the centre
# $o = (o_x, o_y)$, where the optical axis meets the sensor. In the chapter's model the two
# frames point opposite ways, $x = -(x_{im} - o_x)\,s_x$ and $y = -(y_{im} - o_y)\,s_y$; with the
# pinhole projection $x = f X/Z$ this is exactly eq. (1). The orange box is one pixel, enlarged:
# $s_x$ wide and $s_y$ tall (the values of section 4).

# %%
fig, ax = plt.subplots(figsize=(6.5, 6.5))
ck.plotting.draw_image_frames(ax, ck.chapter_camera(), pixel_scale=(8.8 / 512, 6.6 / 512))
plt.show()

# %% [markdown]
# ## 3. The virtual calibration cube (§5.2 a)
#
# The chapter's project asks for a 1 m cube with chessboards on its sides (its Figure 1).
# `ck.calibration_cube()` builds one: the world origin at a corner, $Z_w$ up, a 5 x 5 board on
# the face $X_w = 0$ and another on the face $Y_w = 0$, each inside a 100 mm margin. The
# control points are the inner corners where four squares meet: 4 x 4 per face.

# %%
cube = ck.calibration_cube()
print(f"cube edge {cube.size:.0f} mm, squares {cube.square:.0f} mm, margin {cube.margin:.0f} mm")
print(f"control points: {len(cube.points)}  (face X_w = 0: {np.sum(cube.face == 'x')}, "
      f"face Y_w = 0: {np.sum(cube.face == 'y')})")
print("the first four, in mm:")
print(cube.points[:4])

# %% [markdown]
# The first points lie on the face $X_w = 0$, row by row: $Y_w$ grows by one square, 160 mm,
# from one point to the next.

# %% [markdown]
# **Your turn (§5.2 a, not graded).** The chapter's project asks you to draw your cube with
# its control points marked. Do it before you look at ours: `cube.edges` holds the 12 edges
# as an array of shape (12, 2, 3) (two end points each), `cube.points` the 32 control points
# and `cube.face` which face each point lies on (`"x"` or `"y"`). Draw the edges as lines and
# the points of each face in its own colour. Our drawing is below your cell.

# %%
fig = plt.figure(figsize=(5.5, 5))
ax = fig.add_subplot(projection="3d")
ax.set(xlabel="X_w (mm)", ylabel="Y_w (mm)", zlabel="Z_w (mm)")
# your drawing here: the edges, then the points of each face

plt.show()

# %% [markdown]
# The reference drawing (`ck.plotting.draw_cube_3d`):

# %%
fig = plt.figure(figsize=(5.5, 5))
ax = fig.add_subplot(projection="3d")
ck.plotting.draw_cube_3d(ax, cube, title="reference: the cube and its 32 control points")
plt.show()

# %% [markdown]
# ## 4. The virtual camera, from its data sheet (§5.2 b)
#
# The chapter's camera: a 16 mm lens, an image of 512 x 512 pixels and a sensor of
# 8.8 mm x 6.6 mm. One pixel is therefore $s_x = 8.8/512$ mm wide and $s_y = 6.6/512$ mm tall —
# the pixels are not square. Eq. (2) turns the focal length into pixel units, once per axis:

# %%
f = 16.0                                  # mm
pixel_size = (8.8 / 512, 6.6 / 512)       # mm per pixel: sensor width / columns, height / rows
image_size = (512, 512)                   # px, columns x rows
sheet = ck.Camera.from_sensor(f, pixel_size, image_size, np.eye(3), [0.0, 0.0, 4000.0])
print(f"pixel size  s_x = {1000 * pixel_size[0]:.3f} um, s_y = {1000 * pixel_size[1]:.3f} um")
print(f"f_x = {sheet.fx:.3f} px, f_y = {sheet.fy:.3f} px, "
      f"aspect ratio alpha = f_x/f_y = {sheet.aspect_ratio:.3f}")

# %% [markdown]
# A focal length of about 931 pixels horizontally and 1241 vertically: a 1 m object seen from
# 4 m spans about $931 \cdot 1000/4000 \approx 233$ pixels across.
#
# Now the pose. The chapter suggests "4 m away, tilted 30°". We put the camera 4.4 m from a
# point near the middle of the cube, 30° above the horizontal, at an azimuth of 40° — between
# the two chessboard faces, so it sees both. `ck.look_at(eye, target)` returns the $R$ and $T$
# of a camera at `eye` whose optical axis points at `target`:

# %%
aim = np.array([500.0, 500.0, 450.0])
tilt, azimuth, distance = np.radians(30.0), np.radians(40.0), 4400.0
eye = aim + distance * np.array([-np.sin(azimuth) * np.cos(tilt),
                                 -np.cos(azimuth) * np.cos(tilt),
                                 np.sin(tilt)])
R, T = ck.look_at(eye, aim)
camera = ck.Camera.from_sensor(f, pixel_size, image_size, R, T)

print(camera)
print("centre of projection (world, mm):", np.round(camera.position, 1))
print("same as ck.chapter_camera():",
      np.allclose(camera.projection_matrix(), ck.chapter_camera().projection_matrix()))

# %% [markdown]
# `ck.chapter_camera()` is this camera, ready-made; later notebooks use it. Its rotation can be
# written as three angles, turns of $\alpha$, $\beta$, $\gamma$ about the fixed world $X$, $Y$
# and $Z$ axes, $R = R_z(\gamma) R_y(\beta) R_x(\alpha)$ (the chapter leaves the convention
# open; this is the course's):

# %%
angles = camera.angles(degrees=True)
print("rotation angles alpha, beta, gamma (degrees):", np.round(angles, 2))
R_again = ck.rotation_from_angles(*angles, degrees=True)
print("R rebuilt from the angles:", np.allclose(R_again, camera.R))
print("R is a rotation: R^T R = I:", np.allclose(camera.R.T @ camera.R, np.eye(3)),
      f"det R = {np.linalg.det(camera.R):.3f}")

# %% [markdown]
# The rows of $R$ are the camera's own axes written in world coordinates. The figure below
# shows them at the camera's centre (labelled $X_c, Y_c, Z_c$), with a small pyramid — the
# *viewing frustum* — spanned by the four corners of the image. On the left, the chapter's
# Figure 1: the cube with its control points, coloured by face.

# %%
fig = plt.figure(figsize=(11, 5))
ax = fig.add_subplot(1, 2, 1, projection="3d")
ck.plotting.draw_cube_3d(ax, cube, title="Figure 1: the calibration cube (32 control points)")
ax = fig.add_subplot(1, 2, 2, projection="3d")
ck.plotting.draw_cube_3d(ax, cube, camera, title="the cube and the chapter's camera")
plt.show()

# %% [markdown]
# ## 5. Eq. (1), one step at a time
#
# Take one control point and follow it through the camera. First into camera coordinates,
# $P = R P_w + T$; its depth $Z$ must be positive — in front of the camera:

# %%
Pw = cube.points[5]
P = camera.R @ Pw + camera.T
X, Y, Z = P
print("world point P_w (mm):   ", Pw)
print("camera point P (mm):    ", np.round(P, 1))

# %% [markdown]
# About 4 m in front of the camera, as planned. Then divide by the depth and scale by the
# effective focal lengths — with the chapter's minus signs — and shift by the image centre:

# %%
x_prime, y_prime = -camera.fx * X / Z, -camera.fy * Y / Z
x_im, y_im = camera.ox + x_prime, camera.oy + y_prime
print(f"x' = {x_prime:.3f} px, y' = {y_prime:.3f} px (relative to the centre)")
print(f"(x_im, y_im) = ({x_im:.3f}, {y_im:.3f}) px")
print("camera.project agrees:", np.allclose(camera.project(Pw[None]), [x_im, y_im]))

# %% [markdown]
# `Camera.project` does the same for all points at once. Drawing every control point, every
# black square and the cube's edges this way gives the chapter's Figure 7, the image the
# calibration will start from:

# %%
image = camera.project(cube.points)
print(f"{len(image)} image points; x_im from {image[:, 0].min():.1f} to {image[:, 0].max():.1f}, "
      f"y_im from {image[:, 1].min():.1f} to {image[:, 1].max():.1f} px")

fig, ax = plt.subplots(figsize=(6, 6))
ck.plotting.draw_image(ax, camera, cube, title="Figure 7: the cube seen by the chapter's camera")
plt.show()

# %% [markdown]
# The board on $X_w = 0$ (blue points) appears on the left, the board on $Y_w = 0$ (red) on
# the right, and the top of the cube is visible because the camera looks down. The image is
# drawn as a screen shows it: $y_{im}$ grows *downwards*.
#
# `Camera.project` refuses a point with $Z \le 0$: such a point is behind the camera and eq. (1)
# would give it a meaningless "image". Check `camera.depths(world)` first when a pose may be
# extreme:

# %%
behind = ck.widgets.posed_camera(pan=180.0)        # the same camera turned round
print("depths of the first three points (mm):", np.round(behind.depths(cube.points[:3]), 1))
try:
    behind.project(cube.points)
except ValueError as error:
    print("ValueError:", error)

# %% [markdown]
# ## 6. Conventions: the chapter's minus signs, and OpenCV
#
# **Predict first.** Put a point 4 m straight ahead of the camera and 30 cm along the
# camera's own $+X_c$ axis. Where does it land: left or right of the image centre, above or
# below, and about how many pixels away? And a point 30 cm along $+Y_c$? Use eq. (1) and the
# focal lengths of section 4, write your answer down, then run the cell below.

# %%
c = camera.position
for name, axis, k in (("X_c", camera.R[0], 0), ("Y_c", camera.R[1], 1)):
    p = c + 4000.0 * camera.R[2] + 300.0 * axis     # 4 m ahead, 30 cm along the axis
    moved = camera.project(p[None])[0] - camera.center
    print(f"30 cm along +{name}: {'xy'[k]}_im - o_{'xy'[k]} = {moved[k]:+.1f} px; "
          f"the other pixel coordinate unchanged: {abs(moved[1 - k]) < 1e-6}")

# %% [markdown]
# <details><summary>Answer</summary>
#
# Along $+X_c$ the point lands $f_x \cdot 300/4000 pprox 69.8$ px to the **left** of the
# centre ($x_{im}$ decreases); along $+Y_c$ it lands $f_y \cdot 300/4000 pprox 93.1$ px
# **up** ($y_{im}$ decreases, rows count downwards). The two distances differ because
# $f_y > f_x$. If you said "right" and "down", you used OpenCV's convention (below).
# </details>
#
# **What the minus signs mean.** Eq. (1) says that a point with $X > 0$ lands at
# $x_{im} < o_x$, on the *left* of the image centre, and a point with $Y > 0$ lands at
# $y_{im} < o_y$, *above* the centre (rows count downwards). One way to read this: the pixel
# axes point against the camera's $X$ and $Y$ axes. Another: in a pinhole camera the image
# forms *behind* the pinhole, turned by 180° (upside down *and* left for right, which is a
# half turn, not a mirror image), and eq. (1) keeps that turn. Both readings describe the same
# model, and neither is forced: OpenCV writes the same camera without the signs (below). What
# matters is the convention itself, which says that in the chapter's model
#
# - the camera's $X$ axis points to the image's **left**,
# - its $Y$ axis points **up**,
# - its $Z$ axis points forward, into the scene.
#
# That is a right-handed frame (left x up = forward), and the two points above confirm it.
#
# **OpenCV** (and most computer-vision software) writes the same camera without the minus
# signs, $x = f_x X/Z + c_x$, $y = f_y Y/Z + c_y$, with
# $K = \begin{pmatrix} f_x & 0 & c_x \\ 0 & f_y & c_y \\ 0 & 0 & 1 \end{pmatrix}$.
# Its camera $X$ axis points right and $Y$ down. The two frames differ by a half turn about the
# optical axis, $D = \mathrm{diag}(-1, -1, 1)$:
#
# $$R_{cv} = D R, \qquad t_{cv} = D T, \qquad f_x, f_y, c_x = o_x, c_y = o_y \text{ unchanged.}$$
#
# `Camera.to_opencv()` returns $(K, R_{cv}, t_{cv})$. Projecting with OpenCV's formula and
# those gives the same pixels:

# %%
K, R_cv, t_cv = camera.to_opencv()
print("K =\n", np.round(K, 3))
print("R_cv = D R:", np.allclose(R_cv, np.diag([-1.0, -1.0, 1.0]) @ camera.R))

P_cv = cube.points @ R_cv.T + t_cv
uvw = P_cv @ K.T
opencv_pixels = uvw[:, :2] / uvw[:, 2:]
print("max pixel difference < 1e-9:", np.abs(opencv_pixels - image).max() < 1e-9)
print("round trip through from_opencv:",
      np.allclose(ck.Camera.from_opencv(K, R_cv, t_cv).projection_matrix(),
                  camera.projection_matrix()))

# %% [markdown]
# Mixing the two is the classic mistake: OpenCV's $+f$ with the chapter's $R, T$ (or the other
# way round) sends every point to the other side of the image centre — the image turned by
# 180°. The
# grading of the exercise below recognises that answer and says so.

# %%
# OpenCV's +f fed the chapter's R and T: a camera built from OpenCV's parameters with
# R_cv = R and t_cv = T projects exactly that mix
mixed = ck.Camera.from_opencv(K, camera.R, camera.T).project(cube.points)
print("mixed = 2 o - correct:", np.allclose(mixed, 2 * camera.center - image))

fig, axes = plt.subplots(1, 2, figsize=(10, 5))
ck.plotting.draw_image(axes[0], camera, cube, legend=False,
                       title="eq. (1): chapter's R, T and -f")
ck.plotting.setup_image_axes(axes[1], camera, title="mixed: chapter's R, T with OpenCV's +f")
for face, color in ck.plotting.FACE_COLORS.items():
    sel = cube.face == face
    if sel.any():
        axes[1].plot(*mixed[sel].T, "o", color=color, label=f"face {face.upper()}")
axes[1].legend(loc="lower right")
plt.show()

# %% [markdown]
# **The world frame must be right-handed as well.** The cube's $X_w, Y_w, Z_w$ (with $Z_w$ up)
# form a right-handed frame, and so does the camera's, so the $R$ between them is a rotation,
# $\det R = +1$. Data in a *left-handed* world frame (one coordinate negated, as some public data
# sets store their points), or with the image axes flipped ($y \to -y$) or swapped
# ($(x, y) \to (y, x)$), are a mirror image of what any camera records: only a reflection,
# $\det R = -1$, fits them. calibkit's calibrations then raise `ck.MirrorImageError`, which says
# so and what to do: negate one world coordinate, or swap $x$ and $y$. Notebook 05 shows one.

# %% [markdown]
# ## Exercise 1 — project world points with eq. (1) (3 points)
#
# Write eq. (1) yourself. You get the intrinsic parameters as numbers and the pose as arrays;
# do not call `Camera.project` (that is the answer the grader compares with).

# %% nbgrader={"grade": false, "grade_id": "nb00_project_solution", "locked": false, "schema_version": 3, "solution": true}
def project_points_student(world, fx, fy, ox, oy, R, T):
    """Pixel coordinates of world points by the chapter's eq. (1).

    Parameters
    ----------
    world : (N, 3) ndarray
        World points (X_w, Y_w, Z_w) in mm, one per row, all in front of the camera.
    fx, fy : float
        Effective focal lengths f/s_x and f/s_y in pixels (eq. 2).
    ox, oy : float
        Image centre in pixels.
    R : (3, 3) ndarray
        World-to-camera rotation.
    T : (3,) ndarray
        World-to-camera translation in mm: P = R P_w + T.

    Returns
    -------
    (N, 2) ndarray
        One row (x_im, y_im) per world point, with the chapter's signs:
        x_im = o_x - f_x X/Z and y_im = o_y - f_y Y/Z.
    """
    ### BEGIN SOLUTION
    P = world @ R.T + T
    return np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy - fy * P[:, 1] / P[:, 2]])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb00_project_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb00.check_project_points(project_points_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb00.check_project_points(project_points_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Exercise 2 — effective focal lengths from a data sheet (2 points)
#
# Data sheets give the focal length in mm, the sensor's size in mm and the image's size in
# pixels. Turn them into $f_x$ and $f_y$ with eq. (2). Sizes come as (width, height): the
# sensor's width belongs to the image's columns, its height to the rows. The grader's images
# are not square and their pixels are not square either, so every mix-up shows.

# %% nbgrader={"grade": false, "grade_id": "nb00_focal_solution", "locked": false, "schema_version": 3, "solution": true}
def effective_focal_lengths_student(focal_length, sensor_size, image_size):
    """Effective focal lengths (f_x, f_y) in pixels, eq. (2).

    Parameters
    ----------
    focal_length : float
        f in mm.
    sensor_size : (width, height)
        Size of the sensor in mm.
    image_size : (width, height)
        Size of the image in pixels: (number of columns, number of rows).

    Returns
    -------
    (f_x, f_y) : a tuple, list or array of two floats
        f_x = f / s_x and f_y = f / s_y, where (s_x, s_y) is the size of one pixel in mm.
    """
    ### BEGIN SOLUTION
    sx = sensor_size[0] / image_size[0]
    sy = sensor_size[1] / image_size[1]
    return focal_length / sx, focal_length / sy
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb00_focal_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb00.check_effective_focal_lengths(effective_focal_lengths_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb00.check_effective_focal_lengths(effective_focal_lengths_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Exercise 3 — the rotation from its three angles (2 points)
#
# Section 4 wrote the camera's rotation as three turns about the fixed world axes: first
# $\alpha$ about $X$, then $\beta$ about $Y$, then $\gamma$ about $Z$, so that
# $R = R_z(\gamma)\,R_y(\beta)\,R_x(\alpha)$ (§5.2 b asks for the angles). Each elementary
# matrix turns a point counter-clockwise when its axis points at you: $R_z(\gamma)$ sends
# $(1, 0, 0)$ to $(\cos\gamma, \sin\gamma, 0)$. Build $R$ from the angles, in **radians**,
# without calling calibkit's `rotation_from_angles` (scipy's `Rotation` is allowed, if you find
# the right convention). The grader turns about all three axes at once, by angles that are
# not special, so the order of the product, a transpose, a wrong sign or a degree conversion
# each give a different matrix.

# %% nbgrader={"grade": false, "grade_id": "nb00_rotation_solution", "locked": false, "schema_version": 3, "solution": true}
def rotation_from_angles_student(alpha, beta, gamma):
    """R = R_z(gamma) R_y(beta) R_x(alpha), angles in radians, as a (3, 3) array."""
    ### BEGIN SOLUTION
    c, s = np.cos([alpha, beta, gamma]), np.sin([alpha, beta, gamma])
    turn_x = np.array([[1, 0, 0], [0, c[0], -s[0]], [0, s[0], c[0]]])
    turn_y = np.array([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
    turn_z = np.array([[c[2], -s[2], 0], [s[2], c[2], 0], [0, 0, 1]])
    return turn_z @ turn_y @ turn_x
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb00_rotation_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb00.check_rotation_from_angles(rotation_from_angles_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb00.check_rotation_from_angles(rotation_from_angles_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Exercise 4 — and back: the angles of a rotation, gimbal lock included (2 points)
#
# Now the other way: given $R$, find angles $(\alpha, \beta, \gamma)$ with
# $R = R_z(\gamma) R_y(\beta) R_x(\alpha)$. Multiply the three matrices out on paper and look
# at the bottom row and the first column: they give $\beta$ and, divided by $\cos\beta$, the
# other two angles (use `np.arctan2`, which knows the quadrant).
#
# When $\beta = \pm 90°$ ("gimbal lock") $\cos\beta = 0$, the turn about $X$ and the turn
# about $Z$ become turns about the same axis, and only their difference (or sum) is fixed. Those
# entries of $R$ are then all zero, so read the combination from the entries that are left and
# choose $\gamma = 0$. Any angles that rebuild $R$ get full points; the grader's cases include
# both locks. scipy's `Rotation.as_euler` does this whole step for you, so here it scores 0.

# %% nbgrader={"grade": false, "grade_id": "nb00_angles_solution", "locked": false, "schema_version": 3, "solution": true}
def angles_from_rotation_student(R):
    """Angles (alpha, beta, gamma) in radians with R = R_z(gamma) R_y(beta) R_x(alpha)."""
    ### BEGIN SOLUTION
    R = np.asarray(R, dtype=float)
    cos_beta = np.hypot(R[0, 0], R[1, 0])
    beta = np.arctan2(-R[2, 0], cos_beta)
    if cos_beta > 1e-9:
        return np.arctan2(R[2, 1], R[2, 2]), beta, np.arctan2(R[1, 0], R[0, 0])
    # lock: R[0, 1:] = (sin, cos) of alpha - gamma (beta = +90°) or -(sin, cos) of alpha + gamma
    side = 1.0 if beta > 0 else -1.0
    return np.arctan2(side * R[0, 1], side * R[0, 2]), beta, 0.0
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb00_angles_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb00.check_angles_from_rotation(angles_from_rotation_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb00.check_angles_from_rotation(angles_from_rotation_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Exercise 5 — the cube's control points (2 points)
#
# Section 3 took the cube from `ck.calibration_cube()`. Build its control points yourself from
# the cube's edge `size`, the number of squares per side `squares` and the blank `margin` around
# each board (§5.2 a): a board on the face $X_w = 0$ and one on the face $Y_w = 0$, each
# starting `margin` mm in from the cube's edges, and on each board the inner corners where four
# squares meet. Return one row $(X_w, Y_w, Z_w)$ per point; the order of the rows is yours.
# The grader tries cubes with other sizes, margins and numbers of squares.

# %% nbgrader={"grade": false, "grade_id": "nb00_cube_solution", "locked": false, "schema_version": 3, "solution": true}
def cube_points_student(size, squares, margin):
    """Control points (2 (squares - 1)^2, 3) of the cube's two boards, in mm, any order."""
    ### BEGIN SOLUTION
    side = (size - 2.0 * margin) / squares
    corners = [margin + side * k for k in range(1, squares)]
    rows = []
    for u in corners:
        for v in corners:
            rows.append([0.0, u, v])      # face X_w = 0
            rows.append([u, 0.0, v])      # face Y_w = 0
    return np.array(rows)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb00_cube_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb00.check_cube_points(cube_points_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb00.check_cube_points(cube_points_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 7. Turn and move the camera
#
# The image depends on all ten parameters at once. The widget below keeps the intrinsic ones
# and lets you change the pose: move the camera around the cube (distance, tilt above the
# horizontal, azimuth) and turn it about its own axes (pan left/right, pitch up/down, roll about
# the optical axis). `ck.widgets.posed_camera` makes the camera; `ck.widgets.cube_view`
# projects the points, or explains why it cannot when part of the cube is behind the camera.
#
# **Predict first.** Panning turns the camera about its own centre of projection, without
# moving it. Pan by 5° and then by 20°: does the cube's image only slide sideways, or does its
# shape change as well? And how many of the 32 control points stay in the 512 x 512 frame at
# 20°? Write your guess down; the cell below measures both.

# %%
base = ck.widgets.posed_camera().project(cube.points)
for pan in (5.0, 20.0):
    moved = ck.widgets.posed_camera(pan=pan).project(cube.points)
    shift = (moved - base).mean(axis=0)             # the best common slide
    change = np.linalg.norm(moved - base - shift, axis=1).max()
    inside = np.all((moved >= 0) & (moved <= 512), axis=1).sum()
    print(f"pan {pan:4.1f} deg: slide {shift[0]:+6.1f} px in x; what no slide explains: up to "
          f"{change:4.1f} px; {inside} of 32 points in the frame")

# %% [markdown]
# <details><summary>Answer</summary>
#
# The image does not just slide. A turn about the centre of projection maps the old image to
# the new one by a *homography* (notebook 10 meets them), which for a small turn is nearly a
# shift but stretches the picture more and more as the turn grows: no slide explains the
# new image to better than 1.9 px at 5° or 20.8 px at 20°, and at 20° only 8 of the 32
# points are still in the frame. What a pure rotation does keep is the *depth order*
# and every ray: no point hides behind another that it did not hide behind before.
# </details>
#
# Things to try in the widget: pan by 5° and by 20° and compare with the numbers above; move
# in to 2 m and watch the perspective grow; roll by 90°; go below the cube (a negative tilt);
# come closer than 1 m.
#
# Next to the image, the widget shows the scene from outside: the cube, the camera's centre
# and axes, and its *viewing frustum*, the four rays through the image corners, drawn out to
# the cube. A control point inside the frustum is in the image. `scene_3d` below draws this
# 3D view in a fixed oblique projection (a parallel projection seen from above and to the
# side), so that the picture keeps its scale while the camera moves.
#
# First the same figures once, for a reader without a running kernel: the default pose, and
# one too close to the cube.

# %%
def show_pose(ax, distance=4400.0, tilt=30.0, azimuth=40.0, pan=0.0, pitch=0.0, roll=0.0):
    """Draw the cube as a posed camera sees it (a message if part of it is behind)."""
    cam = ck.widgets.posed_camera(distance, tilt, azimuth, pan, pitch, roll)
    view = ck.widgets.cube_view(cam, cube)
    ck.plotting.draw_image(ax, cam, cube, legend=False, title=view.summary())


# a fixed oblique parallel view of the world, from azimuth -100 and elevation 25 degrees
view_az, view_el = np.radians(-100.0), np.radians(25.0)
towards_viewer = np.array([np.cos(view_el) * np.cos(view_az),
                           np.cos(view_el) * np.sin(view_az), np.sin(view_el)])
view_right = np.array([-np.sin(view_az), np.cos(view_az), 0.0])
VIEW = np.array([view_right, np.cross(towards_viewer, view_right)])   # rows: right, up


def to_view(points):
    """World points (..., 3) to the 2D view: (right, up) in mm."""
    return np.asarray(points) @ VIEW.T


def scene_3d(ax, distance=4400.0, tilt=30.0, azimuth=40.0, pan=0.0, pitch=0.0, roll=0.0):
    """The cube, the posed camera and its frustum drawn out to the cube, in one fixed view."""
    cam = ck.widgets.posed_camera(distance, tilt, azimuth, pan, pitch, roll)
    depths = cam.depths(cube.points)
    inside = depths > 0
    if inside.any():
        x, y = cam.project(cube.points[inside]).T
        inside[inside] = (x >= 0) & (x <= 512) & (y >= 0) & (y <= 512)
    reach = max(float(np.median(np.abs(depths))), 500.0)
    corners = ck.plotting.frustum_corners(cam, reach, (512, 512))
    rays = [[cam.position, corner] for corner in corners]
    rim = [[corners[k], corners[(k + 1) % 4]] for k in range(4)]
    axes_tips = [[cam.position, cam.position + 700.0 * cam.R[k]] for k in range(3)]
    # one collection for all lines, fixed limits: the widget redraws quickly
    lines = np.concatenate([cube.edges, rays, rim, axes_tips])
    colors = ([ck.plotting.COLORS["edges"]] * 12 + [ck.plotting.COLORS["camera"]] * 8
              + [ck.plotting.COLORS[k] for k in "xyz"])
    widths = [1.2] * 12 + [0.9] * 8 + [2.2] * 3
    ax.add_collection(LineCollection(to_view(lines), colors=colors, linewidths=widths),
                      autolim=False)
    face_color = np.array([ck.plotting.FACE_COLORS[f] for f in cube.face])
    seen = to_view(cube.points)
    ax.scatter(*seen[inside].T, s=12, c=face_color[inside])
    ax.scatter(*seen[~inside].T, s=16, marker="x", c=face_color[~inside])
    ax.scatter(*to_view(cam.position), s=30, c="k")
    ax.set_title(f"the scene: {int(inside.sum())} points in the image", fontsize=10)
    half = ck.plotting.round_up(distance + 600.0, steps=(1, 1.5, 2, 3, 5, 7))   # round steps
    middle = to_view([500.0, 500.0, 500.0])
    ax.set_xlim(middle[0] - half, middle[0] + half)
    ax.set_ylim(middle[1] - half, middle[1] + half)
    if ax.get_xticks().size:                     # once per axes: no ticks, equal scales
        ax.set(xticks=[], yticks=[], aspect="equal")


fig, axes = plt.subplots(2, 2, figsize=(10, 10))
scene_3d(axes[0, 0])
show_pose(axes[0, 1])
scene_3d(axes[1, 0], distance=700.0)
show_pose(axes[1, 1], distance=700.0)
plt.show()

# %% [markdown]
# In the scene, the camera's axes are drawn in the world's axis colours: $X_c$ blue, $Y_c$
# red, $Z_c$ (the optical axis) green; crosses mark control points outside the image.

# %% tags=["nbval-ignore-output"]
pose_figure = ck.plotting.LiveFigure(1, 2, figsize=(9.0, 4.5), margins=(0.02, 0.98, 0.1, 0.9))


def pose_widget(distance=4400.0, tilt=30.0, azimuth=40.0, pan=0.0, pitch=0.0, roll=0.0):
    scene_3d(pose_figure.axes[0], distance, tilt, azimuth, pan, pitch, roll)
    show_pose(pose_figure.axes[1], distance, tilt, azimuth, pan, pitch, roll)
    pose_figure.show()


def slider(value, lo, hi, step, text):
    return widgets.FloatSlider(value=value, min=lo, max=hi, step=step, description=text,
                               continuous_update=False, style={"description_width": "initial"},
                               layout=widgets.Layout(width="420px"))


pose_ui = ck.widgets.interact(pose_widget,
                 distance=slider(4400, 500, 9000, 100, "distance mm"),
                 tilt=slider(30, -60, 89, 1, "tilt °"),
                 azimuth=slider(40, -180, 180, 1, "azimuth °"),
                 pan=slider(0, -180, 180, 1, "pan °"),
                 pitch=slider(0, -90, 90, 1, "pitch °"),
                 roll=slider(0, -180, 180, 1, "roll °"))

# %% [markdown]
# <a id="signs-in-one-page"></a>
# ## 8. Signs in one page
#
# Every method of the course meets a sign that the equations alone do not fix. Each rule below
# says which sign it decides, where, and why it works; notebooks 03, 05 and 10 link back here.
#
# | where | the sign | the rule | why it is safe (or not) |
# |---|---|---|---|
# | eq. (1), all notebooks | the minus in $x_{im} - o_x = -f_x X/Z$ | a convention: the pixel axes point against $X_c, Y_c$ | OpenCV drops the minus and turns the camera frame by $D$ (section 6); mixing the two turns the image by 180° |
# | SVD, every linear method | the null vector $v$ of $A v = 0$ | none: $v$ and $-v$ are both unit solutions | every later step must fix the sign from physics, never from the SVD's output |
# | direct method, §2.4.3 (notebook 03) | $s$ in $s R_1, s R_2, s T_x, s T_y$ | $X$ and $x'$ have opposite signs (eq. 26 with $f_x > 0$, $Z > 0$); let every point vote | $T_z > 0$ **cannot** decide $s$ here: $R_3 = (sR_1) \times (sR_2)$ is the same for both signs, so eq. (28) returns the same $T_z$ and only $f_x$ changes sign. The test is $f_x > 0$, equivalently the vote |
# | projection matrix, §3.2 step 2 (notebook 05) | $s$ in $\hat M = sM$ | the chapter: $m_{34} = T_z > 0$; the course: $\det M_{:, :3} > 0$ | $T_z = q_{43}/s$ does flip with $s$, but $T_z > 0$ only says the *world origin* is in front of the camera. With a cube measured in a frame of our choosing (a survey marker, a robot's base) the origin may lie behind the camera and the rule picks the wrong sign; the determinant ($f_x f_y > 0$ in the chapter's model) holds for every camera |
# | Zhang's method (notebook 10) | $\lambda$ in $[r_1\ r_2\ t] = \lambda K^{-1} H$ | $t_z > 0$ | safe here: Zhang puts the world origin on the board, a point the camera sees, so it is always in front |
# | every result | $\det R$ | $\det R = +1$, a right-handed world frame | data in a left-handed frame (or with flipped image axes) fit only a mirror, $\det R = -1$; calibkit raises `MirrorImageError` (section 6, notebook 05) |
# | every result | $f_x, f_y$ and the depths | $f_x, f_y > 0$; every control point has $Z > 0$ | a camera sees only what is in front of it; a result that breaks either is wrong, whatever its residuals |

# %% [markdown]
# ## Summary
#
# - A point has four descriptions: world, camera (mm), image plane (mm), pixel frame (px).
#   Six extrinsic parameters ($R$, $T$) and four intrinsic ones ($f_x, f_y, o_x, o_y$) link
#   them through eq. (1).
# - The effective focal lengths are the focal length in units of pixels, $f_x = f/s_x$,
#   $f_y = f/s_y$ (eq. 2); the chapter's camera has $f_x \approx 930.9$, $f_y \approx 1241.2$,
#   $\alpha = 0.75$.
# - The chapter's minus signs make the camera's $X$ axis point left and $Y$ up. OpenCV's model
#   is the same camera turned by 180° about the optical axis: $R_{cv} = DR$, $t_{cv} = DT$,
#   $D = \mathrm{diag}(-1,-1,1)$.
# - Points behind the camera ($Z \le 0$) have no image; check the depths first.
#
#
# ### Self-check
#
# 1. A point has camera coordinates $X > 0$, $Y > 0$. In which quarter of the image, seen from
#    the image centre, does it land in the chapter's model? In OpenCV's?
#    <details><summary>Answer</summary>Chapter: left and up ($x_{im} < o_x$, $y_{im} < o_y$).
#    OpenCV: right and down. The two frames differ by a half turn about the optical axis.
#    </details>
# 2. A 6.4 x 4.8 mm sensor has 1280 x 960 pixels behind an 8 mm lens. What are $f_x$, $f_y$
#    and $\alpha$? Its 16:9 video mode reads 1280 x 720 of those pixels: what changes?
#    <details><summary>Answer</summary>$s_x = 6.4/1280 = 5\,\mu m$ and $s_y = 4.8/960 =
#    5\,\mu m$: square pixels, $f_x = f_y = 1600$ px, $\alpha = 1$. The video mode crops the
#    sensor to 6.4 x 3.6 mm (and moves $o_y$ to 360), it does not stretch the pixels: $f_x$,
#    $f_y$ and $\alpha$ stay the same. A data sheet that pairs a 4:3 sensor with a 16:9 pixel
#    count without saying it crops is read wrongly as $\alpha = 4/3$.</details>
# 3. At $\beta = 90°$, can you recover $\alpha$ and $\gamma$ from $R$?
#    <details><summary>Answer</summary>Only their difference: the turns about $X$ and $Z$ become
#    turns about the same axis (gimbal lock). Any split gives the same $R$.</details>
# 4. How many control points does a cube with 7 x 7 squares on each of its two boards have?
#    <details><summary>Answer</summary>$2 \cdot 6^2 = 72$: the inner corners only.</details>
#
# ### Common mistakes (the grader names each)
#
# - OpenCV's $+f$ with the chapter's $R, T$; $f_x$ and $f_y$ swapped; the centre forgotten or
#   with the wrong sign; $R^T$ for $R$; $(y, x)$ for $(x, y)$.
# - Pixel sizes from the wrong image dimension (rows for columns); $1/f$; $f \cdot s$.
# - Rotations multiplied in the wrong order, transposed, turned the wrong way, or fed degrees.
# - Gimbal lock ignored: $\mathrm{atan2}(0, 0)$ gives 0 and loses the turn.
# - The cube's margin left out, squares of size/squares, the boards' outer corners counted.
#
# ## The chapter's slips (errata)
#
# The course follows the chapter closely, and a careful reader will trip over a few slips in
# it. Each was checked against the chapter's text; here is what the course reads instead.
#
# | where | the chapter has | read instead |
# |---|---|---|
# | §2.4.3, the sign $s$ | "[X] should be opposite to x" and then "if it has the same sign as x, the assumption is correct": the two halves contradict each other | $X$ and $x'$ have **opposite** signs (eq. 26 with $f_x > 0$, $Z > 0$); with the right $s$ they differ, and notebook 03 lets every point vote |
# | eq. (32) | $y_i = u_i / w_i$ | $y_i = v_i / w_i$ |
# | eq. (33), second row of $A$ | $\dots, -y_1 X_1, -y_1 Y_1, -y_1 Y_1, -y_1$ | $\dots, -y_1 X_1, -y_1 Y_1, -y_1 Z_1, -y_1$ |
# | §2.4.5, after eq. (29) | "we obtain Tx and fx" | $T_z$ and $f_x$ |
# | equation numbers | (15) is used twice (the least-squares solution of §2.2.3 and $Ax = 0$ of §2.2.4), (26) twice (the projection equations of §2.4.3 and $\hat R^T \hat R = I$ of §2.4.4), (28) twice ($R = UIV^T$ of §2.4.4 and the $T_z, f_x$ system of §2.4.5) | the course cites eq. (15) for the least-squares solution and "§2.2.4" for $Ax = 0$; eq. (26) for the projection equations and "§2.4.4" for the orthogonality check; eq. (28) for the $T_z, f_x$ system and "the first eq. (28), §2.4.4" for $R = UIV^T$ (eq. (27) is $\hat R = UDV^T$) |
# | §2.6.2, the starting aspect ratio | "1:1 (or 4:3 by using the manufacturer's information)" | ambiguous rather than wrong: 4:3 is right read as the pixel's $s_x : s_y$ (8.8/512 : 6.6/512), which gives $\alpha = s_y/s_x = 3/4$. Only read as $\alpha$ itself is 4/3 the reciprocal of the truth (notebook 03, section 2) |
# | $\alpha$, $\beta$ and $\gamma$ | $\alpha$ is both the aspect ratio and the first rotation angle, $\gamma$ both the scale factor of eq. (20) and the third angle (§3.1, §5.2) | in the text, $\alpha$ is the aspect ratio $f_x/f_y$ from notebook 01 on, and $\gamma$ the scale of eq. (20) in 02-03; the rotation angles appear in formulas only here (section 4, Exercises 3-4), but every comparison table of 03-07 lists them as "rot. angle a, b, c" (code: `angles()`, `rotation_from_angles(alpha, beta, gamma)`). Notebook 10 follows Zhang, whose $\alpha, \beta, \gamma$ are $f_x$, $f_y$ and the skew: its notation box says so |
# | §2.4.1, after eq. (22) | "the 5th and 7th components" give $\alpha\lvert\gamma\rvert$ | the 5th **to** 7th components, $\bar v_5, \bar v_6, \bar v_7$, as eq. (23) itself sums |
# | §2.1 | "$c\,v_0$ ... where $c$ is any real value including 0" | every $c \ne 0$: $c = 0$ gives the trivial solution $v = 0$, which the SVD's unit-norm solution excludes (notebook 01) |
# | §2.4.3 | "Referring to Figure 1" for the projection equations, and "the first components of the translational vector" | Figure 2 (the camera model, drawn in section 2 here); the **first two** components, $T_x$ and $T_y$ ($T_z$ comes only in §2.4.5) |
# | §2.5.2, the proof | "From question 1 at the end of this chapter you should have proved" that $OV_i$ is parallel to the lines | circular: Question 1 *is* the proof of this theorem. The fact comes from the camera-model chapter (its Question 2, as Question 1(1) says); notebook 04 derives it |
# | §3.1 | $M$ holds "altogether 10 independent parameters" | true of the chapter's camera, but the $M$ estimated from data has 11 degrees of freedom (12 entries up to scale): the eleventh is a skew, which step 7 removes (notebook 05) |
# | §3.2, step 2 | the sign of $s$ "from the knowledge that $m_{34} = T_z > 0$" | holds only when the world origin is in front of the camera; the course decides by $\det M_{:,:3} > 0$ (notebook 05, section 6, and [Signs in one page](#signs-in-one-page)) |
# | §1.1 and §5.2 b | the control points should "span across the camera's field of view", and the suggested pose is "4 meters away ... tilt angle of 30 degree" | in that pose (section 4) the 32 control points cover only 46 % x 37 % of the 512 x 512 frame (the whole cube 62 % x 87 %). The rule is good advice; the suggested pose does not follow it, which is one reason the direct method's errors under noise are as large as notebook 06 finds |
#
# **What comes next.** Calibration runs eq. (1) backwards, and the tool for that is the
# singular value decomposition: notebook 01 builds it up on small matrices, and notebook 02
# uses it to turn eq. (1) into the linear system $A v = 0$ of the direct method.
#
# ## References
#
# - The chapter: *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`), §1.1-1.2 and §5.2 a-b.
# - E. Trucco and A. Verri, *Introductory Techniques for 3-D Computer Vision*, Prentice Hall
#   1998, ch. 2 (the camera model and its parameters) and ch. 6 (calibration).
# - R. Y. Tsai, "A versatile camera calibration technique for high-accuracy 3D machine vision
#   metrology using off-the-shelf TV cameras and lenses", *IEEE J. Robotics and Automation*
#   3(4), 1987.
# - R. I. Hartley, "In defense of the eight-point algorithm", *IEEE PAMI* 19(6), 1997 (the
#   normalisation of notebook 05).
# - J. Heikkilä and O. Silvén, "A four-step camera calibration procedure with implicit image
#   correction", *CVPR* 1997.
# - Z. Zhang, "A flexible new technique for camera calibration", *IEEE PAMI* 22(11), 2000.
# - R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., Cambridge
#   University Press 2004, ch. 6 (camera models), 7 (computing $P$) and 8 (vanishing points).
# - J.-Y. Bouguet, *Camera Calibration Toolbox for Matlab*, Caltech (its "intrinsic parameters"
#   page uses OpenCV's $+f$ model).
# - OpenCV, the `calib3d` module: "Camera Calibration and 3D Reconstruction", whose model
#   section 6 compares with the chapter's.
#
# **Further research (leaves the chapter).** Photography and graphics describe a pinhole
# camera by its *field of view*. Derive the horizontal and vertical field of view of the
# chapter's camera from $f$ and the sensor size, find how Blender or OpenGL specify a camera
# (a vertical field of view and an aspect ratio), and write the conversion between their
# parameters and $f_x, f_y, o_x, o_y$. Which of the ten parameters can such a camera not
# represent?
