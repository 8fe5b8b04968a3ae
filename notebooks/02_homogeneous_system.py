# %% [markdown]
# # 02 — From the camera model to a homogeneous system
#
# Eq. (1) maps ten camera parameters to pixels, but not linearly: the parameters sit in
# numerators *and* in the denominator $Z$. The direct parameter method (§2) first removes the
# denominator. What remains is one linear equation per control point in eight unknowns, the
# homogeneous system $A v = 0$ of eq. (6) — which the SVD of notebook 01 solves.
#
# **You will learn to**
#
# - derive eq. (3)-(6) from eq. (1), step by step, and check each step on the cube (§2.1);
# - build the matrix $A$ for the chapter's cube and camera, and solve $A v = 0$ by SVD (§2.3);
# - read its singular values, and see what they say about points that are coplanar, too few,
#   or noisy.
#
# **You need** notebook 00 (eq. 1, the cube and the chapter's camera) and notebook 01 (SVD,
# rank, the homogeneous system).

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $(X_i, Y_i, Z_i)$ | control point $i$ in **world** coordinates (the chapter drops the $w$) | 00: $(X, Y, Z)$ are camera coordinates; 06: $Z_i$ the depth |
# > | $(x_i, y_i)$ | its pixel coordinates **measured from the image centre**, $x_i = x_{im} - o_x$ (the chapter's $x'$) | 05: $x_i$ are raw pixels; 00: $(x, y)$ the image plane in mm |
# > | point $i$ | counted **from 0** in code and printouts (`world[0]` is point 0) | the chapter counts from 1: its $X_1$ is our point 0 |
# > | $v$, $\bar v$ | the 8 unknowns of eq. (5); the unit solution from the SVD | 04: $v_1, v_2, v_3$ are vanishing points |
# > | $v_1, \dots, v_8$; columns 1-8 of $A$ | numbered from 1 as in eq. (5) (`v[0]` in Python is $v_1$) | |
# > | $\gamma$ | the unknown scale, $\bar v = \gamma v$ (eq. 20) | 00: the third rotation angle; 10: Zhang's skew |
# > | $\alpha$ | the aspect ratio $f_x/f_y$ | 00: also the first rotation angle; 10: Zhang's $f_x$ |
# > | $\sigma_1 \ge \dots \ge \sigma_8$ | the singular values of $A$ | 06-07: $\sigma$ is also a noise level |

# %%
# %matplotlib inline
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

import calibkit as ck

ck.plotting.use_style()
np.set_printoptions(precision=3, suppress=True)

camera = ck.chapter_camera()
cube = ck.calibration_cube()
world = cube.points                      # (32, 3) mm
image = camera.project(world)            # (32, 2) px, exact
print(f"{len(world)} control points; f_x = {camera.fx:.3f}, f_y = {camera.fy:.3f}, "
      f"centre ({camera.ox:.0f}, {camera.oy:.0f})")

# %% [markdown]
# ## 1. One denominator for two equations (§2.1)
#
# For now, assume that we know the image centre $(o_x, o_y)$ (notebook 04 finds it from
# vanishing points). Then the centred coordinates $x' = x_{im} - o_x$ and $y' = y_{im} - o_y$ are
# known numbers, and eq. (1) reads
#
# $$x' = -f_x \frac{R_1 \cdot P_w + T_x}{R_3 \cdot P_w + T_z}, \qquad
#   y' = -f_y \frac{R_2 \cdot P_w + T_y}{R_3 \cdot P_w + T_z},$$
#
# where $R_i$ is the $i$-th row of $R$. Both fractions have the same denominator, the depth $Z$.
# Dividing one by the other removes it, together with the minus signs; multiplying out gives
# eq. (3):
#
# $$x' f_y (R_2 \cdot P_w + T_y) = y' f_x (R_1 \cdot P_w + T_x).$$
#
# Can we not simply take the centre as the origin and skip $o_x, o_y$? No: $x'$ and $y'$ must be
# measured from the true centre, or eq. (3) is false. Let us check eq. (3) on all 32 points,
# with the right centre and with one 20 px off:

# %%
R, T = camera.R, camera.T


def eq3_sides(center):
    xp, yp = (image - center).T
    left = xp * camera.fy * (world @ R[1] + T[1])
    right = yp * camera.fx * (world @ R[0] + T[0])
    return left, right


left, right = eq3_sides(camera.center)
scale = np.abs(left).max()
print("true centre:       max |left - right| / max |left| < 1e-12:",
      np.abs(left - right).max() / scale < 1e-12)
left, right = eq3_sides(camera.center + [20.0, 0.0])
print(f"centre 20 px off:  max |left - right| / max |left| = "
      f"{np.abs(left - right).max() / scale:.3f}")

# %% [markdown]
# ### What eq. (3) says, in a picture: the radial alignment constraint
#
# Rewrite eq. (3) with $\alpha = f_x/f_y$ as $x' Y = (\alpha y') X$, where $(X, Y)$ are the
# point's camera coordinates. It says the two plane vectors $(x', \alpha y')$ and $(X, Y)$ are
# parallel: the image point, seen from the image centre (with $y'$ stretched by $\alpha$ so
# that both axes count in the same unit), lies on the line through the centre in the direction
# of the 3D point seen from the optical axis. Neither the depth $Z$ nor $f_x$ enters. The
# picture shows it for every control point: each image point sits on the radial line of its
# own 3D point (opposite to $(X, Y)$, the chapter's minus signs). Sliding one point along the
# depth axis, or changing $f_x$, moves its image only *along* that line (the open circles):
# eq. (3) cannot see those moves, which is why $T_z$ and $f_x$ are left for §2.4.5.

# %%
P = world @ R.T + T                                   # camera coordinates
xp, yp = (image - camera.center).T
stretched = np.column_stack([xp, camera.aspect_ratio * yp])      # (x', alpha y')
direction = -P[:, :2] / np.linalg.norm(P[:, :2], axis=1, keepdims=True)
cross = stretched[:, 0] * direction[:, 1] - stretched[:, 1] * direction[:, 0]
print("every (x', alpha y') is parallel to -(X, Y): max |cross| / max |x'| < 1e-12:",
      np.abs(cross).max() / np.abs(xp).max() < 1e-12)

fig, ax = plt.subplots(figsize=(6.2, 6.2))
reach = 1.15 * np.abs(stretched).max()
for d in direction:
    ax.plot([0, reach * d[0]], [0, reach * d[1]], color="0.8", lw=0.8, zorder=1)
for face, color in ck.plotting.FACE_COLORS.items():
    sel = cube.face == face
    if sel.any():
        ax.plot(*stretched[sel].T, "o", color=color, label=f"image points, face {face.upper()}")
k = 21                                                    # one point, moved along its depth
for depth_factor in (0.75, 1.4, 2.0):
    Pk = P[k] * [1.0, 1.0, depth_factor]
    ax.plot(-camera.fx * Pk[0] / Pk[2], -camera.fx * Pk[1] / Pk[2], "o", mfc="none",
            color="k", ms=7)
ax.plot([], [], "o", mfc="none", color="k", label=f"point {k + 1}, other depths $Z$")
ax.plot(0, 0, "k+", ms=12)
ax.set(aspect="equal", xlim=(-reach, reach), ylim=(reach, -reach),
       xlabel=r"$x' = x_{im} - o_x$ (px)", ylabel=r"$\alpha\, y'$ (px, y down)",
       title="eq. (3): each image point on the radial line of its 3D point")
ax.legend(loc="lower left", fontsize=8)
plt.show()

# %% [markdown]
# ## 2. Eight unknowns (eq. 4-5)
#
# Eq. (3) contains the unknowns $f_x$ and $f_y$ only through their ratio: divide by $f_y$ and
# write $\alpha = f_x/f_y$. Dropping the primes ($x_i, y_i$ are now the centred coordinates of
# point $i$) and the subscript $w$, every term is a known product times one unknown:
#
# $$x_i X_i v_1 + x_i Y_i v_2 + x_i Z_i v_3 + x_i v_4 - y_i X_i v_5 - y_i Y_i v_6 - y_i Z_i v_7 - y_i v_8 = 0
# \qquad (4)$$
#
# with
#
# $$v = (r_{21}, r_{22}, r_{23}, T_y, \alpha r_{11}, \alpha r_{12}, \alpha r_{13}, \alpha T_x). \qquad (5)$$
#
# Stacking eq. (4) for $N$ points gives $A v = 0$ (eq. 6), with one row
# $(x_i X_i, x_i Y_i, x_i Z_i, x_i, -y_i X_i, -y_i Y_i, -y_i Z_i, -y_i)$ per point. Since we know
# the camera, we can write down the true $v$ and check that it solves the system. For the
# first point the row is:

# %%
alpha = camera.aspect_ratio
v_true = np.array([*R[1], T[1], *(alpha * R[0]), alpha * T[0]])      # eq. (5)
print("v_true =", np.round(v_true, 3) + 0.0)

A = ck.direct_system(world, image, camera.center)
print("point 0: (X, Y, Z) =", world[0], " (x_im, y_im) =", np.round(image[0], 3))
print("row 0 of A:", np.round(A[0], 1) + 0.0)
print("A has shape", A.shape)
print("|A v_true| / (|A| |v_true|) < 1e-12:",
      np.linalg.norm(A @ v_true) / (np.linalg.norm(A) * np.linalg.norm(v_true)) < 1e-12)

# %% [markdown]
# The entries of a row differ a lot in size: $x_i X_i$ is of order $100 \cdot 1000 = 10^5$
# while $x_i$ is of order 100. Remember this when we look at the singular values.
#
# ## Exercise 1 — build $A$ (3 points)
#
# Write `direct_system_student` without calling `ck.direct_system`. Before you code, check your
# reading of eq. (4) on the printed row 1: which of its entries is $x_1$ alone, and is it the
# pixel coordinate $x_{im}$ or the centred $x_1 = x_{im} - o_x$? Keep eq. (4)'s order and signs
# exactly: $+x_i$ terms first, then the $-y_i$ terms, each in the order $X, Y, Z, 1$ (the
# exercise fixes this order; $-A$ would solve the same system, but notebook 03 reads $v$ in
# this order). The grader's centres are not $(256, 256)$ and its cameras not the chapter's.

# %% nbgrader={"grade": false, "grade_id": "nb02_build_A_solution", "locked": false, "schema_version": 3, "solution": true}
def direct_system_student(world, image, center):
    """The matrix A of the homogeneous system A v = 0 (eq. 4-6).

    Parameters
    ----------
    world : (N, 3) ndarray
        Control points (X, Y, Z) in mm, one per row.
    image : (N, 2) ndarray
        Their images (x_im, y_im) in pixels.
    center : (2,) ndarray
        The image centre (o_x, o_y) in pixels.

    Returns
    -------
    A : (N, 8) ndarray
        Row i is (x X, x Y, x Z, x, -y X, -y Y, -y Z, -y) for point i, where
        x = x_im - o_x and y = y_im - o_y (eq. 4).
    """
    ### BEGIN SOLUTION
    x = image[:, 0] - center[0]
    y = image[:, 1] - center[1]
    X, Y, Z = world.T
    return np.column_stack([x * X, x * Y, x * Z, x, -y * X, -y * Y, -y * Z, -y])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb02_build_A_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb02.check_direct_system(direct_system_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb02.check_direct_system(direct_system_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 3. Rank 7, and the solution by SVD (§2.3)
#
# $v$ has eight entries, but $A v = 0$ cannot fix its scale: $c\,v$ solves the system for any
# $c$. So there are only seven independent unknowns, and for $N \ge 7$ points that are not
# coplanar the chapter states $\mathrm{rank}(A) = 7$: seven non-zero singular values and one
# zero. The solution is the right singular vector of that zero singular value, the last row of
# $V^T$ (eq. 18-19):

# %%
U_A, s_A, Vt_A = np.linalg.svd(A)
print("sigma_i / sigma_1, i = 1..7:", ", ".join(f"{r:.2g}" for r in s_A[:7] / s_A[0]))
print("sigma_8 / sigma_1 < 1e-12:", s_A[7] / s_A[0] < 1e-12, " -> rank", ck.numerical_rank(A))

e8 = Vt_A[-1]                                                # eq. (19) with c = 1
e8 = e8 * np.sign(e8 @ v_true)                               # pick the sign of v_true
c = e8[3] / v_true[3]
print(f"|e_8| = {np.linalg.norm(e8):.3f};  e_8 = c v_true with c = {c:.4e} = 1/|v_true|:",
      np.allclose(e8, c * v_true), np.isclose(c, 1 / np.linalg.norm(v_true)))
print("e_8 / c =", np.round(e8 / c, 3) + 0.0)

fig, ax = plt.subplots(figsize=(6.5, 4))
ck.plotting.plot_singular_values(ax, s_A, label="32 points on two faces, exact",
                                 annotate=True)
ax.set_title("singular values of A (eq. 6): rank 7")
ax.legend(loc="lower left")
plt.show()

# %% [markdown]
# Two remarks on the spectrum:
#
# - $\sigma_8$ is rounding noise, about $10^{-16}$ of $\sigma_1$ (drawn at the plot's floor):
#   exactly zero in exact arithmetic.
# - $\sigma_7$ is only $3 \cdot 10^{-4}$ of $\sigma_1$: $\sigma_1/\sigma_7 \approx 3300$. Do not
#   read that as "noise is amplified 3300 times". It mostly measures the *units*: the columns
#   mix sizes $x_i X_i \approx 10^5$ and $x_i \approx 10^2$ because the world is in mm. Write
#   the same points in metres and the ratio drops to about 16 (the cell below), yet it is the
#   same camera, the same image and, after undoing the units, the same calibration with the
#   same errors. The number to watch is the gap between $\sigma_8$ and $\sigma_7$ (section 5),
#   and notebook 03 §6 makes the same point about eq. (28).
#
# %%
for unit, factor in (("mm", 1.0), ("m", 1e-3)):
    s_unit = np.linalg.svd(ck.direct_system(factor * world, image, camera.center),
                           compute_uv=False)
    print(f"world in {unit:2}: sigma_1 / sigma_7 = {s_unit[0] / s_unit[6]:7.1f}")

# %% [markdown]
# `ck.solve_homogeneous(A)` returns the same unit vector (with some sign) together with the
# singular values, and refuses a system whose $\sigma_7$ is negligible too — the next section
# shows when that happens.
#
# ## Exercise 2 — solve for $v$ (3 points)
#
# From the data to the unit solution of eq. (6). You may use your `direct_system_student`
# (or `ck.direct_system`) and `np.linalg.svd`. The answer is defined only up to sign, so
# either sign is accepted — but return it with unit length, as the next notebook expects.
# When the solution is not unique (the second-smallest singular value is negligible too,
# $\sigma_7 / \sigma_1 < 10^{-10}$), raise a `ValueError` instead of returning an arbitrary
# vector.

# %% nbgrader={"grade": false, "grade_id": "nb02_solve_v_solution", "locked": false, "schema_version": 3, "solution": true}
def solve_for_v_student(world, image, center):
    """Unit solution v of A v = 0 (eq. 6, 18-19) for the direct method.

    Parameters
    ----------
    world : (N, 3) ndarray
        Control points in mm.
    image : (N, 2) ndarray
        Their images in pixels (possibly noisy).
    center : (2,) ndarray
        The image centre (o_x, o_y).

    Returns
    -------
    v : (8,) ndarray
        |v| = 1: the right singular vector of A for its smallest singular value. Either sign.

    Raises
    ------
    ValueError
        If sigma_7 / sigma_1 < 1e-10 (the points are coplanar, say): then v is not unique.
    """
    ### BEGIN SOLUTION
    A = ck.direct_system(world, image, center)
    _, s, Vt = np.linalg.svd(A)
    if len(s) < 7 or s[6] / s[0] < 1e-10:
        raise ValueError("A has rank < 7: the solution v is not unique up to scale")
    return Vt[-1]
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb02_solve_v_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb02.check_solve_for_v(solve_for_v_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb02.check_solve_for_v(solve_for_v_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 4. Coplanar points
#
# Why does the chapter insist on points that are *not* coplanar? **Predict first.** Keep only
# the 16 points on one face, $X_w = 0$. $A$ then has 16 rows and 8 columns, and for the whole
# cube its rank was 7. What rank will it have now: still 7, or less, and if less, by how much?
# (Hint: look at what $X_i = 0$ does to two of the columns.) Then run the cell.

# %%
on_face = cube.face == "x"
A_face = ck.direct_system(world[on_face], image[on_face], camera.center)
print("face X_w = 0:  rank", ck.numerical_rank(A_face))

# %% [markdown]
# <details><summary>Answer</summary>
#
# Rank 5: one less than the two zero columns alone would explain (8 - 2 = 6). With $X_i = 0$ for every
# point, so columns 1 and 5 of $A$ are zero and
# $v_1$, $v_5$ can be anything: two more directions solve $A v = 0$. The same happens on any
# plane $n \cdot P_w = d$ (notebook 01 fitted one): there the constant 1 in each half of the row
# can be traded for $n \cdot P_w / d$, and the vectors $(n, -d, 0, 0, 0, 0)$ and
# $(0, 0, 0, 0, n, -d)$ solve the system as well. Three independent solutions, rank
# $8 - 3 = 5$. (For the face $X_w = 0$, $n = (1, 0, 0)$ and $d = 0$: the two extra solutions
# are the zero columns, and the third is the true $v$.) The cell below checks it on the face
# and on a tilted plane.
# </details>

# %%
s_face = np.linalg.svd(A_face, compute_uv=False)
print("face X_w = 0:  rank", ck.numerical_rank(A_face),
      "; columns 1 and 5 are zero:", np.all(A_face[:, [0, 4]] == 0))

# a tilted plane through the cube: n . P = d
n, d = np.array([1.0, 1.0, 0.5]) / 1.5, 700.0
rng = np.random.default_rng(7)
uv = rng.uniform(-400.0, 400.0, size=(20, 2))
e1 = np.cross(n, [0.0, 0.0, 1.0])
e1 /= np.linalg.norm(e1)
e2 = np.cross(n, e1)
tilted = d * n + uv[:, :1] * e1 + uv[:, 1:] * e2
A_tilted = ck.direct_system(tilted, camera.project(tilted), camera.center)
s_tilted = np.linalg.svd(A_tilted, compute_uv=False)
print("tilted plane:  rank", ck.numerical_rank(A_tilted))
extra = np.concatenate([n, [-d], np.zeros(4)])
print("(n, -d, 0, 0, 0, 0) solves it:",
      np.linalg.norm(A_tilted @ extra) / (np.linalg.norm(A_tilted) * np.linalg.norm(extra)) < 1e-12)

try:
    ck.solve_homogeneous(A_face)
except ck.DegenerateConfigurationError as error:
    print("ck.solve_homogeneous:", str(error).split(":")[0])

# %% [markdown]
# Fewer than seven points fail in the same way, for a simpler reason: $N$ rows give a rank of
# at most $N$. The spectra side by side:

# %%
few = ck.widgets.direct_spectrum(n_points=6, seed=3)
fig, ax = plt.subplots(figsize=(6.5, 4.2))
ck.plotting.plot_singular_values(ax, s_A, label="32 points, two faces: rank 7")
ck.plotting.plot_singular_values(ax, s_face, label="16 points on the face $X_w = 0$: rank 5")
ck.plotting.plot_singular_values(ax, s_tilted, label="20 points on a tilted plane: rank 5")
ck.plotting.plot_singular_values(ax, few.singular_values, label="6 points: rank 6")
ax.set_title("coplanar or too few points leave several zero singular values")
ax.legend(loc="lower left", fontsize=8)
plt.show()

# %% [markdown]
# ## 5. Noise and the rank
#
# Real image points are located to a fraction of a pixel, not exactly. **Predict first:** with
# 0.5 px of noise on the 32 points, what happens to the rank of $A$, and to $\sigma_8$? Will
# the SVD's solution still be usable?
#
# With noise, eq. (4) no longer holds exactly for any $v$, so no singular value is zero: $A$
# has full rank 8. The
# chapter's remedy (§2.3) is the one of notebook 01: take the singular vector of the *smallest*
# singular value, which minimises $\|A v\|$ over unit vectors. It works as long as $\sigma_8$
# stays well separated from $\sigma_7$. With the chapter's suggested 0.5 px of noise:

# %%
rng = np.random.default_rng(5)
noisy_image = image + 0.5 * rng.standard_normal(image.shape)
A_noisy = ck.direct_system(world, noisy_image, camera.center)
v_noisy, s_noisy = ck.solve_homogeneous(A_noisy)
print("rank with 0.5 px noise:", ck.numerical_rank(A_noisy))
print(f"sigma_7 / sigma_1 = {s_noisy[6] / s_noisy[0]:.2e}, "
      f"sigma_8 / sigma_1 = {s_noisy[7] / s_noisy[0]:.2e}, "
      f"sigma_8 / sigma_7 = {s_noisy[7] / s_noisy[6]:.3f}")
cosine = abs(v_noisy @ v_true) / np.linalg.norm(v_true)
print(f"angle between the noisy v and the true one: {np.degrees(np.arccos(min(cosine, 1.0))):.3f} degrees")

# %% [markdown]
# $\sigma_8$ is now about $3 \cdot 10^{-6}$ of $\sigma_1$ instead of $10^{-16}$, still a factor
# of about 90 below $\sigma_7$, and the solution moved by a fraction of a degree. How does
# $\sigma_8$ grow with the noise? Twenty noise levels from 0.01 to 10 px, the same seed each
# time:

# %%
levels = np.geomspace(0.01, 10.0, 20)
ratios = []
for level in levels:
    s_level = ck.widgets.direct_spectrum(32, noise=level, seed=11).singular_values
    ratios.append([s_level[7] / s_level[0], s_level[6] / s_level[0]])
ratios = np.array(ratios)

fig, ax = plt.subplots(figsize=(6.5, 4))
ax.loglog(levels, ratios[:, 0], "o-", label=r"$\sigma_8/\sigma_1$")
ax.loglog(levels, ratios[:, 1], "s-", label=r"$\sigma_7/\sigma_1$")
ax.set(xlabel="image noise, standard deviation (px)", ylabel="relative singular value",
       title=r"noise lifts $\sigma_8$ in proportion; $\sigma_7$ stays")
ax.legend()
plt.show()
slope = np.polyfit(np.log(levels[:10]), np.log(ratios[:10, 0]), 1)[0]
print(f"slope of sigma_8 against the noise (log-log, below 0.3 px): {slope:.2f}")

# %% [markdown]
# $\sigma_8$ grows in proportion to the noise (slope 1 on the log-log plot), while $\sigma_7$,
# which belongs to the geometry, hardly moves. At 10 px the gap between them has shrunk to a
# factor of about 4, and $\sigma_7$ itself starts to drop: the data are becoming too poor to
# single out one solution $v$.
#
# ## 6. Explore: points, coplanarity, noise
#
# `ck.widgets.direct_spectrum(n_points, coplanar, noise, seed)` picks `n_points` of the cube's
# control points at random (only the face $X_w = 0$ when `coplanar`), adds image noise and
# returns the singular values of $A$. **Predict first:** for 7 points without noise, and for 16
# coplanar points with 0.5 px of noise, how many singular values will sit near the floor?
# Four settings first:

# %%
settings = [(32, False, 0.0), (32, False, 0.5), (16, True, 0.5), (7, False, 0.0)]
fig, ax = plt.subplots(figsize=(6.5, 4.2))
for n_points, coplanar, noise in settings:
    spec = ck.widgets.direct_spectrum(n_points, coplanar, noise, seed=0)
    label = (f"{n_points} points{' on one face' if coplanar else ''}, noise {noise:g} px: "
             f"rank {spec.rank}")
    ck.plotting.plot_singular_values(ax, spec.singular_values, label=label)
ax.set_title("singular values of A for four choices of data")
ax.legend(loc="lower left", fontsize=8)
plt.show()

# %% [markdown]
# Coplanar points *with* image noise keep two exact zeros: noise lifts $\sigma_6$ (the true $v$
# no longer fits exactly), but the two extra solutions $(n, -d, 0, \dots)$ and
# $(0, \dots, n, -d)$ depend on the world points alone, so image noise cannot touch them —
# rank 6. Errors in the 3D points would lift them too, to tiny but non-zero values, and then
# only the *gap* between $\sigma_7$ and $\sigma_8$, not the rank, reveals that the solution is
# not unique.
#
# Now the widget:

# %% tags=["nbval-ignore-output"]
# axes drawn again only for a new range, the spectrum at each move
spectrum_figure = ck.plotting.LiveFigure(figsize=(6.5, 4.2), margins=(0.13, 0.97, 0.12, 0.86))


def spectrum_widget(n_points=32, coplanar=False, noise=0.5, seed=0):
    spec = ck.widgets.direct_spectrum(n_points, coplanar, noise, seed)
    ax = spectrum_figure.axes
    ck.plotting.plot_singular_values(ax, spec.singular_values, annotate=True, plain_ticks=True)
    s = spec.singular_values
    top = 10.0 ** np.ceil(np.log10(10 * s[0]))  # whole decades, from above sigma_1 ...
    ax.set_ylim(1e-19 * top, top)               # ... down past rounding noise (1e-16 sigma_1)
    gap = f"σ8/σ7 = {s[7] / s[6]:.2e}" if s[6] > 0 else "σ7 = 0"
    ax.set_title(f"{len(spec.world)} points{' (coplanar)' if coplanar else ''}, "
                 f"noise {noise:g} px: rank {spec.rank}, {gap}"
                 + (f"\n{spec.note}" if spec.note else ""), fontsize=10)
    spectrum_figure.show()


spectrum_ui = ck.widgets.interact(spectrum_widget,
                 n_points=widgets.IntSlider(value=32, min=4, max=32, description="points",
                                            continuous_update=False),
                 coplanar=widgets.Checkbox(value=False, description="one face only"),
                 noise=widgets.FloatSlider(value=0.5, min=0.0, max=5.0, step=0.1,
                                           description="noise px", continuous_update=False),
                 seed=widgets.IntSlider(value=0, min=0, max=20, description="seed",
                                        continuous_update=False))

# %% [markdown]
# ## Summary
#
# - Dividing the two lines of eq. (1) removes the depth: eq. (3). With $\alpha = f_x/f_y$ it is
#   linear in the eight unknowns $v$ of eq. (5), one equation per point: $A v = 0$ (eq. 4, 6).
#   It needs the image centre.
# - For $N \ge 7$ non-coplanar points $A$ has rank 7 and $v$ is the last row of $V^T$, up to
#   scale and sign (eq. 18-19).
# - Coplanar points give rank 5 (three independent solutions); fewer than 7 points also leave
#   $v$ undetermined. Check $\sigma_7/\sigma_1$.
# - Noise makes $\sigma_8$ non-zero (rank 8), proportionally to the noise; the last singular
#   vector is still the least-squares answer while $\sigma_8 \ll \sigma_7$.
# - $\sigma_1/\sigma_7$ depends on the units of the world points; it is not a noise gain.
#
# ### Self-check
#
# 1. Why must $x'$ and $y'$ be measured from the image centre in eq. (3)?
#    <details><summary>Answer</summary>Eq. (3) says $(x', \alpha y')$ points along the radial
#    line of the 3D point through the principal point. Measured from another origin the image
#    point is off that line, and eq. (3) fails (section 1: a relative error of 0.28 at 20 px).
#    </details>
# 2. 16 points on one face of the cube: what is the rank of $A$, and why?
#    <details><summary>Answer</summary>5: on a plane $n \cdot P_w = d$ the vectors
#    $(n, -d, 0, 0, 0, 0)$ and $(0, 0, 0, 0, n, -d)$ also solve $A v = 0$, three solutions in
#    all.</details>
# 3. With 0.5 px of noise, which singular vector do you take, and when does that stop working?
#    <details><summary>Answer</summary>The one of the smallest singular value, $\sigma_8$; it
#    stops being reliable as $\sigma_8$ approaches $\sigma_7$ (a factor of about 4 at 10 px).
#    </details>
# 4. Does eq. (3) tell you $f_x$ or $T_z$?
#    <details><summary>Answer</summary>No: moving a point along its depth or changing $f_x$
#    slides its image along the radial line, which eq. (3) does not see. Both come later, from
#    eq. (28).</details>
#
# ### Common mistakes (the grader names each)
#
# - Pixel coordinates $x_{im}$ where eq. (4) needs $x' = x_{im} - o_x$ (or the centre added).
# - $x$ and $y$ swapped, the minus sign missing or on the wrong half, the halves swapped, the
#   column of ones out of place.
# - The projection matrix method's $2N \times 12$ system instead of the $N \times 8$ one.
# - For $v$: the singular vector of the largest singular value, a column of `Vt` for a row, a
#   vector that is not of unit length, no `ValueError` for coplanar points.
#
# **What comes next.** $v$ is known only up to a factor $\gamma$: $\bar v = \gamma\,(r_{21},
# \dots, \alpha T_x)$ (eq. 20). Notebook 03 uses the orthogonality of $R$ to recover $|\gamma|$
# and $\alpha$ (eq. 22-24), then the rows of $R$, $T_x$, $T_y$ and the sign $s$ (§2.4).
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §2.1 (eq. 3-6), §2.2.4 and §2.3.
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
# **Further research (leaves the chapter).** Eq. (3) is Tsai's *radial alignment constraint*: it
# holds whatever the focal length and the radial distortion, which is why Tsai's method can
# estimate distortion later. Read Tsai's 1987 derivation, then verify the claim numerically:
# give the chapter's camera a radial distortion $k_1 = -0.3$ (`Camera(..., k1=)`), build $A$
# from the distorted image, and check that $\bar v$ is unchanged while the reprojection error of
# the pinhole camera is not. What breaks the constraint (a wrong centre? tangential
# distortion?)?
