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

# %%
# %matplotlib inline
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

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
#   (notebook 02 shows what a plane does to the equations);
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
# ## 4. The virtual camera, from its data sheet (§5.2 b)
#
# The chapter's camera: a 16 mm lens, an image of 512 x 512 pixels and a sensor of
# 8.8 mm x 6.6 mm. One pixel is therefore $s_x = 8.8/512$ mm wide and $s_y = 6.6/512$ mm tall —
# the pixels are not square. Eq. (2) turns the focal length into pixel units, once per axis:

# %%
f = 16.0                          # mm
sensor = (8.8, 6.6)               # mm, width x height
image_size = (512, 512)           # px, columns x rows
sx, sy = sensor[0] / image_size[0], sensor[1] / image_size[1]
fx, fy = f / sx, f / sy           # eq. (2)
print(f"pixel size  s_x = {1000 * sx:.3f} um, s_y = {1000 * sy:.3f} um")
print(f"f_x = {fx:.3f} px, f_y = {fy:.3f} px, aspect ratio alpha = f_x/f_y = {fx / fy:.3f}")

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
camera = ck.Camera.from_sensor(f, (sx, sy), image_size, R, T)

print(camera)
print("centre of projection (world, mm):", np.round(camera.position, 1) + 0.0)
print("same as ck.chapter_camera():",
      np.allclose(camera.projection_matrix(), ck.chapter_camera().projection_matrix()))

# %% [markdown]
# `ck.chapter_camera()` is this camera, ready-made; later notebooks use it. Its rotation can be
# written as three angles, turns of $\alpha$, $\beta$, $\gamma$ about the fixed world $X$, $Y$
# and $Z$ axes, $R = R_z(\gamma) R_y(\beta) R_x(\alpha)$ (the chapter leaves the convention
# open; this is the course's):

# %%
angles = camera.angles(degrees=True)
print("alpha, beta, gamma (degrees):", np.round(angles, 2) + 0.0)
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
print("camera point P (mm):    ", np.round(P, 1) + 0.0)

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
# **Why the minus signs?** In a pinhole camera the image forms *behind* the pinhole, upside
# down and mirrored. Eq. (1) keeps that inversion: a point with $X > 0$ lands at
# $x_{im} < o_x$, i.e. on the *left* of the image centre, and a point with $Y > 0$ lands at
# $y_{im} < o_y$, *above* the centre (rows count downwards). So in the chapter's model
#
# - the camera's $X$ axis points to the image's **left**,
# - its $Y$ axis points **up**,
# - its $Z$ axis points forward, into the scene.
#
# That is a right-handed frame (left x up = forward). Let us check it with two points just off
# the optical axis:

# %%
c = camera.position
for name, axis in (("X_c", camera.R[0]), ("Y_c", camera.R[1])):
    p = c + 4000.0 * camera.R[2] + 300.0 * axis     # 4 m ahead, 30 cm along the axis
    x, y = camera.project(p[None])[0]
    dx, dy = round(x - camera.ox, 1) + 0.0, round(y - camera.oy, 1) + 0.0   # + 0.0: no "-0.0"
    print(f"30 cm along +{name}: ({dx:+.1f}, {dy:+.1f}) px from the centre")

# %% [markdown]
# Along $+X_c$: about 70 px to the **left** ($x$ decreases). Along $+Y_c$: about 93 px **up**
# ($y$ decreases). The two shifts differ because $f_y > f_x$.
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
# way round) mirrors every point through the image centre — the image turned by 180°. The
# grading of the exercise below recognises that answer and says so.

# %%
mixed = np.column_stack([camera.ox + camera.fx * (cube.points @ camera.R[0] + camera.T[0])
                         / camera.depths(cube.points),
                         camera.oy + camera.fy * (cube.points @ camera.R[1] + camera.T[1])
                         / camera.depths(cube.points)])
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
# pixels. Turn them into $f_x$ and $f_y$ with eq. (2).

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
# ## 7. Turn and move the camera
#
# The image depends on all ten parameters at once. The widget below keeps the intrinsic ones
# and lets you change the pose: move the camera around the cube (distance, tilt above the
# horizontal, azimuth) and turn it about its own axes (pan left/right, pitch up/down, roll about
# the optical axis). `ck.widgets.posed_camera` makes the camera; `ck.widgets.cube_view`
# projects the points, or explains why it cannot when part of the cube is behind the camera.
#
# Things to try: pan by 20° and watch the cube slide sideways *without changing shape* (a pure
# rotation about the centre of projection); move in to 2 m and watch the perspective grow;
# roll by 90°; go below the cube (a negative tilt); come closer than 1 m.
#
# First the same figure once, for a reader without a running kernel: the default pose, and one
# too close to the cube.

# %%
def show_pose(ax, distance=4400.0, tilt=30.0, azimuth=40.0, pan=0.0, pitch=0.0, roll=0.0):
    """Draw the cube as a posed camera sees it (a message if part of it is behind)."""
    cam = ck.widgets.posed_camera(distance, tilt, azimuth, pan, pitch, roll)
    view = ck.widgets.cube_view(cam, cube)
    ck.plotting.draw_image(ax, cam, cube, legend=False, title=view.summary())


fig, axes = plt.subplots(1, 2, figsize=(10, 5))
show_pose(axes[0])
show_pose(axes[1], distance=700.0)
plt.show()

# %% [markdown]
# The widget draws into a `ck.plotting.LiveFigure`, as every widget of the course does: a figure
# whose axes, ticks and labels are drawn once and kept, so that a slider move redraws only the
# cube and the picture follows the slider at once.

# %% tags=["nbval-ignore-output"]
pose_figure = ck.plotting.LiveFigure(figsize=(5.5, 5.5))   # axes drawn once, then the cube


def pose_widget(distance=4400.0, tilt=30.0, azimuth=40.0, pan=0.0, pitch=0.0, roll=0.0):
    show_pose(pose_figure.axes, distance, tilt, azimuth, pan, pitch, roll)
    pose_figure.show()


def slider(value, lo, hi, step, text):
    return widgets.FloatSlider(value=value, min=lo, max=hi, step=step, description=text,
                               continuous_update=False)


pose_ui = ck.widgets.interact(pose_widget,
                 distance=slider(4400, 500, 9000, 100, "distance mm"),
                 tilt=slider(30, -60, 89, 1, "tilt °"),
                 azimuth=slider(40, -180, 180, 1, "azimuth °"),
                 pan=slider(0, -180, 180, 1, "pan °"),
                 pitch=slider(0, -90, 90, 1, "pitch °"),
                 roll=slider(0, -180, 180, 1, "roll °"))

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
# **What comes next.** Calibration runs eq. (1) backwards, and the tool for that is the
# singular value decomposition: notebook 01 builds it up on small matrices, and notebook 02
# uses it to turn eq. (1) into the linear system $A v = 0$ of the direct method.
