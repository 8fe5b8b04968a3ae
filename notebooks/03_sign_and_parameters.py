# %% [markdown]
# # 03 — From the vector v to the camera: scale, sign and the remaining parameters
#
# Notebook 02 ended with a unit vector $\bar v$ that solves $A v = 0$. It holds the camera,
# but scrambled: eight numbers, multiplied by an unknown factor, in which a rotation, a
# translation and the aspect ratio are mixed together (eq. 5). This notebook unscrambles it,
# one physical fact at a time, and so finishes the direct parameter method of §2.6.1.
#
# **You will learn to**
#
# - read the scale $|\gamma|$ and the aspect ratio $\alpha$ off $\bar v$ with the unit length of
#   a rotation's rows (eq. 22-24);
# - recover the first two rows of $R$ and $T_x, T_y$, all up to one common sign $s$ (eq. 25);
# - decide that sign by letting every point vote, using $Z > 0$ and $f_x > 0$ (§2.4.3);
# - complete $R$ with a vector product and make it exactly orthogonal with the SVD (§2.4.4);
# - find $T_z$ and $f_x$ by least squares (eq. 28-29), and run the complete method against the
#   ground truth;
# - see what happens to all of this when the image centre you assume is wrong (§5.2 c.ii).
#
# **You need** notebooks 00 (the camera model and its signs), 01 (the SVD) and 02 (the system
# $A v = 0$ of eq. 4-6).

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $\bar v$ | the unit solution of $A v = 0$ (eq. 6, notebook 02) | |
# > | $\gamma$ | the unknown scale of $\bar v$, $\bar v = \gamma\,(r_{21}, \dots, \alpha T_x)$ (eq. 20) | 00: the third rotation angle; 10: Zhang's skew |
# > | $\alpha$ | the aspect ratio $f_x/f_y$ | 00: also the first rotation angle (tables: "rot. angle a"); 10: Zhang's $f_x$ |
# > | $s$ | the common sign $\pm 1$ of eq. (25) | 00: $s_x, s_y$ the pixel size; 05: the scale of $\hat M = sM$; 10: the scale of a homogeneous point |
# > | $R_1, R_2, R_3$ | the *rows* of $R$ (as column vectors) | 10: $r_1, r_2, r_3$ are its *columns* |
# > | $x', y'$ | pixel coordinates measured from the assumed centre, $x_{im} - o_x$ | 00: $(x, y)$ is the image plane in mm |
# > | $X_i, Y_i, Z_i$ | point $i$ in world coordinates (eq. 4) | 00: $(X, Y, Z)$ are camera coordinates |
# >
# > Every sign rule of the course, and why $T_z > 0$ cannot decide $s$ here, is in notebook
# > 00's [Signs in one page](00_camera_model.ipynb#signs-in-one-page).

# %%
# %matplotlib inline
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

import calibkit as ck

ck.plotting.use_style()
np.set_printoptions(precision=4, suppress=True)

# %% [markdown]
# ## 1. Where notebook 02 left us
#
# We take the chapter's camera and cube, project the 32 control points, build $A$ with the
# known image centre $(256, 256)$ and solve $A v = 0$ by SVD. The SVD hands back a unit vector,
# but whether it hands back $\bar v$ or $-\bar v$ is up to the linear-algebra library. To get
# the same numbers on every machine we pick the one whose largest entry is positive. The camera
# we end up with does not depend on that choice; section 4 shows why.

# %%
camera = ck.chapter_camera()
cube = ck.calibration_cube()
world = cube.points
image = camera.project(world)
center = camera.center

A = ck.direct_system(world, image, center)
v, singular_values = ck.solve_homogeneous(A)
if v[np.argmax(np.abs(v))] < 0:
    v = -v
print("v =", np.round(v, 6) + 0.0)
print(f"sigma_8 / sigma_1 < 1e-9: {singular_values[-1] / singular_values[0] < 1e-9}")

# %% [markdown]
# Eq. (5) says what these eight numbers *should* be:
# $(r_{21}, r_{22}, r_{23}, T_y, \alpha r_{11}, \alpha r_{12}, \alpha r_{13}, \alpha T_x)$. Our
# $\bar v$ is that vector times some factor $\gamma$ (eq. 20). Since we know the true camera
# here, we can check — a luxury a real calibration does not have.

# %%
R, T, alpha_true = camera.R, camera.T, camera.aspect_ratio
v_eq5 = np.concatenate([R[1], [T[1]], alpha_true * R[0], [alpha_true * T[0]]])
gamma = v @ v_eq5 / (v_eq5 @ v_eq5)          # the best factor between the two
print("eq. (5) vector =", np.round(v_eq5, 3) + 0.0)
print(f"gamma = {gamma:.6f}")
print(f"v = gamma * (eq. 5 vector), max error < 1e-9: {np.abs(v - gamma * v_eq5).max() < 1e-9}")

# %% [markdown]
# So $\gamma \approx -0.001345$: tiny, because $\bar v$ has unit length while $T_y$ alone is
# $-742$ mm, and negative, because of the sign we picked for $\bar v$. Our task is to find
# $\gamma$ *without* knowing the camera, and then undo it.
#
# ### A warning before we start: $f_x$ and $T_z$ come as a pair
#
# $\bar v$ holds neither $T_z$ nor $f_x$: they are left for the very last step (eq. 28), and
# they are the two numbers the image pins down worst. Move the camera back along its optical
# axis by $\Delta T_z$ and zoom in so that $f$ grows in proportion: the image of the 1 m cube,
# 4.4 m away, barely changes, because every point's image depends on $f/Z$ and all the $Z$
# grow together. The picture shows the reprojection RMS (how far the image moves, per point)
# over a grid of $(\Delta T_z, \Delta f)$, for the exact image: a long, thin valley along
# $f/T_z = $ const. Moving 400 mm back and zooming by 93 px in proportion changes the image by
# less than 0.4 px per point, less than half a pixel of noise (the dashed contour) would hide;
# changing $f_x$ alone by 4-5 px already costs as much. Keep this picture in mind for §6 and for
# notebook 06.

# %%
d_tz = np.linspace(-400.0, 400.0, 41)
d_f = np.linspace(-100.0, 100.0, 41)
rms_grid = np.empty((d_f.size, d_tz.size))
for i, df in enumerate(d_f):
    for j, dz in enumerate(d_tz):
        k = 1.0 + df / camera.fx                   # zoom f_x and f_y by the same factor
        moved = camera.replace(fx=k * camera.fx, fy=k * camera.fy, T=camera.T + [0.0, 0.0, dz])
        rms_grid[i, j] = np.sqrt(np.mean(np.sum((moved.project(world) - image) ** 2, axis=1)))

fig, ax = plt.subplots(figsize=(6.8, 4.6))
shade = ax.contourf(d_tz, d_f, rms_grid, levels=[0, 0.25, 0.5, 1, 2, 4, 8, 16], cmap="Blues_r",
                    extend="max")
ax.contour(d_tz, d_f, rms_grid, levels=[0.5], colors="k", linestyles="--", linewidths=1)
ax.plot(d_tz, camera.fx * d_tz / camera.T[2], color="C3", lw=1,
        label=r"$f_x/T_z$ constant")
fig.colorbar(shade, ax=ax, label="reprojection RMS (px per point)")
ax.set(xlabel=r"$\Delta T_z$ (mm)", ylabel=r"$\Delta f_x$ (px, $f_y$ in proportion)",
       title=r"the image fixes $f_x/T_z$ far better than $f_x$ or $T_z$")
ax.legend(loc="upper left")
plt.show()
print(f"T_z = {camera.T[2]:.0f} mm, f_x = {camera.fx:.1f} px: "
      f"f_x / T_z = {camera.fx / camera.T[2]:.4f} px/mm")

# %% [markdown]
# ## 2. The scale $|\gamma|$ and the aspect ratio $\alpha$ (§2.4.1)
#
# The rows of a rotation matrix have unit length (eq. 21). Eq. (5) says what $\bar v$ is made
# of: one unknown factor $\gamma$ times a mixture of rows of $R$, the aspect ratio and
# translations. A block of entries that is $\gamma$ times a unit row has length $|\gamma|$,
# whatever the row (eq. 22); a block that is $\gamma\alpha$ times a unit row has length
# $\alpha|\gamma|$ (eq. 23); and the ratio of the two lengths no longer contains $\gamma$
# (eq. 24). Translations are not unit vectors, so they belong to neither length. Exercise 1
# asks you to find the blocks in eq. (5); the library's answer is printed first, to compare.

# %%
gamma_abs, alpha = ck.scale_and_aspect_ratio(v)
print(f"|gamma| = {gamma_abs:.6f}   (|gamma| from the truth: {abs(gamma):.6f})")
print(f"alpha   = {alpha:.6f}   (true f_x/f_y = {alpha_true:.6f})")

# %% [markdown]
# The aspect ratio comes out as 0.75 from the image, the cube and the image centre, which we
# gave the method (it is the true one here; section 8 shows what a wrong one costs). Mind which
# way up it is. The chapter's pixels are wider than tall, $s_x = 8.8/512$ mm $= 17.2\,\mu m$ against
# $s_y = 6.6/512$ mm $= 12.9\,\mu m$, so one millimetre on the sensor spans fewer pixels
# across than down: $f_x = f/s_x < f_y = f/s_y$ and $\alpha = f_x/f_y = s_y/s_x = 0.75$. Its
# reciprocal, 1.333, is the classic slip.

# %% [markdown]
# ## Exercise 1 — scale and aspect ratio (2 points)
#
# The cell above called `ck.scale_and_aspect_ratio`; write eq. (22) and (24) yourself. Which
# entries of $\bar v$ belong to a unit row of $R$, and which to a translation? The grader hands
# you solution vectors of other cameras, none with $\alpha = 1$, scaled by arbitrary factors,
# positive and negative (every multiple of $\bar v$ solves $A v = 0$).

# %% nbgrader={"grade": false, "grade_id": "nb03_scale_solution", "locked": false, "schema_version": 3, "solution": true}
def scale_and_aspect_ratio_student(v):
    """The scale |gamma| and the aspect ratio alpha from a solution of A v = 0 (eq. 22-24).

    Parameters
    ----------
    v : (8,) ndarray
        A nonzero solution of eq. (6): gamma * (r21, r22, r23, Ty, alpha r11, alpha r12,
        alpha r13, alpha Tx) for an unknown gamma (any sign, any size).

    Returns
    -------
    (gamma_abs, alpha) : a tuple of two floats, in this order
        gamma_abs = |gamma| >= 0, the scale of eq. (22), and alpha = f_x / f_y, the aspect
        ratio of eq. (24).  (The chapter's v1 is v[0] in Python.)
    """
    ### BEGIN SOLUTION
    gamma_abs = float(np.linalg.norm(v[:3]))
    return gamma_abs, float(np.linalg.norm(v[4:7]) / gamma_abs)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb03_scale_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb03.check_scale(scale_and_aspect_ratio_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb03.check_scale(scale_and_aspect_ratio_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 3. Two rows of $R$ and two components of $T$, up to a sign (§2.4.2)
#
# We know $|\gamma|$ but not the sign of $\gamma$. Write $\gamma = s|\gamma|$ with $s = \pm 1$
# (eq. 25). Dividing $\bar v$ by $|\gamma|$, and entries five to eight also by $\alpha$, leaves
# the two rows and the two translations, each multiplied by the same unknown $s$ (eq. 25a).
# `ck.rows_up_to_sign` does exactly this; from here on the narrative uses calibkit's step
# functions.

# %%
gamma_abs, alpha = ck.scale_and_aspect_ratio(v)
sR1, sR2, sTx, sTy = ck.rows_up_to_sign(v, gamma_abs, alpha)
print("s R1 =", np.round(sR1, 4) + 0.0, "   true R1 =", np.round(R[0], 4) + 0.0)
print("s R2 =", np.round(sR2, 4) + 0.0, "   true R2 =", np.round(R[1], 4) + 0.0)
print(f"s Tx = {sTx:9.3f} mm        true Tx = {T[0]:9.3f} mm")
print(f"s Ty = {sTy:9.3f} mm        true Ty = {T[1]:9.3f} mm")

# %% [markdown]
# Every number has the right size and the wrong sign: here $s = -1$. Nothing in $A v = 0$ can
# tell — $-\bar v$ solves it just as well. We need a fact about cameras that the homogeneous
# system does not contain.

# %% [markdown]
# ## 4. The sign $s$ (§2.4.3)
#
# That fact is eq. (26): $x' = -f_x X / Z$. A point in front of the camera has $Z > 0$ and the
# focal length is positive, so the camera coordinate $X$ and the image coordinate
# $x' = x_{im} - o_x$ always have **opposite signs**: a point right of the image centre
# ($x' > 0$) has $X < 0$. Since the chapter's camera $X$ axis points to the image's left
# (notebook 00, section 6), $X < 0$ means the point lies to the camera's right, the same side
# as its image.
#
# So guess $s = +1$, compute $X = (sR_1) \cdot P_w + sT_x$ for a point, and compare with its
# $x'$. Opposite signs: the guess was right. Same sign: $s = -1$. One point is enough on
# perfect data. It is not enough on real data — more on that in a moment — so every point
# votes, with its $x$ coordinate and also with its $y$ coordinate ($y'$ and $Y$ are opposite
# too).

# %%
x_prime = image[:, 0] - center[0]
X_if_plus = world @ sR1 + sTx                 # X of each point if s were +1
opposite = np.sign(x_prime) != np.sign(X_if_plus)
print(f"points whose X (for s = +1) has the sign opposite to x': {opposite.sum()} of "
      f"{len(world)}")
s, margin = ck.sign_of_scale(world, image, center, sR1, sR2, sTx, sTy)
print(f"the vote of all x and y coordinates: s = {s:+d}, {100 * margin:.0f}% of the votes agree")

# %% [markdown]
# Not a single point agrees with $s = +1$: the vote is unanimous for $s = -1$. The picture
# shows why — each dot is a control point, its image coordinate $x'$ against its camera
# coordinate $X$. The correct sign puts every point in the two quadrants where the signs
# differ.

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
for ax, sign in zip(axes, (+1, -1), strict=True):
    X = sign * X_if_plus
    ax.axhspan(0, 900, xmin=0.5, xmax=1.0, color="#f3d3d3", zorder=0)
    ax.axhspan(-900, 0, xmin=0.0, xmax=0.5, color="#f3d3d3", zorder=0)
    for face in ("x", "y"):
        on = cube.face == face
        ax.scatter(X[on], x_prime[on], color=ck.plotting.FACE_COLORS[face], s=18,
                   label=f"points on the face {face.upper()}_w = 0")
    ax.axhline(0, color="k", lw=0.7)
    ax.axvline(0, color="k", lw=0.7)
    ax.set_xlim(-900, 900)
    ax.set_ylim(-150, 150)
    ax.set_xlabel("camera coordinate X (mm)")
    ax.set_title(f"s = {sign:+d}: {np.sum(np.sign(X) != np.sign(x_prime))} of 32 points agree")
axes[0].set_ylabel("image coordinate x' = x_im - o_x (px)")
axes[1].legend(loc="lower left")
fig.suptitle("the sign vote: shaded quadrants (same sign of X and x') are forbidden by eq. (26)")
plt.show()

# %% [markdown]
# Why not trust one point? A point imaged close to the centre column has $X$ close to 0, and
# half a pixel of localisation error can push its $x'$ to the other side; the same goes for
# $y'$ near the centre row. Its vote is then a coin toss. Look at our own points:

# %%
print(f"smallest |x'| among the 32 points: {np.abs(x_prime).min():.1f} px")
print(f"smallest |y'| among the 32 points: {np.abs(image[:, 1] - center[1]).min():.1f} px")

# %% [markdown]
# No point lies near the centre column, but one lies just half a pixel below the centre row:
# with 0.5 px of noise, its $y$ vote is right only about 83% of the time. Had we asked that
# one point, we would have had a one-in-six chance of a camera turned upside down. With 32
# points there are 64 votes, and noise that flips one or two of them does not change the
# majority. The chapter's "check the projection equation" with one point is fine on paper;
# with measurements, count.

# %% [markdown]
# ## Exercise 2 — the sign (2 points)
#
# Decide $s$ from the rows you are given. Use the $x$ equation of (26), as the chapter does:
# every point votes with the sign of $x'$ against the sign of $X$ computed with the given
# $sR_1$ and $sT_x$. The grader's visible cases include noisy data with one point very close
# to the centre column (the situation just described), and a cube imaged mostly left of the
# image centre.

# %% nbgrader={"grade": false, "grade_id": "nb03_sign_solution", "locked": false, "schema_version": 3, "solution": true}
def sign_of_scale_student(world, image, center, R1, Tx):
    """The sign s of eq. (25) by a vote of all points (§2.4.3).

    Parameters
    ----------
    world : (N, 3) ndarray
        Control points in mm.
    image : (N, 2) ndarray
        Their images in pixels (possibly with noise).
    center : (2,) ndarray
        The image centre (o_x, o_y).
    R1 : (3,) ndarray
        s * R1, the first row of R times the unknown sign s (from eq. 25a).
    Tx : float
        s * T_x.

    Returns
    -------
    s : int
        +1 or -1: the factor that turns the given R1 and Tx into the true ones.  In front of the
        camera X = R1 . P_w + T_x and x' = x_im - o_x have opposite signs (eq. 26).
    """
    ### BEGIN SOLUTION
    X = world @ R1 + Tx
    x = image[:, 0] - center[0]
    votes = -np.sign(x * X)          # +1 where the given sign is right
    return 1 if votes.sum() > 0 else -1
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb03_sign_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb03.check_sign(sign_of_scale_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb03.check_sign(sign_of_scale_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 5. The third row and orthogonality (§2.4.4)
#
# With $s$ known, $R_1$ and $R_2$ are the true rows, and the third row is their vector product,
# $R_3 = R_1 \times R_2$ (eq. 25b). The sign would not even matter here:
# $(sR_1) \times (sR_2) = s^2 R_1 \times R_2$.
#
# On exact data the three rows form a rotation. On measured data they do not quite: $R_1$ and
# $R_2$ came out of eq. (6) without any constraint that they be perpendicular. Let us add the
# chapter's 0.5 px of noise to the image points (§5.2 c.iii) and look.

# %%
rng = np.random.default_rng(3)
noisy = image + rng.normal(0.0, 0.5, image.shape)

v_n, _ = ck.solve_homogeneous(ck.direct_system(world, noisy, center))
g_n, a_n = ck.scale_and_aspect_ratio(v_n)
R1_n, R2_n, Tx_n, Ty_n = ck.rows_up_to_sign(v_n, g_n, a_n)
s_n, _ = ck.sign_of_scale(world, noisy, center, R1_n, R2_n, Tx_n, Ty_n)
R1_n, R2_n, Tx_n, Ty_n = s_n * R1_n, s_n * R2_n, s_n * Tx_n, s_n * Ty_n
R_hat = np.vstack([R1_n, R2_n, ck.third_row(R1_n, R2_n)])
R_fixed = ck.nearest_orthogonal(R_hat)

print(f"noisy data: alpha = {a_n:.4f}, s = {s_n:+d}")
print(f"R_hat:   max |R_hat^T R_hat - I| = {np.abs(R_hat.T @ R_hat - np.eye(3)).max():.4f}, "
      f"angle between R1 and R2 = {np.degrees(np.arccos(R1_n @ R2_n)):.3f} deg")
print(f"U V^T:   max |R^T R - I| < 1e-9: {np.abs(R_fixed.T @ R_fixed - np.eye(3)).max() < 1e-9}, "
      f"det R = {np.linalg.det(R_fixed):.6f}")
print(f"the correction moved R by {np.degrees(np.arccos((np.trace(R_fixed @ R_hat.T) - 1) / 2)):.3f} "
      f"deg (as a rotation angle)")

# %% [markdown]
# The estimated rows are 0.17° away from perpendicular. §2.4.4 (eq. 27, and the first of the
# chapter's two eq. (28)) replaces the singular values of $\hat R$ by ones, $R = U V^T$: the
# nearest rotation, here a change of 0.15°.
# Tiny — but every later step assumes a true rotation, and the next one uses $R_3$ directly.

# %% [markdown]
# ## 6. $T_z$ and $f_x$ by least squares (§2.4.5, eq. 28-29)
#
# Two unknowns remain, and the first line of eq. (1) contains both. Multiply it out:
#
# $$x'\,(R_3 \cdot P_w + T_z) = -f_x\,(R_1 \cdot P_w + T_x)
# \quad\Longrightarrow\quad
# x'\,T_z + (R_1 \cdot P_w + T_x)\,f_x = -x'\,(R_3 \cdot P_w).$$
#
# Everything except $T_z$ and $f_x$ is known, so each point gives one linear equation in two
# unknowns: an $N \times 2$ least-squares problem (eq. 28), solved with the SVD (eq. 29). Then
# $f_y = f_x/\alpha$.

# %%
Tz, fx = ck.solve_tz_fx(world, image, center, R, T[0])   # exact data, true R and T_x
print(f"T_z = {Tz:.3f} mm   (true {T[2]:.3f})")
print(f"f_x = {fx:.3f} px    (true {camera.fx:.3f}),  f_y = f_x / alpha = {fx / alpha:.3f} px "
      f"(true {camera.fy:.3f})")

# %% [markdown]
# Exact. Notice the order of the unknowns: $(T_z, f_x)$, as eq. (29) writes them. The $N \times 2$
# matrix has a condition number of about 150, mostly because its two columns carry different
# units, pixels and millimetres; rescaling a column does not change the least-squares answer,
# only this number. That is the same caution as notebook 02's about $\sigma_1/\sigma_7$.

# %% [markdown]
# **Could $T_z > 0$ decide $s$ instead?** The projection matrix method fixes its sign by
# requiring $T_z > 0$ (§3.2, notebook 05). *Predict first:* if we take the wrong sign here,
# $-R_1, -R_2, -T_x$, and solve eq. (28), what happens to $T_z$, and what to $f_x$? Then run
# the cell (on the noisy data of section 5).

# %%
for sign in (+1, -1):
    R1_s, R2_s, Tx_s = sign * R1_n, sign * R2_n, sign * Tx_n
    R_s = ck.nearest_orthogonal(np.vstack([R1_s, R2_s, ck.third_row(R1_s, R2_s)]))
    Tz_s, fx_s = ck.solve_tz_fx(world, noisy, center, R_s, Tx_s)
    label = "the voted sign" if sign == 1 else "the other sign"
    print(f"{label:<15} T_z = {Tz_s:8.2f} mm, f_x = {fx_s:+8.2f} px")

# %% [markdown]
# <details><summary>Answer</summary>
#
# $T_z$ comes out the same for both signs, and only $f_x$ flips. Negating $R_1$ and $R_2$ leaves
# $R_3 = (sR_1) \times (sR_2)$ unchanged, and in eq. (28) the column that multiplies $f_x$,
# $R_1 \cdot P_w + T_x$, changes sign while the one that multiplies $T_z$ does not: the
# least-squares solution keeps $T_z$ and negates $f_x$. So "$T_z > 0$" cannot tell the two
# signs apart in the direct method; "$f_x > 0$" can, and it is the same test as the vote of
# section 4. (In notebook 05 it is different: there $T_z = q_{43}/s$ flips with $s$.)
# </details>

# %% [markdown]
# ## Exercise 3 — $T_z$ and $f_x$ (2 points)
#
# The cell above called `ck.solve_tz_fx`; build the $N \times 2$ system of eq. (28) yourself
# from the multiplied-out first line of eq. (1), and solve it by least squares (for example
# `np.linalg.lstsq`). One visible case is noisy, with $R$ and $T_x$ from the direct method
# itself: there two points are not enough.

# %% nbgrader={"grade": false, "grade_id": "nb03_tz_fx_solution", "locked": false, "schema_version": 3, "solution": true}
def solve_tz_fx_student(world, image, center, R, Tx):
    """T_z and f_x by least squares over all points (eq. 28-29).

    Parameters
    ----------
    world : (N, 3) ndarray
        Control points in mm.
    image : (N, 2) ndarray
        Their images in pixels.
    center : (2,) ndarray
        The image centre (o_x, o_y).
    R : (3, 3) ndarray
        The rotation (rows R1, R2, R3), already orthogonal.
    Tx : float
        T_x with its correct sign.

    Returns
    -------
    (Tz, fx) : a tuple of two floats, in this order
        The least-squares solution of x' T_z + (R1 . P + T_x) f_x = -x' (R3 . P), one equation
        per point, with x' = x_im - o_x and the chapter's sign convention (f_x > 0).
    """
    ### BEGIN SOLUTION
    x = image[:, 0] - center[0]
    M = np.column_stack([x, world @ R[0] + Tx])
    b = -x * (world @ R[2])
    Tz, fx = np.linalg.lstsq(M, b, rcond=None)[0]
    return float(Tz), float(fx)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb03_tz_fx_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb03.check_tz_fx(solve_tz_fx_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb03.check_tz_fx(solve_tz_fx_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 7. The complete direct method against the ground truth
#
# Steps 4 to 10 of §2.6.1 — build $A$, solve it, $|\gamma|$ and $\alpha$, the rows up to $s$,
# the sign, $R_3$ and orthogonality, $T_z$ and $f_x$ — are `ck.calibrate_direct`. It also
# checks the physics at the end: $f_x > 0$ and every point in front of the camera. We run it on
# the exact image and on the noisy one, and compare with the truth parameter by parameter, as
# the chapter's project asks (§5.2 c.i). The image centre is still given.

# %%
exact_fit = ck.calibrate_direct(world, image, center)
noisy_fit = ck.calibrate_direct(world, noisy, center)
print(ck.comparison_table(camera, {"exact data": exact_fit, "0.5 px noise": noisy_fit},
                          digits=3))

# %% [markdown]
# On exact data every parameter is recovered to the printed precision. With half a pixel of
# noise the focal lengths are off by about 9 px (1%), the angles by about 0.6°, $T_z$ by
# 3 cm of 4 m, while $\alpha$ stays within 0.002 of 0.75.
#
# How good is a reprojection RMS of 0.82 px? Mind the convention. The course's RMS is **per
# point**, $\sqrt{\mathrm{mean}_i \|r_i\|^2}$ over the 2D residuals $r_i$, while the noise
# $\sigma = 0.5$ px is **per coordinate**. Noise of $\sigma$ in $x$ and in $y$ puts a point
# $\sigma\sqrt 2 \approx 0.71$ px from where it belongs, on average in the RMS sense; a
# least-squares fit of the camera's 8 free parameters (the centre is given) to the $2N = 64$
# coordinates would absorb part of it and leave about
# $\sigma\sqrt{2}\sqrt{(64 - 8)/64} \approx 0.66$ px. The direct method does
# not minimise this number, so it ends a little above: the camera explains the image about as
# well as the noise allows. Notebook 06 studies noise properly.

# %% [markdown]
# ## Exercise 4 — the direct method, assembled (4 points)
#
# Now put the pieces together yourself: steps 4 to 10 of §2.6.1, from the data and a known
# image centre to the camera. Use your own functions from Exercises 1-3; from notebooks 01-02,
# `ck.direct_system`, `ck.solve_homogeneous` and `ck.nearest_orthogonal` are allowed, but not
# `ck.calibrate_direct` nor calibkit's other step functions of this notebook. Your vote for
# $s$ may use $x$ alone or $x$ and $y$.
#
# Before you run the grader, predict: the grader's third case measures the cube from a world
# origin 2 m *behind* the camera, so $T_z < 0$. Does your method need to know where the world
# origin is? It should not: the vote of eq. (26) together with $f_x > 0$ decides $s$ wherever the
# origin lies, and $T_z > 0$ could not decide $s$ in any case (section 6). Its visible cases are exact data; noisy data with one
# point 0.3 px from the centre column; and that world origin behind the camera.

# %% nbgrader={"grade": false, "grade_id": "nb03_direct_solution", "locked": false, "schema_version": 3, "solution": true}
def calibrate_direct_student(world, image, center):
    """The direct parameter method of §2.6.1 with a known image centre.

    Parameters
    ----------
    world : (N, 3) ndarray
        At least 7 control points in mm, not coplanar.
    image : (N, 2) ndarray
        Their images in pixels (possibly noisy).
    center : (2,) ndarray
        The image centre (o_x, o_y).

    Returns
    -------
    (fx, fy, R, T) : tuple
        f_x > 0 and f_y in pixels, the rotation R (3, 3) with det R = +1, and the translation
        T (3,) in mm, with P = R P_w + T and the chapter's eq. (1).
    """
    ### BEGIN SOLUTION
    rows = ck.direct_system(world, image, center)
    v = np.linalg.svd(rows)[2][-1]
    scale, aspect = scale_and_aspect_ratio_student(v)
    first, second = v[4:7] / (scale * aspect), v[:3] / scale
    tx, ty = v[7] / (scale * aspect), v[3] / scale
    sign = sign_of_scale_student(world, image, center, first, tx)
    first, second, tx, ty = sign * first, sign * second, sign * tx, sign * ty
    rotation = ck.nearest_orthogonal(np.array([first, second, np.cross(first, second)]))
    tz, fx = solve_tz_fx_student(world, image, center, rotation, tx)
    return fx, fx / aspect, rotation, np.array([tx, ty, tz])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb03_direct_check", "locked": true, "points": 4, "schema_version": 3, "solution": false}
ck.exercises.nb03.check_calibrate_direct(calibrate_direct_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb03.check_calibrate_direct(calibrate_direct_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 8. A wrong image centre (§5.2 c.ii)
#
# Everything so far used the true image centre. §2.6.2 asks: can we just pick one — the middle
# of the frame, say — and let the method sort out the rest? The centre enters right at the start,
# in $x' = x_{im} - o_x$, so a wrong centre changes every equation.
#
# In the chapter's virtual camera the principal point *is* the middle of the frame, (256, 256).
# Real cameras are not built that well: the lens sits a little off the sensor's centre, by a
# few to a few tens of pixels (notebook 08 meets real ones). `ck.chapter_camera(center=...)`
# builds the same camera with its principal point elsewhere. Take one at (268, 249) and
# calibrate it twice: with its true centre, and with the middle of the frame.
#
# **Predict first.** Write down your answers before you run the cells of this section:
#
# 1. A pure shift of $o_x$ by +20 px: which translation component moves most, $T_x$, $T_y$ or
#    $T_z$, and which focal length more, $f_x$ or $f_y$?
# 2. A pure shift of $o_y$: does $T_x$ move at all?
# 3. At (+40, +40) px, will the reprojection RMS be above or below 1 px?

# %%
off_camera = ck.chapter_camera(center=(268.0, 249.0))
off_image = off_camera.project(world)
frame_middle = np.array([256.0, 256.0])
fits = {"true centre": ck.calibrate_direct(world, off_image, off_camera.center),
        "frame middle": ck.calibrate_direct(world, off_image, frame_middle)}
print(ck.comparison_table(off_camera, fits, digits=3))

# %% [markdown]
# The frame's middle is 13.9 px from the true principal point, and the calibration that
# assumed it is visibly off, while its reprojection RMS stays small. How does that grow with
# the size of the error? The *centre sweep* below moves the assumed centre of the chapter's
# camera by up to 40 px along $x$ or along $y$, calibrates each time on the exact image, and
# records every parameter's error. It is a plain loop over calls of `ck.calibrate_direct`;
# `ck.parameter_errors` subtracts the truth (angles in degrees, `R` the angle of the rotation
# between the two).

# %%
shifts = np.linspace(-40, 40, 33)
sweeps = []
for axis in ("x", "y"):
    rows = []
    for shift in shifts:
        assumed = center + ([shift, 0.0] if axis == "x" else [0.0, shift])
        fit = ck.calibrate_direct(world, image, assumed)
        errors = ck.parameter_errors(fit.camera, camera)
        errors["rms"] = fit.rms
        rows.append(errors)
    sweep = {key: np.array([row[key] for row in rows]) for key in rows[0]}
    sweep.update(shift=shifts, axis=axis)
    sweeps.append(sweep)

fig, axes = plt.subplots(2, 2, figsize=(10, 7))
ck.studies.plot_center_shift_sweep(axes, sweeps)
fig.suptitle("direct method on exact data, with the assumed centre moved off the true one")
plt.show()

# %% [markdown]
# Three things stand out.
#
# - **The errors are large.** A centre 20 px off (4% of the frame) moves $T_x$ by about 9 cm,
#   turns $R$ by more than a degree and shifts the focal lengths by 12-16 px.
# - **The reprojection RMS barely notices.** Even at 40 px the fitted camera reproduces the
#   image to about 0.4 px — within what a corner detector delivers. The wrong centre is
#   absorbed by a slightly turned and shifted camera that explains the image almost as well.
#   The data alone cannot warn you.
# - **The aspect ratio hardly moves.** Look at the numbers below: $\alpha$ changes in the fourth
#   decimal. That will matter in notebook 04.

# %%
def cell(value, width, digits):
    """``value`` with ``digits`` decimals; one that rounds to zero is printed as plain 0."""
    text = f"{value:.{digits}f}"
    return f"{text.lstrip('-') if float(text) == 0 else text:>{width}}"


print(f"{'shift (px)':>14} {'fx (px)':>9} {'fy (px)':>9} {'alpha':>8} {'R (deg)':>8} "
      f"{'Tx (mm)':>9} {'Tz (mm)':>9} {'RMS (px)':>9}")
for shift in [(10, 0), (20, 0), (40, 0), (0, 20), (20, 20), (40, 40)]:
    e = ck.studies.center_shift_errors(world, image, camera, shift)
    print(f"{str(shift):>14} {cell(e['fx'], 9, 2)} {cell(e['fy'], 9, 2)} "
          f"{cell(e['aspect_ratio'], 8, 4)} {cell(e['R'], 8, 2)} {cell(e['Tx'], 9, 1)} "
          f"{cell(e['Tz'], 9, 1)} {cell(e['rms'], 9, 3)}")

# %% [markdown]
# <details><summary>Answers to the predictions</summary>
#
# 1. $T_x$, by far: 86.2 mm at +20 px, against -49.9 mm for $T_z$; and $f_y$ more than $f_x$
#    (-16.03 against -11.81 px), since both follow from the same $f_x/\alpha$ with
#    $\alpha = 0.75$.
# 2. No: for (0, 20) the $T_x$ column reads 0.0. A vertical shift moves $T_y$, $T_z$ and the
#    focal lengths instead.
# 3. Below: 0.386 px at (40, 40), the table's last row, while $R$ is 3.07° off and $T_x$
#    172.3 mm. A wrong centre hides in a slightly wrong pose.
# </details>
#
# So the answer to §2.6.2's first question is *no*: the direct method needs the image centre
# from somewhere else, and it needs it accurately. The chapter's source for it is the subject of
# the next notebook.
#
# ### Shift the centre yourself
#
# The bar chart shows every parameter's error for one assumed centre; the widget below lets you
# move it. Check your third prediction at (+40, +40), then try a pure $x$ shift and a pure $y$ shift and see which parameters react to which; push
# to 40 px in both directions and watch the RMS in the title. Here it is once for a shift of
# (+20, -10) px.

# %%
limits = ck.studies.center_shift_limits(world, image, camera, 40)
# one figure for every slider move: its axes are drawn once, then only the bars change
shift_figure = ck.plotting.LiveFigure(1, 3, figsize=(10, 3.4), margins=(0.07, 0.99, 0.1, 0.8))
shift_figure.figure.subplots_adjust(wspace=0.35)


def show_center_shift(dx=20.0, dy=-10.0):
    """Bar chart of the direct method's errors with the centre moved by (dx, dy) px."""
    errors = ck.studies.center_shift_errors(world, image, camera, (dx, dy))
    ck.studies.plot_center_shift_bars(shift_figure.axes, errors, (dx, dy), limits)
    shift_figure.show()


show_center_shift()


# %% tags=["nbval-ignore-output"]
def shift_slider(value, text):
    return widgets.FloatSlider(value=value, min=-40, max=40, step=1, description=text,
                               continuous_update=False)


shift_widget = ck.widgets.interact(show_center_shift, dx=shift_slider(20, "dx (px)"),
                                dy=shift_slider(-10, "dy (px)"))

# %% [markdown]
# ## 9. The direct method in one page (§2.6.1)
#
# **Before you read the table:** without looking back, name the three places where notebooks
# 02 and 03 used the SVD, and the three ideas that make the direct method work (the chapter
# calls them its "important techniques"). Then open the answer and check your list.
#
# | step of §2.6.1 | what it does | where | calibkit |
# |---|---|---|---|
# | 1 | the image centre (and the aspect ratio?) | notebook 04 | `image_center_from_vanishing_points`, `refine_center_and_aspect_ratio` |
# | 2-3 | measure the 3D points, locate their images | 00, 09 | `calibration_cube`, `features` |
# | 4 | build $A$ of $A v = 0$ (eq. 4-6) | 02 | `direct_system` |
# | 5 | solve it by the SVD | 02 | `solve_homogeneous` |
# | 6 | $\alpha$ and $\lvert\gamma\rvert$ (eq. 22-24) | 03, section 2 | `scale_and_aspect_ratio` |
# | 7 | $R_1, R_2, T_x, T_y$ up to the sign $s$ (eq. 25) | 03, section 3 | `rows_up_to_sign` |
# | 8 | the sign $s$ (eq. 26) | 03, section 4 | `sign_of_scale` |
# | 9 | $R_3 = R_1 \times R_2$, then the nearest rotation | 03, section 5 | `third_row`, `nearest_orthogonal` |
# | 10 | $T_z$, $f_x$ by least squares (eq. 28-29), $f_y = f_x/\alpha$ | 03, section 6 | `solve_tz_fx` |
#
# <details><summary>Answer: three techniques, three uses of the SVD</summary>
#
# The techniques: (1) **divide and conquer**, above all by finding the image centre first
# (step 1), which makes everything after it linear; (2) **linear systems with fewer unknowns**:
# eight unknowns in $A v = 0$, then two in eq. (28), instead of all ten at once; (3) **physical
# constraints** to untangle intrinsic from extrinsic parameters: the unit rows of $R$ for
# $\lvert\gamma\rvert$ and $\alpha$, their orthogonality for $R_3$ and step 9, the sign of the
# depth and of $f_x$ for $s$.
#
# The SVD: (1) the **homogeneous system** $A v = 0$ (step 5, §2.2.4: the singular vector of
# the smallest singular value); (2) **orthogonality**, the nearest rotation $U V^T$ (step 9,
# §2.2.5); (3) the **least-squares** problem of eq. (28) (step 10, §2.2.3: the pseudo-inverse).
# Notebook 06 tests the chapter's claim that the smaller systems make the method more robust;
# under noise they do not.
# </details>

# %% [markdown]
# ## Summary
#
# - The solution of $A v = 0$ is the camera times an unknown $\gamma$. The unit rows of $R$
#   give $|\gamma|$ and the aspect ratio: $|\gamma| = \|(\bar v_1, \bar v_2, \bar v_3)\|$,
#   $\alpha = \|(\bar v_5, \bar v_6, \bar v_7)\| / |\gamma|$ (eq. 22-24); for the chapter's
#   camera $\alpha = 0.75$, not $1.33$.
# - That leaves $R_1, R_2, T_x, T_y$ up to one sign $s$ (eq. 25). The sign comes from physics:
#   in front of the camera $X$ and $x'$ have opposite signs (eq. 26). Let all points vote.
# - $R_3 = R_1 \times R_2$, and the SVD makes $R$ an exact rotation (§2.4.4, eq. 27); $T_z$ and
#   $f_x$ follow from an $N \times 2$ least-squares problem (eq. 28-29), $f_y = f_x/\alpha$.
# - The whole method recovers the camera exactly from exact data, and to about 1% from data
#   with half a pixel of noise — **if the image centre is right**. A centre 20 px off spoils the
#   pose and focal lengths, while the reprojection error stays deceptively small.
#
# - Only $f_x/T_z$ is pinned down well by the image; $f_x$ and $T_z$ alone are not.
# - The reprojection RMS is per point, $\sqrt{\mathrm{mean}_i \|r_i\|^2}$; the noise
#   $\sigma$ per coordinate. Pure noise gives an RMS near $\sigma\sqrt 2$.
#
# ### Self-check
#
# 1. $\bar v$ and $-3\bar v$ both solve $A v = 0$. Do they give the same $\alpha$? The same
#    $|\gamma|$?
#    <details><summary>Answer</summary>The same $\alpha$ (a ratio of two norms of the same
#    vector); $|\gamma|$ three times larger. The camera is the same: every later step divides
#    by $|\gamma|$.</details>
# 2. Why can the sign $s$ not come from $A v = 0$, and why not from one point?
#    <details><summary>Answer</summary>$-\bar v$ solves $A v = 0$ as well. One point near the
#    centre column or row votes at random under noise; the majority of all points does not.
#    </details>
# 3. A classmate proposes to decide $s$ the way §3.2 decides the sign of $M$, by $T_z > 0$.
#    Why does that not work in the direct method, and what does?
#    <details><summary>Answer</summary>$R_3 = (sR_1) \times (sR_2)$ does not depend on $s$,
#    so eq. (28) gives the same $T_z$ for both signs and only $f_x$ flips (section 6: the same
#    $T_z$ both ways, $f_x$ of opposite signs). Require $f_x > 0$, which is what the vote of
#    eq. (26) does; it also works wherever the world origin is.</details>
# 4. Your calibration returns $f_x < 0$. Which step is wrong?
#    <details><summary>Answer</summary>The sign $s$ (or OpenCV's $+f$ in eq. 28). $R_3$ is
#    built as $R_1 \times R_2$, so $\det R$ stays $+1$ either way: a wrong $s$ shows in
#    $f_x$.</details>
#
# ### Common mistakes (the grader names each)
#
# - $1/\alpha$ for $\alpha$; translations $v_4, v_8$ counted into the row norms; a missing
#   square root.
# - The sign from one point, from the pixel coordinate $x_{im}$, or with the same-sign rule.
# - $(f_x, T_z)$ for $(T_z, f_x)$; OpenCV's $+f$ in eq. (28); two points instead of least
#   squares.
# - In the whole method: no orthogonalisation, or eq. (28) solved with the estimated,
#   non-orthogonal rows; $f_y = f_x\alpha$; a sign test that cannot fail, such as $T_z > 0$
#   (the same for both signs), in place of the vote.
#
# **What comes next.** Notebook 04 finds the image centre before calibrating, from the
# vanishing points of the cube's edges and the orthocenter theorem (§2.5), and then untangles
# the centre from the aspect ratio (§2.6.2).
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §2.4 (eq. 20-29) and §2.6.1, steps 4-10.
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
# **Further research (leaves the chapter).** Tsai's 1987 method, on which §2.3-2.4 are built, does
# not stop at eq. (28): it adds radial distortion and refines $T_z$, $f$ and $\kappa_1$ by
# non-linear least squares, and it has a variant for a *coplanar* target, which the chapter's
# method cannot use. Read Tsai's section on the coplanar case, write down its linear system
# (how many unknowns, how many points?), and try it on one face of the cube: what does it need
# to know that the non-coplanar version does not?
