# %% [markdown]
# # 04 — Finding the image centre: vanishing points and the orthocenter
#
# Notebook 03 ended with a warning: the direct method needs the image centre $(o_x, o_y)$
# *before* it starts, and a centre 20 px off turns the camera by more than a degree while the
# reprojection error hardly changes. The chapter's answer (§2.5) is a piece of perspective
# geometry. The cube's edges run in three perpendicular directions; in the image, each family
# of parallel edges meets in a *vanishing point*; the three vanishing points form a triangle,
# and the image centre is where its altitudes cross.
#
# **You will learn to**
#
# - find a vanishing point from image segments by least squares (§2.5.1, Figure 3);
# - state and prove the orthocenter theorem (§2.5.2, Figure 4, Question 1.1);
# - see why the theorem needs the aspect ratio, and what a wrong one does (Figure 6);
# - untangle the centre and the aspect ratio by alternating the orthocenter and the direct
#   method (§2.6.2);
# - get the focal length from the vanishing points too (Question 1.2), and say what is out of
#   reach without the aspect ratio (Question 1.3);
# - recognise the camera poses in which the method falls apart (§5.2 c.iii).
#
# **You need** notebook 00 (the camera model and its signs) and notebook 03 (the direct
# method, `ck.calibrate_direct`).

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $d$ | a 3D direction, in world coordinates; $Rd$ the same in camera coordinates | |
# > | $v_1, v_2, v_3$ (the chapter's $V_1, V_2, V_3$, VP1-VP3) | the vanishing points of the world's $X$, $Y$, $Z$ families, in pixels | 02-03: $v$ (no index) is the 8-vector of $A v = 0$ |
# > | $h_1, h_2, h_3$ | the feet of the altitudes (on the side opposite $v_i$) | 10: $h_i$ are the columns of a homography |
# > | $O$; $o$ | the centre of projection; the image centre $(o_x, o_y)$, where $Oo$ meets the image plane | |
# > | $\alpha$ | the aspect ratio $f_x/f_y = s_y/s_x$ | 00: also the first rotation angle; 10: Zhang's $f_x$ |
# > | $(x_{im}, \alpha y_{im})$ | square-pixel coordinates, in which perpendicular means perpendicular on the sensor | |
# > | tilt, azimuth, roll | the pose of `ck.widgets.posed_camera` (notebook 00, section 7) | |

# %%
# %matplotlib inline
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

import calibkit as ck

ck.plotting.use_style()
np.set_printoptions(precision=3, suppress=True)

# %% [markdown]
# ## 1. Vanishing points (§2.5.1)
#
# Take a family of parallel lines in space, all with the direction $d$. A point far along any of
# them, $P + t\,d$ with $t \to \infty$, has camera coordinates dominated by $t\,Rd$, and eq. (1)
# sends it to
#
# $$v = \left(o_x - f_x \frac{(Rd)_X}{(Rd)_Z},\; o_y - f_y \frac{(Rd)_Y}{(Rd)_Z}\right),$$
#
# the same pixel for every line of the family: their images meet there. That is the vanishing
# point. The formula also says what the chapter stresses: the ray from the centre of projection
# to $v$ has the direction $Rd$ — it is *parallel to the lines in space*.
#
# The cube has three such families, along the world's $X$, $Y$ and $Z$ axes: the edges of the
# chessboards' squares. `cube.segments` holds them as pairs of 3D end points (6, 6 and 12
# segments), `ck.image_segments` projects them and `ck.vanishing_point` intersects their lines
# by least squares.

# %%
camera = ck.chapter_camera()
cube = ck.calibration_cube()
world = cube.points
image = camera.project(world)

segments = [ck.image_segments(camera, s) for s in cube.segments]
vps = np.array([ck.vanishing_point(s) for s in segments])
for name, seg, v in zip("XYZ", segments, vps, strict=True):
    print(f"{name}-lines: {len(seg):2d} segments, vanishing point ({v[0]:8.1f}, {v[1]:8.1f}) px")

# the ray to each vanishing point, in camera coordinates, against the direction R e_k
for k, v in enumerate(vps):
    ray = np.array([-(v[0] - camera.ox) / camera.fx, -(v[1] - camera.oy) / camera.fy, 1.0])
    cos = abs(ray @ camera.R[:, k]) / np.linalg.norm(ray)
    print(f"ray to v{k + 1} is parallel to the world's {'XYZ'[k]} axis: {cos > 1 - 1e-12}")

# %% [markdown]
# None of the three lies in the 512 x 512 image: $v_1$ is 1000 px to the right of it, $v_2$
# 650 px to the left, both above the top edge, and $v_3$ is 1900 px below the bottom. Figure 3
# of the chapter shows one family; here are all three, each segment extended to its vanishing
# point (dashed).

# %%
fig, axes = plt.subplots(1, 2, figsize=(11.5, 5.2), width_ratios=[1, 1.3])
ck.plotting.draw_image(axes[0], camera, cube, title="the cube's image and its three line families",
                       legend=False)
for seg, (_, key) in zip(segments, ck.studies.FAMILIES, strict=True):
    ck.plotting.draw_segments(axes[0], seg, color=ck.plotting.COLORS[key], lw=1.6)
ck.plotting.draw_image(axes[1], camera, cube, show_points=False, legend=False)
ck.studies.plot_vanishing_lines(axes[1], segments, vps,
                                title="Figure 3: the lines extended to their vanishing points")
plt.show()

# %% [markdown]
# How does `ck.vanishing_point` find the common point of many lines? Each segment with end
# points $p$ and $q$ defines a line; in homogeneous coordinates it is
# $\ell = \tilde p \times \tilde q$ with $\tilde p = (p_x, p_y, 1)$, and a point $\tilde x$ lies on
# it when $\ell \cdot \tilde x = 0$. Scale each $\ell$ so that $(\ell_1, \ell_2)$ has unit length
# and $\ell \cdot \tilde x$ becomes the distance of $x$ from the line. Stack the lines into a
# $K \times 3$ matrix $L$: the vanishing point solves $L \tilde v = 0$ — a homogeneous system,
# solved by SVD exactly as in §2.2.4. With noise the lines no longer meet in one point and the
# SVD gives the least-squares compromise. Finally $v = (\tilde v_1/\tilde v_3, \tilde v_2/\tilde v_3)$.

# %% [markdown]
# ## Exercise 1 — a vanishing point from segments (2 points)
#
# Implement this recipe. Every one of the grader's cases is noisy (on exact segments any two
# lines meet at the vanishing point, and a wrong recipe would pass), and in each of them every
# other segment is only a fifth as long as the rest, as a detector finds pieces of edges: lines
# left unnormalised would count the long ones more. Besides the recipe as written, the grader
# accepts it with the points first centred and scaled (what `ck.vanishing_point` does) and the
# least-squares solution with the third coordinate fixed to 1: under noise all three differ by
# a few pixels, and all three are the least-squares point of the unit lines.

# %% nbgrader={"grade": false, "grade_id": "nb04_vanishing_point_solution", "locked": false, "schema_version": 3, "solution": true}
def vanishing_point_student(segments):
    """The least-squares common point of the lines through K image segments (§2.5.1).

    Parameters
    ----------
    segments : (K, 2, 2) ndarray
        K >= 2 segments; segments[k] = [[x_p, y_p], [x_q, y_q]], its two end points in pixels.

    Returns
    -------
    (2,) ndarray
        The vanishing point (x, y) in pixels (not homogeneous): the right singular vector of the
        smallest singular value of the stacked lines l_k = p_k x q_k (each scaled so that
        (l_k1, l_k2) has unit length), divided by its third entry.
    """
    ### BEGIN SOLUTION
    p = np.column_stack([segments[:, 0], np.ones(len(segments))])
    q = np.column_stack([segments[:, 1], np.ones(len(segments))])
    lines = np.cross(p, q)
    lines /= np.linalg.norm(lines[:, :2], axis=1, keepdims=True)
    v = np.linalg.svd(lines)[2][-1]
    return v[:2] / v[2]
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb04_vanishing_point_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb04.check_vanishing_point(vanishing_point_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb04.check_vanishing_point(vanishing_point_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 2. The orthocenter theorem (§2.5.2)
#
# The three families are mutually perpendicular in space, so the three rays from the centre of
# projection to $v_1, v_2, v_3$ are mutually perpendicular too. That is a strong constraint on
# where the camera's centre can sit relative to the triangle $v_1 v_2 v_3$, and it pins the
# image centre down:
#
# > **Orthocenter theorem.** The image centre is the orthocenter of the triangle formed by the
# > vanishing points of three mutually orthogonal families of parallel lines — the common point
# > of the triangle's three altitudes (an altitude runs from a vertex perpendicular to the
# > opposite side).
#
# "Perpendicular" is meant on the physical image plane, in millimetres. In pixels that is the
# same only if the pixels are square, $s_x = s_y$. So let us first look at a camera like the
# chapter's but with square pixels, $f_y = f_x$.

# %%
square = camera.replace(fy=camera.fx)
vps_square = ck.studies.camera_vanishing_points(square, cube)
h = ck.orthocenter(*vps_square)
print(f"square pixels: vanishing points {np.round(vps_square, 1).tolist()}")
print(f"orthocenter = ({h[0]:.3f}, {h[1]:.3f}) px, image centre = ({square.ox:.0f}, "
      f"{square.oy:.0f}) px")

fig, ax = plt.subplots(figsize=(7, 6.5))
ck.studies.plot_orthocenter_triangle(
    ax, vps_square, center=square.center,
    title="Figure 4: the vanishing triangle, its altitudes and their meeting point")
plt.show()

# %% [markdown]
# The altitudes (dotted) meet exactly at the image centre, (256, 256), inside the small grey
# image frame. The square markers are the feet of the altitudes. We found the image centre
# without using the focal length, the pose, or any control point: only straight edges.
#
# ## Question 1.1 — prove the theorem (3 points, graded by hand)
#
# Prove the orthocenter theorem by a geometric argument, for a camera whose aspect ratio is 1.
# Use the property of §2.5.1: the ray from the centre of projection $O$ to a vanishing point is
# parallel to the lines of its family. Write your proof in the cell below (a few sentences, or a
# short calculation; markdown and $\LaTeX$ are fine).

# %% [markdown] nbgrader={"grade": true, "grade_id": "nb04_proof", "locked": false, "points": 3, "schema_version": 3, "solution": true}
# **Model answer.** Let $O$ be the centre of projection and $o$ the image centre, the foot of the
# perpendicular from $O$ to the image plane, so the line $Oo$ is perpendicular to every line in
# the image plane.
#
# 1. By §2.5.1, $OV_i$ is parallel to the family $L_i$. The three families are mutually
#    orthogonal, so $OV_1 \perp OV_2$, $OV_1 \perp OV_3$ and $OV_2 \perp OV_3$.
# 2. $OV_1$ is perpendicular to both $OV_2$ and $OV_3$, hence to the plane $OV_2V_3$ they span,
#    hence to the line $V_2V_3$ in it.
# 3. $Oo$ is perpendicular to the image plane, hence also to $V_2V_3$.
# 4. So $V_2V_3$ is perpendicular to the plane through $O$ spanned by $OV_1$ and $Oo$. That plane
#    meets the image plane in the line through $V_1$ and $o$; therefore $V_1 o \perp V_2V_3$:
#    the line $V_1 o$ is the altitude from $V_1$, and $o$ lies on it.
# 5. The same argument for $V_2$ and $V_3$ puts $o$ on all three altitudes: $o$ is the
#    orthocenter. $\blacksquare$
#
# Equivalently, with $f$ the focal length and $o$ as origin, $V_i = f\,(d_{iX}/d_{iZ},
# d_{iY}/d_{iZ})$ up to the sign convention, and $d_i \cdot d_j = 0$ gives
# $(V_i - o)\cdot(V_j - o) = -f^2$ for every pair $i \ne j$. Subtracting two of these,
# $(V_1 - o)\cdot(V_2 - V_3) = 0$: $o$ is on the altitude from $V_1$, and likewise for the others.
# Perpendicularity is measured in the physical image plane, which is why the pixels must be
# square (aspect ratio 1), or the $y$ axis rescaled first. (A full answer names the
# parallel-ray property, the orthogonality of the rays, and why $o$ lies on each altitude.)

# %% [markdown]
# **Figure 5, drawn.** The chapter announces a figure for this proof but leaves it "TO DO".
# Here it is: the centre of projection $O$ above the image plane, the three mutually
# perpendicular rays $OV_1, OV_2, OV_3$ (in the colours of the world's axes), the triangle
# $V_1V_2V_3$ with its altitudes (dashed) and their feet $h_i$, and the image centre $o$, the
# foot of the perpendicular from $O$ (dotted). The orange triangle is the plane of step 4: it
# holds $OV_1$ and $Oo$, the side $V_2V_3$ is perpendicular to it, and it cuts the image plane
# along the altitude $V_1h_1$, which therefore passes through $o$.

# %%
fig = plt.figure(figsize=(7, 5.5))
ax = fig.add_subplot(projection="3d")
ck.plotting.draw_orthocenter_proof(ax, altitude=0)
plt.show()

# %% [markdown]
# ## Exercise 2 — the orthocenter (2 points)
#
# Each altitude gives one linear equation for the orthocenter $h$: the altitude through $v_1$
# is perpendicular to $v_2 - v_3$, so $(h - v_1) \cdot (v_2 - v_3) = 0$. Two altitudes are
# enough (the third passes through the same point). Solve the $2 \times 2$ system.

# %% nbgrader={"grade": false, "grade_id": "nb04_orthocenter_solution", "locked": false, "schema_version": 3, "solution": true}
def orthocenter_student(v1, v2, v3):
    """The orthocenter of the triangle v1 v2 v3: the common point of its three altitudes.

    Parameters
    ----------
    v1, v2, v3 : (2,) ndarray
        The vertices (x, y), in pixels; not collinear.

    Returns
    -------
    (2,) ndarray
        The point h with (h - v1) . (v2 - v3) = 0 and (h - v2) . (v1 - v3) = 0.
    """
    ### BEGIN SOLUTION
    M = np.array([v2 - v3, v1 - v3])
    return np.linalg.solve(M, [M[0] @ v1, M[1] @ v2])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb04_orthocenter_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb04.check_orthocenter(orthocenter_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb04.check_orthocenter(orthocenter_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 3. A wrong aspect ratio (Figure 6)
#
# The chapter's camera does *not* have square pixels: $\alpha = f_x/f_y = 0.75$. What does the
# theorem give if we apply it to its pixel coordinates anyway?

# %%
h_pixels = ck.orthocenter(*vps)
print(f"orthocenter of the pixel triangle: ({h_pixels[0]:.1f}, {h_pixels[1]:.1f}) px")
print(f"true image centre:                 ({camera.ox:.1f}, {camera.oy:.1f}) px  ->  "
      f"{np.linalg.norm(h_pixels - camera.center):.1f} px off")

# %% [markdown]
# More than 300 px off — outside the image. The vanishing points are right; what is wrong is
# the meaning of "perpendicular". This camera's pixels are only 0.75 times as tall as they are
# wide ($s_y = 0.75\,s_x$), so a picture drawn at one unit per pixel in both directions shows the
# physical image plane stretched vertically by $1/0.75$. Lines drawn perpendicular in that
# stretched picture are not the altitudes of the real triangle.
#
# The cure: multiply every $y$ coordinate by $\alpha$, which undoes the stretch. In the
# coordinates $(x_{im}, \alpha y_{im})$ both axes have the focal length $f_x$ — the pixels are
# square — so the theorem holds there;
# then divide the orthocenter's $y$ by $\alpha$ again. `ck.image_center_from_vanishing_points`
# does this for an assumed $\alpha$. Left: $\alpha = 1$ assumed; right: the true $\alpha$.

# %%
fig, axes = plt.subplots(1, 2, figsize=(12, 5.8))
for ax, a in zip(axes, (1.0, camera.aspect_ratio), strict=True):
    found = ck.studies.plot_orthocenter_triangle(ax, vps, center=camera.center, aspect_ratio=a)
    c = found["center_estimate"]
    ax.set_title(f"assumed α = {a:.2f}: centre ({c[0]:.1f}, {c[1]:.1f}) px, "
                 f"{np.linalg.norm(c - camera.center):.1f} px off")
fig.suptitle("Figure 6: the orthocenter is the image centre only with the right aspect ratio")
plt.show()

# %% [markdown]
# How sensitive is the centre to the assumed $\alpha$? Very: the curve below has a sharp
# minimum at the true 0.75, and an aspect ratio off by only 0.05 moves the centre by about
# 90 px.

# %%
assumed = np.linspace(0.5, 1.5, 101)
centers = ck.studies.centers_for_aspect_ratios(vps, assumed)
for a in (0.70, 0.75, 0.80, 1.00):
    c = ck.image_center_from_vanishing_points(*vps, aspect_ratio=a)
    print(f"assumed alpha = {a:.2f}: centre ({c[0]:.1f}, {c[1]:.1f}) px, "
          f"{np.linalg.norm(c - camera.center):.1f} px off")

fig, ax = plt.subplots(figsize=(7, 4))
ck.studies.plot_aspect_ratio_sweep(ax, assumed, centers, camera.center, camera.aspect_ratio)
plt.show()

# %% [markdown]
# Only $o_y$ moves: this camera has no roll, so the vertical lines vanish straight below the
# centre and the altitude from $v_3$ is vertical whatever $\alpha$ is.

# %% [markdown]
# ## Exercise 3 — the centre under an assumed aspect ratio (2 points)
#
# Scale $y$ by $\alpha$, take the orthocenter, scale back. You may use `ck.orthocenter` (or
# your own function from Exercise 2) for the middle step.

# %% nbgrader={"grade": false, "grade_id": "nb04_center_solution", "locked": false, "schema_version": 3, "solution": true}
def center_with_aspect_student(v1, v2, v3, aspect_ratio):
    """The image centre from three orthogonal vanishing points under an assumed aspect ratio.

    Parameters
    ----------
    v1, v2, v3 : (2,) ndarray
        Vanishing points (x, y) in pixels of three mutually orthogonal families of lines.
    aspect_ratio : float
        The assumed alpha = f_x / f_y.

    Returns
    -------
    (2,) ndarray
        (o_x, o_y) in pixels: multiply each y by alpha (square pixels), take the orthocenter,
        then divide its y by alpha.
    """
    ### BEGIN SOLUTION
    scale = np.array([1.0, aspect_ratio])
    return ck.orthocenter(v1 * scale, v2 * scale, v3 * scale) / scale
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb04_center_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb04.check_center(center_with_aspect_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb04.check_center(center_with_aspect_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 4. Centre and aspect ratio, one after the other (§2.6.2)
#
# Now we are stuck in a circle. The orthocenter needs $\alpha$ to give the centre; the direct
# method needs the centre to give $\alpha$. The chapter's way out: start from a guess — 1, or
# the data sheet's value — and alternate:
#
# 1. centre from the orthocenter with the current $\alpha$;
# 2. direct method with that centre, which returns a new $\alpha$;
# 3. repeat until neither changes.
#
# Why should this converge? Notebook 03 showed that the direct method's $\alpha$ barely reacts
# to a wrong centre: a centre 20 px off changed it in the fourth decimal. So even a poor centre
# gives a good $\alpha$, and a good $\alpha$ gives a good centre.
# `ck.refine_center_and_aspect_ratio` runs the loop; we start from the worst reasonable guess,
# $\alpha = 1$.

# %%
refined = ck.refine_center_and_aspect_ratio(world, image, vps, aspect_ratio=1.0)
history = ck.studies.refinement_history(refined, camera)
print(ck.studies.refinement_table(history))
print(f"settled after {refined.iterations} rounds: centre ({refined.center[0]:.3f}, "
      f"{refined.center[1]:.3f}) px, alpha = {refined.aspect_ratio:.6f}")

# %% [markdown]
# From 313 px off to 46, to 1, to below a thousandth of a pixel: the first round gains a factor
# of about 7, every later one far more (47, then over 2000), because the better the centre,
# the better the $\alpha$ it gives. Real measurements are not exact, so let us run the same loop
# on the image with 0.5 px of noise on the control points *and* on the segment end points.

# %%
rng = np.random.default_rng(4)
noisy_image = image + rng.normal(0.0, 0.5, image.shape)
noisy_segments = [s + rng.normal(0.0, 0.5, s.shape) for s in segments]
noisy_vps = np.array([ck.vanishing_point(s) for s in noisy_segments])
refined_noisy = ck.refine_center_and_aspect_ratio(world, noisy_image, noisy_vps, 1.0)
history_noisy = ck.studies.refinement_history(refined_noisy, camera)
print(ck.studies.refinement_table(history_noisy))

fig, axes = plt.subplots(1, 2, figsize=(10, 4))
ck.studies.plot_refinement_history(axes, {"exact data": history,
                                          "0.5 px noise": history_noisy})
fig.suptitle("§2.6.2: alternating the orthocenter and the direct method, starting from α = 1")
plt.show()

# %% [markdown]
# With noise the loop settles almost as quickly, but on a point that is not the truth: 17 px from
# the true centre, with $\alpha$ off by about 0.0014. That remaining error comes mostly from the
# vanishing points — the iteration cannot remove what the data do not contain. Section 6
# shows how strongly it depends on the camera's pose.
#
# The chapter's camera has its principal point in the middle of the frame, which makes
# "take the middle" look harmless. A camera like the chapter's with the principal point at
# (268, 249) shows what the iteration is for: started from $\alpha = 1$, it lands on the true
# principal point, 13.9 px from the middle of the frame that a guess would have used.

# %%
off_camera = ck.chapter_camera(center=(268.0, 249.0))
off_image = off_camera.project(world)
off_vps = ck.studies.camera_vanishing_points(off_camera, cube)
off_refined = ck.refine_center_and_aspect_ratio(world, off_image, off_vps, aspect_ratio=1.0)
print(f"settled on ({off_refined.center[0]:.3f}, {off_refined.center[1]:.3f}) px, "
      f"alpha = {off_refined.aspect_ratio:.4f}; the frame's middle is "
      f"{np.linalg.norm(off_camera.center - [256.0, 256.0]):.1f} px from the principal point")

# %% [markdown]
# ## Exercise 4 — the iteration of §2.6.2 (3 points)
#
# Write the loop yourself: from the three vanishing points, the control points with their
# image and a starting $\alpha$, alternate (1) the centre from the orthocenter with the current
# $\alpha$ and (2) the direct method at that centre, which gives the next $\alpha$, until the
# centre moves by less than $10^{-6}$ px and $\alpha$ by less than $10^{-10}$. Use your
# `center_with_aspect_student` (or `ck.image_center_from_vanishing_points`) and
# `ck.calibrate_direct` (its `.camera.aspect_ratio` is $f_x/f_y$); not
# `ck.refine_center_and_aspect_ratio`. Return the centre and the $\alpha$ of the last round.
# The grader starts from $\alpha = 1$ and from a data sheet's value, on exact and on noisy data.

# %% nbgrader={"grade": false, "grade_id": "nb04_refine_solution", "locked": false, "schema_version": 3, "solution": true}
def refine_center_student(world, image, vanishing_points, aspect_ratio):
    """Alternate the orthocenter and the direct method until centre and alpha settle (§2.6.2).

    Parameters
    ----------
    world : (N, 3) ndarray
        Control points in mm.
    image : (N, 2) ndarray
        Their images in pixels.
    vanishing_points : (3, 2) ndarray
        The vanishing points of the three orthogonal families of lines.
    aspect_ratio : float
        The starting alpha = f_x / f_y.

    Returns
    -------
    (center, alpha) : a (2,) array and a float
        Where the iteration settles.
    """
    ### BEGIN SOLUTION
    v1, v2, v3 = vanishing_points
    centre = center_with_aspect_student(v1, v2, v3, aspect_ratio)
    for _ in range(200):
        aspect_ratio_next = ck.calibrate_direct(world, image, centre).camera.aspect_ratio
        centre_next = center_with_aspect_student(v1, v2, v3, aspect_ratio_next)
        settled = (np.linalg.norm(centre_next - centre) < 1e-6
                   and abs(aspect_ratio_next - aspect_ratio) < 1e-10)
        centre, aspect_ratio = centre_next, aspect_ratio_next
        if settled:
            break
    return centre, aspect_ratio
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb04_refine_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb04.check_refinement(refine_center_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb04.check_refinement(refine_center_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Question 1.2 — the focal length too? (2 points, graded by hand)
#
# The chapter's Question 1(2): if you do **not** know the focal length, can you still find the
# image centre with the orthocenter theorem, and the focal length along with it? Answer before
# you read section 5, in a few sentences or a short calculation. Hint: write the ray from $O$
# to $v_i$ in camera coordinates, and use that two of these rays are perpendicular.

# %% [markdown] nbgrader={"grade": true, "grade_id": "nb04_q12", "locked": false, "points": 2, "schema_version": 3, "solution": true}
# **Model answer.** Yes, provided the aspect ratio is known. The proof of Question 1.1 never
# used $f$: the orthocenter of the vanishing triangle (in square-pixel coordinates
# $(x, \alpha y)$) is the centre, whatever the focal length. Once the centre $o$ is known, the
# ray to $v_i$ is $\left(-(v_i - o)_x/f_x,\ -(v_i - o)_y/f_y,\ 1\right)$ in camera coordinates,
# and two perpendicular rays give $(v_i - o)_x (v_j - o)_x + \alpha^2 (v_i - o)_y (v_j - o)_y
# = -f_x^2$: the focal length from any pair (and $f_y = f_x/\alpha$). The three pairs must
# agree, which is a check of the vanishing points. The right-hand side must be negative, so
# the triangle must be acute (its orthocenter inside it). (A full answer says that the centre
# does not need $f$, gives the equation for $f$, and names the condition on $\alpha$.)

# %% [markdown]
# ## 5. The focal length from the vanishing points (Question 1.2)
#
# The proof of Question 1.1 contains more than the centre. In camera coordinates the ray to
# $v_i$ is $\left(-(v_i - o)_x / f_x,\; -(v_i - o)_y / f_y,\; 1\right)$. Two of the rays are
# perpendicular, so their dot product vanishes; multiplied by $f_x^2$:
#
# $$(v_i - o)_x (v_j - o)_x + \alpha^2 (v_i - o)_y (v_j - o)_y = -f_x^2 \qquad (i \ne j).$$
#
# With the centre and $\alpha$ known, each pair of vanishing points gives $f_x$ directly, and
# the three pairs must agree. (Subtracting two of these equations removes $f_x$ and leaves the
# altitude conditions — the theorem again.) `ck.focal_length_from_vanishing_points` averages
# the three.

# %%
fx, fy = ck.focal_length_from_vanishing_points(*vps, camera.center, camera.aspect_ratio)
print(f"exact data:   f_x = {fx:.3f} px, f_y = {fy:.3f} px   (true {camera.fx:.3f}, "
      f"{camera.fy:.3f})")
fx_n, fy_n = ck.focal_length_from_vanishing_points(*noisy_vps, refined_noisy.center,
                                                   refined_noisy.aspect_ratio)
print(f"0.5 px noise: f_x = {fx_n:.1f} px, f_y = {fy_n:.1f} px   (with the refined centre and "
      f"alpha)")

# %% [markdown]
# So **Question 1.2** — can we find the image centre *and* the focal length without knowing
# the focal length? — has the answer yes, provided the aspect ratio is known: the orthocenter
# never used $f$, and $f$ then follows from any pair.
#
# What if $\alpha$ is unknown too? Try it: for several assumed aspect ratios, compute the
# centre by the orthocenter and then $f_x$ from each of the three pairs.

# %%
for a in (0.6, 0.75, 0.9, 1.0):
    c = ck.image_center_from_vanishing_points(*vps, aspect_ratio=a)
    d = vps - c
    f_pairs = [np.sqrt(-(d[i, 0] * d[j, 0] + a * a * d[i, 1] * d[j, 1]))
               for i, j in ((0, 1), (0, 2), (1, 2))]
    print(f"assumed alpha = {a:.2f}: centre ({c[0]:6.1f}, {c[1]:6.1f}), f_x from the three pairs "
          f"= {f_pairs[0]:.2f}, {f_pairs[1]:.2f}, {f_pairs[2]:.2f}")

# %% [markdown]
# ## Question 1.3 — without the aspect ratio (2 points, graded by hand)
#
# If you know neither the aspect ratio nor the focal length, can you still find the image centre
# from the three vanishing points with the orthocenter theorem? Explain why or why not, using
# the experiment above: count the unknowns and the equations, and say where the missing
# information could come from.

# %% [markdown] nbgrader={"grade": true, "grade_id": "nb04_q13", "locked": false, "points": 2, "schema_version": 3, "solution": true}
# **Model answer.** No, not from the three vanishing points alone. The unknowns are $o_x$, $o_y$,
# $\alpha$ and $f_x$ — four of them. Three mutually orthogonal vanishing points give one
# equation per pair, $(v_i - o)_x (v_j - o)_x + \alpha^2 (v_i - o)_y (v_j - o)_y = -f_x^2$:
# three equations. One degree of freedom is left over. The experiment shows it: every assumed
# $\alpha$ for which the rescaled triangle stays acute yields a centre (its orthocenter) and a
# focal length on which all three pairs agree perfectly, so the vanishing points cannot tell 0.6
# from 0.75 from 1.0 — while the centre they imply moves by hundreds of pixels. (Not every
# $\alpha$: for this camera below $\alpha \approx 0.375$ the triangle turns obtuse, the
# orthocenter leaves it and the equations ask for $f_x^2 < 0$, which no camera has.) The missing number must come
# from elsewhere: the manufacturer's pixel size ($\alpha = s_y/s_x$), the control points through
# the direct method, alternated with the orthocenter as in §2.6.2, a second set of orthogonal
# directions or a second image, or the projection matrix method, which estimates all the
# intrinsic parameters at once (§3).

# %% [markdown]
# ## 6. When the orthocenter fails: the camera's pose (§5.2 c.iii)
#
# A vanishing point exists only if the lines' images are not parallel. When a family of 3D
# lines is parallel to the image plane, $(Rd)_Z = 0$ and the formula of section 1 divides by
# zero: the vanishing point is at infinity, and there is no triangle. The chapter's camera looks
# down at the cube with a tilt of 30°; level it (tilt 0°) and the cube's vertical edges are
# parallel to the image plane. calibkit refuses to return a point at infinity:

# %%
level = ck.chapter_camera(tilt=0.0)
vertical = ck.image_segments(level, cube.segments[2])
try:
    ck.vanishing_point(vertical)
except ck.DegenerateConfigurationError as exc:
    print(str(exc))

# %% [markdown]
# Exactly parallel lines are rare in a real image; *nearly* parallel lines are not, and they are
# worse, because they fail silently. Their vanishing point is far away and extremely sensitive
# to noise: at a tilt of 2° the vertical lines meet about 36 000 px below the image, and half a
# pixel of noise moves that anywhere from 30 000 to 45 000 px (the middle half of the draws).
# Let us measure. For each tilt, we add 0.5 px of noise to every segment end point, 100 times,
# find the centre with the orthocenter (true $\alpha$), and record how far it lands from the
# truth.
#
# **Predict first**, before you run the sweep and the widget at the end of this section:
# (1) between 2° and 60°, at which tilt do you expect the centre error to be smallest?
# (2) which vertex leaves first as you go towards 85°? (3) at the chapter's 30°, will the
# median centre error be above or below 20 px, and at 2°?

# %%
def centre_errors(cam, rng, trials=100, noise_px=0.5):
    """Orthocenter centre errors (px) of ``trials`` noisy draws; NaN where no centre exists."""
    exact = [ck.image_segments(cam, s) for s in cube.segments]
    errors = np.full(trials, np.nan)
    for k in range(trials):
        try:
            v = [ck.vanishing_point(s + rng.normal(0.0, noise_px, s.shape)) for s in exact]
            found = ck.image_center_from_vanishing_points(*v, aspect_ratio=cam.aspect_ratio)
        except ck.DegenerateConfigurationError:       # parallel lines: no triangle
            continue
        errors[k] = np.linalg.norm(found - cam.center)
    return errors


tilts = np.array([0, 0.5, 1, 2, 3, 4, 5, 7.5, 10, 12.5, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60,
                  65, 70, 75, 80, 85])
rng = np.random.default_rng(5)
tilt_errors = [centre_errors(ck.chapter_camera(tilt=float(t)), rng) for t in tilts]
sweep = {"tilt": tilts, "noise_px": 0.5, "trials": 100,
         "median": np.array([np.nanmedian(e) for e in tilt_errors]),
         "q25": np.array([np.nanpercentile(e, 25) for e in tilt_errors]),
         "q75": np.array([np.nanpercentile(e, 75) for e in tilt_errors]),
         "failures": np.array([np.count_nonzero(np.isnan(e)) for e in tilt_errors])}
for t in (0, 1, 2, 5, 10, 30, 60, 85):
    i = int(np.flatnonzero(tilts == t)[0])
    print(f"tilt {t:4.1f} deg: median centre error {sweep['median'][i]:6.1f} px "
          f"(middle half {sweep['q25'][i]:.1f} to {sweep['q75'][i]:.1f} px)")

# %%
fig, ax = plt.subplots(figsize=(8, 4.5))
ck.studies.plot_tilt_sweep(ax, sweep)
ax.axvline(30.0, color=ck.plotting.COLORS["frame"], ls="--", lw=1.0)
ax.annotate("the chapter's pose", (30.0, sweep["median"][tilts == 30][0]), xytext=(36, 12),
            arrowprops=dict(arrowstyle="->"), fontsize=9)
plt.show()

# %% [markdown]
# The error is smallest, below 20 px, for tilts around 10-15°, and grows towards both ends:
#
# - as the tilt goes to 0°, the vertical edges turn parallel in the image and $v_3$ runs off to
#   infinity — at 0° the centre is typically 140 px off;
# - as the tilt goes to 90° (looking straight down), the *horizontal* edges turn parallel in
#   the image and $v_1$, $v_2$ run off instead.
#
# Even the best pose leaves an error of nearly 20 px from half-pixel noise on 24 short
# segments — the same order that notebook 03 showed to spoil the rest of the calibration. The
# orthocenter is a clever idea and a fragile measurement; a target that shows long edges in all
# three directions, seen obliquely, helps it most.
#
# <details><summary>Answers to the predictions</summary>
#
# (1) Around 10°: 19.0 px, against 22.7 px at 5° and 26.0 px at 30°. (2) $v_1$ and $v_2$,
# whose horizontal edges turn parallel in the image as the camera looks straight down.
# (3) Above at both: 26.0 px at 30° and 28.1 px at 2°.
# </details>
##
# The tilt is not the only part of the pose that matters (§5.2 c.iii asks to vary the pose).
# The same loop over the azimuth (turning round the cube, 40° in the chapter's pose), the roll
# about the optical axis, and the distance, each from the chapter's pose with the other
# parameters kept. **Predict first:** which of the three will matter least, and why?

# %%
pose_axes = {
    "azimuth (°)": ([0, 5, 10, 20, 40, 60, 80, 85, 90],
                    lambda a: ck.widgets.posed_camera(4400.0, 30.0, a)),
    "roll (°)": ([0, 30, 60, 90],
                 lambda r: ck.widgets.posed_camera(4400.0, 30.0, 40.0, roll=r)),
    "distance (mm)": ([2500, 4400, 6000, 8000, 11000],
                      lambda d: ck.widgets.posed_camera(d, 30.0, 40.0)),
}
rng = np.random.default_rng(6)
fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), sharey=True)
for ax, (name, (values, make)) in zip(axes, pose_axes.items(), strict=True):
    errors = [centre_errors(make(float(x)), rng, trials=30) for x in values]
    median = np.array([np.nanmedian(e) for e in errors])
    ax.fill_between(values, [np.nanpercentile(e, 25) for e in errors],
                    [np.nanpercentile(e, 75) for e in errors], color="0.85", label="middle half")
    ax.plot(values, median, "o-", color=ck.plotting.COLORS["accent"], label="median")
    ax.set(xlabel=name, yscale="log")
    print(f"{name:14}: median centre error from {np.nanmin(median):.0f} to "
          f"{np.nanmax(median):.0f} px")
axes[0].set_ylabel("centre error (px), 0.5 px noise")
axes[0].legend(loc="upper right", fontsize=8)
fig.suptitle("the orthocenter's centre error against azimuth, roll and distance")
plt.show()

# %% [markdown]
# Near an azimuth of 0° or 90° the camera looks straight at one face, whose horizontal edges
# then run parallel in the image (the vanishing point of the other face's direction flies off):
# the same failure as a level camera, in another direction. The roll matters least: it turns
# the camera about its optical axis, which in square-pixel coordinates $(x_{im}, \alpha
# y_{im})$ is a rotation about the principal point. That leaves the vanishing triangle's shape
# alone there (in raw pixels, with $\alpha = 0.75$, the shape does change: a rotation in
# $(x, \alpha y)$ is a rotation and a shear in $(x, y)$), so the roll's medians stay within the
# scatter of 30 draws (24 to 41 px). Distance matters a lot: far away the cube's edges are short in the image and their
# images nearly parallel, so every vanishing point becomes a long extrapolation.

# %% [markdown]
# ### Tilt the camera yourself
#
# The widget draws the vanishing triangle for one tilt, from one fixed draw of the 0.5 px
# noise, in square-pixel coordinates $(x_{im}, \alpha y_{im})$ together with the image frame; a
# vertex that runs off the plot is marked by an arrow with its position in pixels. The title
# compares this draw's centre error with the median of the curve above.
#
# Check the predictions you wrote down at the start of this section: find the tilt with the
# smallest triangle, see which vertex leaves first towards 85°, and compare this draw's error
# with the median in the title. Then watch $v_3$ leave as you approach 0°, and $v_1$, $v_2$ as you approach 90°.
# Here it is first at a tilt of 2°.

# %%
tilt_figure = ck.plotting.LiveFigure(figsize=(6.5, 5.2), margins=(0.14, 0.97, 0.1, 0.87))


def show_tilt(tilt=2.0):
    """The noisy vanishing triangle at one tilt, with its centre error."""
    view = ck.studies.tilted_view(tilt, noise_px=0.5, seed=1)
    # round limits: the axes are drawn again only every few moves, the triangle every time
    ck.studies.plot_tilted_view(tilt_figure.axes, view, sweep=sweep, round_limits=True)
    tilt_figure.show()


show_tilt()

# %% tags=["nbval-ignore-output"]
tilt_widget = ck.widgets.interact(
    show_tilt, tilt=widgets.FloatSlider(value=2.0, min=0.0, max=85.0, step=0.5,
                                        description="tilt (deg)", continuous_update=False))

# %% [markdown]
# ## Summary
#
# - Parallel 3D lines meet in the image at a vanishing point; the ray to it is parallel to the
#   lines (§2.5.1). A least-squares vanishing point is a homogeneous system solved by SVD.
# - The vanishing points of three orthogonal families form a triangle whose orthocenter is the
#   image centre (§2.5.2) — in coordinates with square pixels. With the chapter's $\alpha = 0.75$
#   and $\alpha = 1$ assumed, the "centre" lands 313 px off (Figure 6).
# - Centre and aspect ratio depend on each other; alternating the orthocenter and the direct
#   method settles in a handful of rounds, because the direct method's $\alpha$ hardly depends
#   on the centre (§2.6.2).
# - With $\alpha$ known, the vanishing points also give the focal length (Q1.2); with $\alpha$
#   unknown, they leave a one-parameter family of centres (Q1.3).
# - The method needs all three vanishing points at a finite, well-measured distance: tilts near
#   0° or 90° make a family (nearly) parallel in the image, and with 0.5 px of noise the centre
#   error grows from under 20 px to well over 100 px (§5.2 c.iii).
#
# - The principal point need not be the frame's middle (a camera with it at (268, 249) is
#   found by the iteration to the last digit; the middle would be 13.9 px off).
#
# ### Self-check
#
# 1. Why must the lines be normalised before the SVD of the vanishing point?
#    <details><summary>Answer</summary>Then $\ell \cdot \tilde x$ is the distance of the point
#    from the line, and every segment counts alike; unnormalised lines weigh each by its length
#    in pixels.</details>
# 2. You apply the orthocenter theorem to pixel coordinates of a camera with $\alpha = 0.75$.
#    What goes wrong, and what is the fix?
#    <details><summary>Answer</summary>Perpendicularity in pixels is not perpendicularity on
#    the sensor; the centre lands 313 px off. Multiply $y$ by $\alpha$, take the orthocenter,
#    divide its $y$ by $\alpha$.</details>
# 3. Why does the §2.6.2 iteration converge so fast?
#    <details><summary>Answer</summary>The direct method's $\alpha$ hardly depends on the
#    centre, so even a poor centre gives a good $\alpha$, which gives a good centre.</details>
# 4. Which poses make the orthocenter fail?
#    <details><summary>Answer</summary>Any that makes a family of edges (nearly) parallel to
#    the image plane: a level camera, one looking straight down, one facing a face squarely,
#    or one very far away.</details>
#
# ### Common mistakes (the grader names each)
#
# - The vanishing point from the first two lines only, or from unnormalised lines; a column of
#   `Vt` for a row; the homogeneous vector returned as the point; $(y, x)$.
# - The centroid, circumcentre or incentre for the orthocenter.
# - $\alpha$ the wrong way round, ignored, or the centre left in the rescaled coordinates.
# - In the iteration: one round only, $\alpha$ never updated, $1/\alpha$ from the direct
#   method, stopping before it settles.
#
# **What comes next.** Notebook 05 estimates everything at once — centre, focal lengths and pose
# — from the 3 x 4 projection matrix (§3), with no vanishing points at all; its first three
# columns turn out to be the three vanishing points again.
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §2.5 (Figures 3, 4 and 6; Figure 5 is drawn in section 2 here), §2.6.2 and Question 1.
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
#
# **Further research (leaves the chapter).** The orthocenter theorem needs three *mutually
# orthogonal* directions. Man-made scenes (a building, a room) provide them, which is how
# single-view metrology and "Manhattan world" methods calibrate from one photo. Read how
# Hartley and Zisserman (§8.8) get $K$ from three vanishing points through the image of the
# absolute conic, then take a photo of a room or a building, mark two lines per direction by
# hand, and estimate the centre and the focal length of your camera. How does your result
# compare with the data sheet, and with notebook 10's calibration?
