# %% [markdown]
# # 05 — The projection matrix method: every parameter from one linear system
#
# The direct parameter method of notebooks 02-04 splits calibration into pieces: first the
# image centre (from vanishing points), then a homogeneous system in eight unknowns, then a
# small least-squares problem. Each piece leans on the one before, and the very first piece
# needs the aspect ratio, which only the later pieces can tell us (§2.6.2).
#
# The chapter's second method (§3) cuts that knot. It writes the whole camera as one 3 x 4
# matrix $M$, estimates its twelve entries from a single homogeneous system, and only then
# reads the ten camera parameters out of it.
#
# **You will learn to**
#
# - write the camera of eq. (1) as a projection matrix (eq. 30-31) and check it on the cube;
# - build the 2N x 12 system of eq. (32)-(33) and solve it by SVD (exercise 1);
# - see why raw millimetres and pixels make that system badly conditioned, and how Hartley's
#   normalisation fixes it (and makes the answer independent of the units);
# - derive and implement the seven steps that turn $M$ into $f_x, f_y, o_x, o_y, R, T$
#   (§3.2, Question 2, exercise 2);
# - pick the sign of $M$ with a rule that cannot fail: the determinant, not $T_z > 0$.
#
# **You need** notebooks 00 (the camera model), 01 (SVD and homogeneous systems) and 02-04
# (the direct method and the image centre). As everywhere in the course, points are rows:
# `world` is `(N, 3)` in mm, `image` is `(N, 2)` in pixels.

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $M$, $m_{ij}$, $m$ | the 3 x 4 projection matrix (eq. 31), its entries, and the entries as a 12-vector (eq. 33) | |
# > | $K$ | in $M = K[R \mid T]$: $\begin{pmatrix} -f_x & 0 & o_x \\ 0 & -f_y & o_y \\ 0 & 0 & 1 \end{pmatrix}$, the chapter's $-f$ | 10 (OpenCV, Zhang): $K$ has $+f_x, +f_y$ (and a skew); $K_{ch} = K D$ |
# > | $(x_i, y_i)$ | **raw** pixel coordinates $(x_{im}, y_{im})$ of point $i$ (eq. 32-33) | 02-03, eq. (4): pixels measured from the assumed centre |
# > | $(u, v, w)$ | homogeneous image coordinates, $x = u/w$, $y = v/w$ | 10: $(u, v)$ are pixels |
# > | $\hat M$, $s$ | the estimated matrix and its unknown scale, $\hat M = sM$ (eq. 35) | 03: $s$ is the sign of §2.4.3; 00: $s_x, s_y$ the pixel size |
# > | $q_1, q_2, q_3$, $q_{4i}$ | the rows of $\hat M$'s left 3 x 3 block and its last column (eq. 34) | |
# > | $R_1^T, R_2^T, R_3^T$ | the rows of $R$ | 10: $r_1, r_2, r_3$ its columns |
# > | $\alpha$ | the aspect ratio $f_x/f_y$ | tables print the rotation angles as "rot. angle a, b, c" |
# >
# > The sign of $s$ is decided in section 6; notebook 00's
# > [Signs in one page](00_camera_model.ipynb#signs-in-one-page) compares it with the other
# > methods' signs.

# %%
# %matplotlib inline
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

import calibkit as ck
from calibkit import experiments as ex

ck.plotting.use_style()

camera = ck.chapter_camera()
cube = ck.calibration_cube()
world = cube.points
image = camera.project(world)
print(camera)
print(f"{len(world)} control points, image x from {image[:, 0].min():.0f} to "
      f"{image[:, 0].max():.0f} px, y from {image[:, 1].min():.0f} to {image[:, 1].max():.0f} px")

# %% [markdown]
# ## 1. The camera as one matrix (eq. 30-31)
#
# Eq. (1) divides by the depth $Z$. Homogeneous coordinates postpone that division: append a 1
# to the world point, multiply by a 3 x 4 matrix, and divide the first two results by the
# third only at the end (eq. 30):
#
# $$\begin{pmatrix} u \\ v \\ w \end{pmatrix} = M \begin{pmatrix} X_w \\ Y_w \\ Z_w \\ 1
# \end{pmatrix}, \qquad x_{im} = \frac{u}{w}, \quad y_{im} = \frac{v}{w}.$$
#
# Multiplying out eq. (1) shows which matrix does it. With the rows of $R$ written
# $R_1^T, R_2^T, R_3^T$,
#
# $$M = \begin{pmatrix} -f_x & 0 & o_x \\ 0 & -f_y & o_y \\ 0 & 0 & 1 \end{pmatrix}
# \begin{pmatrix} R & T \end{pmatrix}
# = \begin{pmatrix} -f_x R_1^T + o_x R_3^T & -f_x T_x + o_x T_z \\
#                   -f_y R_2^T + o_y R_3^T & -f_y T_y + o_y T_z \\
#                   R_3^T & T_z \end{pmatrix},$$
#
# which is eq. (31) entry by entry. Its third row is $(R_3^T, T_z)$, so $w$ is exactly the
# depth $Z$ of the point. `Camera.projection_matrix()` builds it; let us check both claims on
# the 32 cube points.

# %%
M = camera.projection_matrix()
print(np.array2string(M, precision=4, suppress_small=True, max_line_width=100))
uvw = np.column_stack([world, np.ones(len(world))]) @ M.T
pixels = uvw[:, :2] / uvw[:, 2:]
print("u/w, v/w equal eq. (1) to 1e-9 px:", np.allclose(pixels, image, rtol=0, atol=1e-9))
print("w equals the depth Z:             ", np.allclose(uvw[:, 2], camera.depths(world)))

# %% [markdown]
# The entries span more than six orders of magnitude: the first three entries of the third row
# are those of the unit vector $R_3$, below 1 in size, while $m_{34} = T_z$ is about 4000,
# $m_{14}$ about $10^6$ and $m_{24}$ about $2 \cdot 10^6$. Remember that; it comes back in
# section 4.
#
# **Counting unknowns.** $M$ has 12 entries, but $M$ and $cM$ give the same pixels for any
# $c \ne 0$ (the factor cancels in $u/w$), so only 11 numbers are determined by the data. The
# camera has 10: four intrinsic ($f_x, f_y, o_x, o_y$) and six extrinsic (three angles, three
# translations). The eleventh freedom of a general 3 x 4 matrix is a *skew* between the pixel
# axes, which the chapter's model does not have. With exact data the estimated $M$ has no skew;
# with noisy data it has a little, and step 7 of the decomposition (section 5) throws it away.
#
# **Mind which pixels.** In eq. (32)-(33) below, $x_i$ and $y_i$ are the *raw* pixel
# coordinates $x_{im}, y_{im}$: the image centre is unknown here and hides inside $M$. In the
# direct method's eq. (4) (notebook 02) the same letters meant pixels measured from an assumed
# centre, $x_{im} - o_x$.

# %% [markdown]
# ### What $M$ knows: the camera centre and the vanishing points (the link to notebook 04)
#
# **Predict first.** $M$ maps every world point to an image point, except one: which point
# has $M (X_w, Y_w, Z_w, 1)^T = 0$, that is, no image at all? And where does $M$ send the
# *point at infinity* along the world's $X_w$ axis, $(1, 0, 0, 0)^T$, which is $M$'s first
# column?

# %%
null, _ = ck.solve_homogeneous(M)                  # M is 3 x 4 of rank 3: one null vector
centre_from_M = null[:3] / null[3]
print("null vector of M, as a point (mm):", np.round(centre_from_M, 1))
print("the camera's centre (mm):         ", np.round(camera.position, 1))
vps = np.array([ck.vanishing_point(ck.image_segments(camera, cube.segments[k]))
                for k in range(3)])
for k, name in enumerate(("X_w", "Y_w", "Z_w")):
    column = M[:, k]
    print(f"column {k + 1}: ({column[0] / column[2]:8.2f}, {column[1] / column[2]:8.2f}) px; "
          f"vanishing point of the cube's {name} edges (notebook 04): ({vps[k, 0]:8.2f}, "
          f"{vps[k, 1]:8.2f}) px")

# %% [markdown]
# <details><summary>Answer</summary>
#
# The point with no image is the **centre of projection** itself: $M\,(c, 1)^T = K(Rc + T) = 0$
# exactly when $c = -R^T T$, the camera's position. So $M$'s null vector, scaled to a last
# entry of 1, is the camera centre, as the two lines above agree. And $M$'s first three
# columns are the images of the directions $X_w$, $Y_w$, $Z_w$: points at infinity, whose
# images are the **vanishing points** of lines parallel to the world axes. Notebook 04 found
# them from the cube's edges; here they are read straight off $M$. This is how the projection
# matrix method contains the orthocenter construction: the centre $(o_x, o_y)$ that steps 4-5
# compute is the orthocenter of the triangle of $M$'s first three columns (when $\alpha = 1$,
# or after rescaling $y$ by $\alpha$).
# </details>

# %% [markdown]
# ## 2. Two equations per point (eq. 32-33)
#
# Write out $x_i = u_i/w_i$ and clear the denominator:
#
# $$x_i\,(m_{31}X_i + m_{32}Y_i + m_{33}Z_i + m_{34}) = m_{11}X_i + m_{12}Y_i + m_{13}Z_i + m_{14}.$$
#
# Every term is linear in the entries of $M$. Move everything to one side and the point gives
# one row of a homogeneous system in $m = (m_{11}, \dots, m_{14}, m_{21}, \dots, m_{34})$:
#
# $$(X_i, Y_i, Z_i, 1, 0, 0, 0, 0, -x_iX_i, -x_iY_i, -x_iZ_i, -x_i)\; m = 0,$$
#
# and $y_i$ gives a second one, $(0, 0, 0, 0, X_i, Y_i, Z_i, 1, -y_iX_i, -y_iY_i, -y_iZ_i,
# -y_i)\, m = 0$. Stacking them for all points gives $A m = 0$ with $A$ of size 2N x 12
# (eq. 33). Eleven unknowns up to scale, two equations per point: six points are the minimum.
#
# A warning about the printed eq. (33): its second row repeats $-y_1Y_1$ in the eleventh column.
# The coefficient of $m_{33}$ is $-y_1Z_1$; the derivation above shows why.
#
# ### Exercise 1 (3 points): build the system
#
# Write `projection_system_student(world, image)`. Keep the two equations of each point
# together: row `2*i` is point `i`'s x equation and row `2*i + 1` its y equation. (Putting all
# x equations first and all y equations after them gives a system with the same solution, but
# not the one the docstring asks for, and the check will tell you so.)

# %% nbgrader={"grade": false, "grade_id": "nb05_system_solution", "locked": false, "schema_version": 3, "solution": true}
def projection_system_student(world, image):
    """The matrix A of A m = 0 (eq. 33) for the projection matrix method.

    Parameters
    ----------
    world : (N, 3) array
        Control points (X, Y, Z) in mm.
    image : (N, 2) array
        Their image points (x, y) in pixels.

    Returns
    -------
    (2N, 12) array
        Row 2i:   (X, Y, Z, 1, 0, 0, 0, 0, -xX, -xY, -xZ, -x) for point i,
        row 2i+1: (0, 0, 0, 0, X, Y, Z, 1, -yX, -yY, -yZ, -y),
        so that A @ m = 0 for m = M.ravel() = (m11, ..., m14, m21, ..., m34).
    """
    ### BEGIN SOLUTION
    world = np.asarray(world, dtype=float)
    image = np.asarray(image, dtype=float)
    n = len(world)
    P = np.column_stack([world, np.ones(n)])          # homogeneous world points
    A = np.zeros((n, 2, 12))
    A[:, 0, 0:4] = P
    A[:, 0, 8:12] = -image[:, [0]] * P
    A[:, 1, 4:8] = P
    A[:, 1, 8:12] = -image[:, [1]] * P
    return A.reshape(2 * n, 12)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb05_system_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb05.check_projection_system(projection_system_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb05.check_projection_system(projection_system_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# From here on we use the library's `ck.projection_system`, which builds the same matrix. The
# true $M$ must solve the system, and the system must have rank 11: one direction in the
# 12-dimensional space of unknowns, the scale, is left free.

# %%
A = ck.projection_system(world, image)
m_true = M.ravel()
residual = np.linalg.norm(A @ m_true) / (np.linalg.norm(A) * np.linalg.norm(m_true))
print("A has shape", A.shape)
print("the true m solves A m = 0 (relative residual < 1e-12):", residual < 1e-12)
print("numerical rank of A:", ck.numerical_rank(A))

# %% [markdown]
# ## 3. Solving by SVD (§2.2.4)
#
# As for the direct method's eq. (6), the solution is the right singular vector of the
# smallest singular value: the last row of $V^T$ in $A = UDV^T$. It has unit length and an
# arbitrary sign, so what we get is $\hat M = sM$ for some unknown scale $s$ — the same
# projection, as the counting above predicted.

# %%
m_hat, singular_values = ck.solve_homogeneous(A)
M_hat = m_hat.reshape(3, 4)
ratio = M_hat / M
print("every entry of M_hat / M is the same number s:", np.allclose(ratio, ratio[0, 0]))
print(f"|s| = {abs(ratio[0, 0]):.4e}   (1 / ||m_true|| = {1 / np.linalg.norm(m_true):.4e})")

# %%
fig, ax = plt.subplots(figsize=(7, 4))
ck.plotting.plot_singular_values(ax, singular_values, label="raw system (mm, px)")
ax.set_title("Singular values of eq. (33) for the 16 + 16 cube points")
ax.legend()
plt.show()

# %% [markdown]
# Eleven singular values run from about $1.4 \cdot 10^6$ down to about 1, and the twelfth sits
# at the level of rounding errors (drawn at the floor of the plot): the rank is 11 and the null
# vector is well defined. But look at the spread of the eleven. Their condition number
# $\sigma_1/\sigma_{11}$ (eq. 8, over the non-zero singular values) is about $10^6$: in double
# precision the answer keeps roughly ten of its sixteen digits. That is the next section's
# subject.

# %% [markdown]
# ## 4. Hartley's normalisation and the condition number
#
# Why is the system so badly scaled? Its columns hold numbers of very different sizes: $X$,
# $Y$, $Z$ of up to 1000 mm, a column of ones, and products $xX$ of up to $4 \cdot 10^5$.
# The singular values inherit that spread.
#
# Hartley's remedy: before building $A$, move and scale both point sets so that each is
# centred at the origin with an RMS distance of $\sqrt 3$ (world) or $\sqrt 2$ (image) from it.
# Both changes are similarities, $\tilde P = H_w P$ and $\tilde p = H_i p$ in homogeneous
# coordinates. Estimate $\tilde M$ from the normalised points, then undo the change:
# $M = H_i^{-1} \tilde M H_w$. `ck.projection_condition_numbers` measures both systems.

# %%
cond = ck.projection_condition_numbers(world, image)
print(f"condition number, raw system:        {cond['raw']:.3g}")
print(f"condition number, normalised system: {cond['normalized']:.3g}")
print(f"digits lost to the conditioning: about {np.log10(cond['raw']):.1f} raw, "
      f"{np.log10(cond['normalized']):.1f} normalised")

# %% [markdown]
# From about $1.4 \cdot 10^6$ down to about 8. In double precision both still leave plenty of
# digits for data that are only good to half a pixel, so is the normalisation cosmetic? No,
# for a second reason: with noisy data the raw system's answer **depends on the units** in
# which we wrote the cube. The SVD minimises $\|A m\|$, and rescaling the world columns changes
# which small residuals count most. The normalised system is the same whatever the unit, so
# its answer is too. One noisy data set (0.1 mm, 0.5 px), written in three units:

# %%
rng = np.random.default_rng(2024)
world_noisy, image_noisy = ex.add_noise(world, image, 0.1, 0.5, rng)
print(f"{'units':<6}{'system':<12}{'fx (px)':>10}{'ox (px)':>10}{'Tz (mm)':>10}")
for unit, mm in (("mm", 1.0), ("m", 1e3), ("km", 1e6)):
    for normalize in (False, True):
        cam = ck.calibrate_projection(world_noisy / mm, image_noisy, normalize=normalize).camera
        label = "normalised" if normalize else "raw"
        print(f"{unit:<6}{label:<12}{cam.fx:>10.2f}{cam.ox:>10.2f}{cam.T[2] * mm:>10.1f}")

# %% [markdown]
# The raw estimate of $f_x$ moves by more than four pixels between millimetres and kilometres;
# the normalised one does not move at all. A result that depends on the choice of unit is a
# result we cannot trust, so the library normalises by default (`normalize=True`).
#
# How does the condition number change with the unit? Writing the cube in another unit
# multiplies every world coordinate by the same factor; the image columns stay as they are.
# The figure sweeps the unit from a micrometre to a kilometre.
#
# **Predict, then run.** Before you look: as the world unit goes from micrometres to
# kilometres, what does the raw condition number do: stay put, fall, rise, or fall and then
# rise? Where would you expect it smallest? And the normalised one? Write your guess down,
# then run the cell and move the slider below.
#
# <details><summary>What happens</summary>
#
# The raw condition number falls and then rises again: it is smallest (about $10^4$) when the
# world coordinates are of order one, a unit of a couple of decimetres, and grows in
# proportion to the unit (or its inverse) on either side. The normalised one does not move,
# because normalisation removes the unit before the system is built.
# </details>

# %%
units_mm = np.logspace(-3, 6, 73)                   # size of the world unit in mm: um ... km
curve = ex.condition_vs_units(world, image, 1.0 / units_mm)
fig, ax = plt.subplots(figsize=(7.5, 4.5))
ex.plot_condition_vs_units(ax, curve, current=1.0)
plt.show()

# %% [markdown]
# The raw curve has a shallow minimum of about $10^4$ for a unit of a couple of decimetres,
# where the world coordinates are of order one — but even there the image columns (hundreds of
# pixels) and the $xX$ products are far from the column of ones: no choice of world unit makes
# all the columns alike. Away from the minimum the raw condition number grows in proportion to
# the unit (or its inverse), to $10^7$ in kilometres. The normalised curve is flat at 8.4:
# normalisation removes any scale before the system is built.
#
# **Try it.** Slide the unit from micrometres to kilometres and watch the two numbers.

# %% tags=["nbval-ignore-output"]
unit_names = list(ex.UNITS_OF_LENGTH)


# axes drawn once, then only the curves and the current unit at each move
condition_figure = ck.plotting.LiveFigure(figsize=(7.5, 4.5), margins=(0.12, 0.97, 0.12, 0.9))


def show_condition(unit="mm"):
    mm = ex.UNITS_OF_LENGTH[unit]
    now = ex.condition_vs_units(world, image, [1.0 / mm])
    ex.plot_condition_vs_units(condition_figure.axes, curve, current=1.0 / mm,
                               title=f"World in {unit}: raw {now['raw'][0]:.3g}, "
                                     f"normalised {now['normalized'][0]:.3g}")
    condition_figure.show()


unit_slider = widgets.SelectionSlider(options=unit_names, value="mm", description="world unit",
                                      continuous_update=False)
condition_widget = ck.widgets.interact(show_condition, unit=unit_slider)

# %% [markdown]
# ## 5. From M to the camera (§3.2)
#
# We now hold $\hat M = sM$ with an unknown $s$ (eq. 34-35). Name its rows
#
# $$\hat M = \begin{pmatrix} q_1 & q_{41} \\ q_2 & q_{42} \\ q_3 & q_{43} \end{pmatrix},$$
#
# with $q_1, q_2, q_3$ three-component row vectors, and compare them with eq. (31):
#
# $$q_3 = s R_3^T,\quad q_{43} = s T_z,\qquad q_1 = s(-f_x R_1^T + o_x R_3^T),\quad
# q_{41} = s(-f_x T_x + o_x T_z),$$
#
# and the same for $q_2, q_{42}$ with $f_y, o_y, R_2, T_y$. Everything else follows from one
# fact about rotations: the rows $R_1, R_2, R_3$ are unit vectors, orthogonal to each other
# (eq. 21). The chapter's algorithm has seven steps:
#
# 1. $|s|$ from the length of $q_3$;
# 2. the sign of $s$, and $T_z$;
# 3. $R_3$;
# 4. $o_x, o_y$ from the dot products $q_1 \cdot q_3$ and $q_2 \cdot q_3$;
# 5. $f_x, f_y$ from $q_1 \cdot q_1$ and $q_2 \cdot q_2$;
# 6. $R_1, R_2, T_x, T_y$;
# 7. make $R$ exactly orthogonal by SVD (eq. 16-17).
#
# Steps 1 and 3 are immediate: $\|q_3\| = |s|\,\|R_3\| = |s|$, and once $s$ is known,
# $R_3 = q_3/s$ and $T_z = q_{43}/s$. Step 2 needs a physical argument. The chapter takes
# $m_{34} = T_z > 0$: the world origin is in front of the camera, so $s$ has the sign of
# $q_{43}$. Section 6 shows when that breaks and what to use instead. The rest is Question 2.
#
# ### Question 2 (written, 3 points)
#
# Derive the formulas of steps 4, 5 and 6: express $o_x, o_y$, then $f_x, f_y$, then $R_1, R_2,
# T_x, T_y$ through $q_1, q_2, q_3, q_{41}, q_{42}$, $s$ and what the earlier steps found. Say
# which property of $R$ each step uses, and why step 7 is needed at all.

# %% [markdown] nbgrader={"grade": true, "grade_id": "nb05_q2_derivation", "locked": false, "points": 3, "schema_version": 3, "solution": true}
# **Model answer.** Divide by $s$ first: $q_1/s = -f_x R_1^T + o_x R_3^T$, $q_2/s = -f_y R_2^T
# + o_y R_3^T$, $q_3/s = R_3^T$.
#
# *Step 4 (centre).* Dot $q_1$ with $q_3$. Since $R_1 \cdot R_3 = 0$ and $R_3 \cdot R_3 = 1$,
# $q_1 \cdot q_3 / s^2 = -f_x\, R_1\cdot R_3 + o_x\, R_3 \cdot R_3 = o_x$. So
# $o_x = q_1 \cdot q_3 / s^2$ and, in the same way, $o_y = q_2 \cdot q_3 / s^2$ (uses:
# orthogonal rows, unit $R_3$). The sign of $s$ does not matter here.
#
# *Step 5 (focal lengths).* Dot $q_1$ with itself: $q_1 \cdot q_1/s^2 = f_x^2\, R_1\cdot R_1
# - 2 f_x o_x\, R_1 \cdot R_3 + o_x^2\, R_3\cdot R_3 = f_x^2 + o_x^2$. With $f_x > 0$,
# $f_x = \sqrt{q_1 \cdot q_1/s^2 - o_x^2}$, and $f_y = \sqrt{q_2 \cdot q_2/s^2 - o_y^2}$
# (uses: unit rows, orthogonal rows).
#
# *Step 6 (the other rows and the translation).* Solve the row equations for what is left:
# $R_1^T = (o_x R_3^T - q_1/s)/f_x$, $R_2^T = (o_y R_3^T - q_2/s)/f_y$, and from the fourth
# column, $T_x = (o_x T_z - q_{41}/s)/f_x$, $T_y = (o_y T_z - q_{42}/s)/f_y$. Here the sign of
# $s$ matters: the wrong sign flips $R$ and $T$.
#
# *Step 7.* Steps 4-6 used only some of the constraints of a rotation. With exact data the
# result is a rotation anyway; with noisy data $\hat M$ is a general 3 x 4 matrix (11
# parameters, including a skew), so the computed $R_1, R_2$ are not exactly unit and
# orthogonal to each other and to $R_3$. Replacing $R$ by the nearest orthogonal matrix
# $UV^T$ (from $R = UDV^T$, eq. 16-17) restores a proper rotation.

# %% [markdown]
# ### Exercise 2 (4 points): the decomposition
#
# Implement the seven steps. Your function receives *any* non-zero multiple of a projection
# matrix — possibly negative, possibly tiny — and returns the parameters of the chapter's
# camera as a tuple. Most of the matrices you will get were estimated from noisy image
# points, as real ones are, and one pose has its world origin behind the camera. If the
# chapter's step 2 ($m_{34} = T_z > 0$) lets you down there, the feedback says why and
# section 6 shows the way out. For step 7 you may use `ck.nearest_orthogonal`.

# %% nbgrader={"grade": false, "grade_id": "nb05_decomposition_solution", "locked": false, "schema_version": 3, "solution": true}
def decompose_student(M):
    """Camera parameters from an estimate M_hat = s M of the projection matrix (§3.2).

    Parameters
    ----------
    M : (3, 4) array
        Any non-zero multiple (positive or negative) of eq. (31)'s projection matrix.

    Returns
    -------
    tuple (fx, fy, ox, oy, R, T)
        fx, fy > 0 effective focal lengths (px); ox, oy the image centre (px);
        R a (3, 3) proper rotation (det R = +1); T a (3,) translation (mm), with the chapter's
        model x_im - o_x = -f_x X/Z, (X, Y, Z) = R P_w + T.
    """
    ### BEGIN SOLUTION
    M = np.asarray(M, dtype=float)
    # steps 1-2: |s| = ||q3||; the sign of s from det(M[:, :3]) = s^3 fx fy (always valid)
    s = np.sign(np.linalg.det(M[:, :3])) * np.linalg.norm(M[2, :3])
    q1, q2, q3 = M[0, :3] / s, M[1, :3] / s, M[2, :3] / s
    q41, q42, q43 = M[0, 3] / s, M[1, 3] / s, M[2, 3] / s
    R3, Tz = q3, q43                                   # step 3
    ox, oy = q1 @ R3, q2 @ R3                          # step 4
    fx = np.sqrt(q1 @ q1 - ox**2)                      # step 5
    fy = np.sqrt(q2 @ q2 - oy**2)
    R1 = (ox * R3 - q1) / fx                           # step 6
    R2 = (oy * R3 - q2) / fy
    Tx = (ox * Tz - q41) / fx
    Ty = (oy * Tz - q42) / fy
    R = ck.nearest_orthogonal(np.vstack([R1, R2, R3]))  # step 7
    return fx, fy, ox, oy, R, np.array([Tx, Ty, Tz])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb05_decomposition_check", "locked": true, "points": 4, "schema_version": 3, "solution": false}
ck.exercises.nb05.check_decomposition(decompose_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb05.check_decomposition(decompose_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# The library's `ck.decompose_projection_matrix` does the same. Applied to the $\hat M$ of
# section 3 (whose sign was whatever the SVD returned), it gives back the chapter's camera:

# %%
recovered = ck.decompose_projection_matrix(M_hat)
print(ck.comparison_table(camera, {"from M_hat": recovered}, digits=4))

# %% [markdown]
# And step 7 is not decoration. From the noisy data of section 4, the rows that step 6
# produces are visibly not orthonormal:

# %%
M_noisy = ck.estimate_projection_matrix(world_noisy, image_noisy)    # scaled: ||q3|| = 1
q1, q2, q3 = M_noisy[:, :3]
ox_n, oy_n = q1 @ q3, q2 @ q3
R_step6 = np.vstack([(ox_n * q3 - q1) / np.sqrt(q1 @ q1 - ox_n**2),
                     (oy_n * q3 - q2) / np.sqrt(q2 @ q2 - oy_n**2), q3])
deviation = np.abs(R_step6 @ R_step6.T - np.eye(3)).max()
print(f"max |R R^T - I| after step 6: {deviation:.1e}")
print(f"angle between R1 and R2: {np.degrees(np.arccos(R_step6[0] @ R_step6[1])):.3f} deg")

# %% [markdown]
# ## 6. The sign of M: $T_z > 0$ or the determinant?
#
# The chapter fixes the sign of $s$ by requiring $m_{34} = T_z > 0$. $T_z$ is the depth of the
# **world origin** in the camera frame, so the rule says: the world origin lies in front of
# the camera. For the cube, whose origin is a corner of the target, that is true. But the
# world frame is ours to choose, and often it is not on the target: a survey marker on the
# wall behind the tripod, the base of a robot arm the camera is mounted on, the corner of a
# room. Let us measure the cube's points from an origin 2 m *behind* the camera (and a little
# to the side and up). Nothing physical changes — the same camera, the same pixels — only the
# coordinates.

# %%
d = camera.position - 2000.0 * camera.R[2] + 400.0 * camera.R[0] + 300.0 * camera.R[1]
world_b = world - d                                 # the same points, measured from d
camera_b = camera.replace(T=camera.T + camera.R @ d)
print("same pixels:", np.allclose(camera_b.project(world_b), image, atol=1e-9))
print(f"T = ({camera_b.T[0]:.1f}, {camera_b.T[1]:.1f}, {camera_b.T[2]:.1f}) mm: T_z < 0, "
      f"the new world origin is behind the camera")

fig = plt.figure(figsize=(7.5, 6))
ax = fig.add_subplot(projection="3d")
ck.plotting.draw_cube_3d(ax, cube, camera=camera, show_axes=False, elev=60, azim=-120,
                         frustum_depth=1500)
for axis in (ax.xaxis, ax.yaxis, ax.zaxis):         # labels clear of the tick numbers
    axis.set_major_locator(plt.MaxNLocator(4))
    axis.labelpad = 14
ax.scatter(*d, color="k", s=60, marker="X", depthshade=False)
ax.text(*d, "  new world origin", fontsize=10)
ax.plot(*np.vstack([d, camera.position]).T, "k--", lw=1)
shown = np.vstack([cube.corners, d, camera.position])
middle, half = (shown.max(0) + shown.min(0)) / 2, (shown.max(0) - shown.min(0)).max() / 2
ax.set_xlim(middle[0] - half, middle[0] + half)
ax.set_ylim(middle[1] - half, middle[1] + half)
ax.set_zlim(middle[2] - half, middle[2] + half)
ax.set_title("A world origin 2 m behind the camera: $T_z < 0$")
plt.show()

# %% [markdown]
# Estimate $M$ from these coordinates and decompose it the chapter's way, with the sign of
# $s$ taken from $q_{43}$. What that rule returns follows from the determinant rule's answer
# (the cell says why), without step 7 or any checks:

# %%
def decompose_by_tz_rule(M):
    """What §3.2 returns with the chapter's sign rule m34 = T_z > 0 (no checks, no step 7).

    Here q43 < 0, so the rule divides M by -s instead of s: every q_i changes sign. Steps 4-5
    square or multiply pairs of them (o_x = q1.q3, f_x^2 = q1.q1 - o_x^2): unchanged. Steps 3
    and 6 are linear in them: every row of R, and T, change sign. So the rule's answer is the
    determinant rule's (below) with R and T negated.
    """
    right = ck.decompose_projection_matrix(M)
    flip = -1.0 if M[2, 3] * np.linalg.det(M[:, :3]) < 0 else 1.0
    return right.fx, right.fy, right.ox, right.oy, flip * right.R, flip * right.T


M_b = ck.estimate_projection_matrix(world_b, image)
fx, fy, ox, oy, R_tz, T_tz = decompose_by_tz_rule(M_b)
depths = world_b @ R_tz[2] + T_tz[2]
print(f"f_x = {fx:.2f}, f_y = {fy:.2f}, centre ({ox:.2f}, {oy:.2f})   <- all fine")
print(f"det R = {np.linalg.det(R_tz):+.3f}                               <- a reflection")
print(f"depths of the control points: {depths.min():.0f} to {depths.max():.0f} mm  "
      f"<- all behind the camera")
P = world_b @ R_tz.T + T_tz
reproj = np.column_stack([ox - fx * P[:, 0] / P[:, 2], oy - fy * P[:, 1] / P[:, 2]])
print("and yet it reproduces every pixel (to 1e-6 px):", np.allclose(reproj, image, atol=1e-6))

# Make it a rotation by flipping the third row back (and T_z with it): the points are in front
# again, but now eq. (1) needs negative focal lengths to give the same pixels.
flip = np.array([1.0, 1.0, -1.0])
P_fix = world_b @ (flip[:, None] * R_tz).T + flip * T_tz
fx_needed = np.median(-(image[:, 0] - ox) * P_fix[:, 2] / P_fix[:, 0])
fy_needed = np.median(-(image[:, 1] - oy) * P_fix[:, 2] / P_fix[:, 1])
print(f"with det R = {np.linalg.det(flip[:, None] * R_tz):+.3f}: the pixels need "
      f"f_x = {fx_needed:.2f} and f_y = {fy_needed:.2f}   <- negative")

# %% [markdown]
# That is the trap: $-M$ projects exactly like $M$, so the pixels cannot tell the two apart,
# and the wrong camera has zero reprojection error. It is a mirror image of the right one:
# $R$ flipped to $-R$ (determinant $-1$, not a rotation at all), $T$ flipped to $-T$, every
# point at negative depth. Force $R$ to be a rotation by flipping its third row back and the
# error moves elsewhere: negative focal lengths. No physical camera fits.
#
# The robust rule looks at the determinant of the left 3 x 3 block. From eq. (31),
#
# $$\det \hat M_{:, :3} = s^3 \det\begin{pmatrix} -f_x & 0 & o_x \\ 0 & -f_y & o_y \\ 0 & 0 & 1
# \end{pmatrix} \det R = s^3 f_x f_y,$$
#
# and $f_x f_y > 0$ for every camera, whatever its pose. So the sign of $s$ is the sign of the
# determinant — the rule calibkit uses (see `calibkit/chapter/projection.py`):

# %%
print(f"q43 = {M_b[2, 3]:+.1f}   (the T_z rule would flip M)")
print(f"det M[:, :3] = {np.linalg.det(M_b[:, :3]):+.3e}   (positive: keep M as it is)")
right = ck.calibrate_projection(world_b, image)
print(ck.comparison_table(camera_b, {"det rule": right}, digits=3))

# %% [markdown]
# The two rules agree whenever the world origin is in front of the camera, which is why the
# chapter's rule works for its cube. The determinant rule never needs that assumption.

# %% [markdown]
# It needs another one: a **right-handed** world frame (notebook 00, section 6). Negate one
# coordinate, as some public data sets store their points, and the scene becomes its own mirror
# image. The pixels have not changed, so some $M$ still reproduces them exactly, but the left
# block of that $M$ is now $K R'$ with $R'$ a reflection: the $M$ that puts the points in front
# has $\det M_{:, :3} < 0$, and the sign with a positive determinant puts every one of them
# behind the camera. No camera fits, and calibkit says which mistake that usually is:

# %%
world_mirror = world * [1.0, 1.0, -1.0]            # Z_w negated: a left-handed world frame
M_mirror = ck.estimate_projection_matrix(world_mirror, image)      # det M[:, :3] > 0 ...
depths_mirror = np.column_stack([world_mirror, np.ones(len(world))]) @ M_mirror[2]
print(f"det M[:, :3] > 0: {np.linalg.det(M_mirror[:, :3]) > 0}, points in front: "
      f"{int(np.sum(depths_mirror > 0))} of {len(world)}")
try:
    ck.calibrate_projection(world_mirror, image)
except ck.MirrorImageError as error:
    print("MirrorImageError:", error)

# %% [markdown]
# Two rules together: the world origin may lie anywhere, and the world frame must be
# right-handed. Flipped or swapped image axes (`image[:, ::-1]`, or $y \to$ height $- y$) are
# the same mirror seen from the image side, and raise the same error.

# %% [markdown]
# ### Exercise 3 (3 points): debug this
#
# A classmate wrote the seven steps, and their function returns cameras that reproduce the
# pixels but cannot be right: sometimes $f_x < 0$, sometimes $\det R = -1$, sometimes
# something subtler. Each wrong step of §3.2 leaves its own fingerprint on what comes out.
# Write `which_step_student(fx, fy, R, T, world)` that looks at one returned calibration
# (and the control points it came from) and returns the number of the culprit step, an `int`:
#
# - `2`: the sign of $s$ (step 2) is wrong. It shows in one of two forms: as it comes out of
#   steps 3-6, or after someone "fixed" the reflection by flipping $R$'s third row (and $T_z$)
#   back, which leaves $f_x < 0$ and $f_y < 0$. Both forms are step 2;
# - `6`: step 6 got the sign of one of the rows $R_1$, $R_2$ wrong (and of $T_x$ or $T_y$ with
#   it), the sign of $s$ being right;
# - `7`: step 7 was skipped: the rows of $R$ are not orthonormal beyond rounding;
# - `0`: nothing is wrong, the calibration is a valid camera.
#
# Every calibration has at most one fault. The depth of a control point $P_w$ is the third
# coordinate of $R P_w + T$; the world origin may lie anywhere, also behind the camera. Work out
# from Question 2 and section 6 what each fault does to $f_x$, $f_y$, $\det R$ and the depths
# before you write any code, and remember that the data are noisy and the numbers rounded
# (rounding leaves $R R^T - I$ at about $10^{-15}$; step 6's rows from noisy data miss by
# $10^{-3}$ or more).

# %% nbgrader={"grade": false, "grade_id": "nb05_which_step_solution", "locked": false, "schema_version": 3, "solution": true}
def which_step_student(fx, fy, R, T, world):
    """The step of §3.2 that went wrong in this calibration: 2, 6 or 7, or 0 for none.

    Parameters
    ----------
    fx, fy : float
        The returned focal lengths (px).
    R : (3, 3) array
        The returned rotation.
    T : (3,) array
        The returned translation (mm).
    world : (N, 3) array
        The control points the calibration was computed from (mm).

    Returns
    -------
    int
        0, 2, 6 or 7.
    """
    ### BEGIN SOLUTION
    R, T, world = np.asarray(R, float), np.asarray(T, float), np.asarray(world, float)
    if np.abs(R @ R.T - np.eye(3)).max() > 1e-6:          # rows not orthonormal
        return 7
    in_front = world @ R[2] + T[2] > 0                     # depth of every control point
    if not in_front.any() or fx < 0 or fy < 0:             # -R, -T, or its patched form
        return 2
    if np.linalg.det(R) < 0:                               # a mirrored row, depths fine
        return 6
    return 0
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb05_which_step_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb05.check_which_step(which_step_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb05.check_which_step(which_step_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 7. The whole method
#
# `ck.calibrate_projection(world, image)` runs sections 2-6: normalise, build eq. (33), solve
# by SVD, undo the normalisation, fix the sign by the determinant, decompose, and check that
# every point is in front of the camera. On the noisy data of section 4:

# %%
result = ck.calibrate_projection(world_noisy, image_noisy)
print(ck.comparison_table(camera, {"projection": result}, digits=3))

# %% [markdown]
# The camera is read out of $M$ by steps 1-7, which assume eq. (31): a camera without skew. An
# estimated $M$ is a general 3 x 4 matrix, and its left block factors (RQ decomposition) as
# an upper triangular $K$ times a rotation, with a skew $K_{12}$ that the chapter's model
# drops. `result.info` keeps what is dropped: the reprojection RMS of $M$ itself and its skew
# in pixels. For these noisy data both are small:

# %%
print(f"RMS of the camera {result.rms:.3f} px, of M itself {result.info['M_rms']:.3f} px, "
      f"skew of M {result.info['skew']:.2f} px")

# %% [markdown]
# A camera whose pixel grid really is sheared (a skew of 20 px, i.e. $x_{im}$ gains
# $20\,Y/Z$) gives an $M$ that fits exactly and a zero-skew camera that does not.
# `calibrate_projection` then warns with a `ck.SkewWarning`, which names both numbers;
# `ck.refine` (notebook 07) finds the best zero-skew camera for such data. (We catch the warning
# here to print it.)

# %%
import warnings

K_skew = np.array([[-camera.fx, 20.0, camera.ox], [0.0, -camera.fy, camera.oy], [0, 0, 1]])
h = np.column_stack([world, np.ones(len(world))]) @ (K_skew @ np.column_stack([camera.R,
                                                                              camera.T])).T
image_skew = h[:, :2] / h[:, 2:]
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    skewed = ck.calibrate_projection(world, image_skew)
for w in caught:
    print(f"{w.category.__name__}: {w.message}")
print(f"skew read from M: {skewed.info['skew']:.2f} px; after ck.refine: "
      f"{ck.refine(skewed, world, image_skew).rms:.2f} px RMS")

# %% [markdown]
# Half a pixel of image noise together with 0.1 mm of 3D noise moves the image centre by
# some 30 pixels and the translation by more than 100 mm in this draw (notebook 06 shows that
# the image noise is by far the larger cause), while the reprojection error stays below a
# pixel: the data
# are explained well by a camera that is noticeably wrong. Is this draw typical? Which
# parameters suffer most, and is the direct method better or worse? A single noisy data set
# cannot say; notebook 06 answers with thousands of them.
#
# ## Summary
#
# - The camera of eq. (1) is the 3 x 4 matrix $M = K[R\,|\,T]$ of eq. (31); each point gives
#   two linear equations in its 12 entries (eq. 32-33), and SVD gives $M$ up to scale from six
#   or more points.
# - Raw millimetres and pixels make that system badly conditioned (about $10^6$ for the cube)
#   and make the noisy answer depend on the units. Hartley's normalisation brings the condition
#   number to about 8 and removes the dependence.
# - Seven steps turn $\hat M = sM$ into the ten parameters, using only that the rows of $R$
#   are orthonormal (Question 2); step 7 restores an exact rotation from noisy data.
# - Choose the sign of $s$ by $\det \hat M_{:, :3} = s^3 f_x f_y$. The chapter's
#   $T_z > 0$ holds only when the world origin is in front of the camera; otherwise it gives a
#   mirrored camera that still reproduces every pixel.  The determinant rule needs a right-handed world
#   frame; a left-handed one (or flipped image axes) raises `ck.MirrorImageError`.
# - The chapter's $M$ has no skew; `result.info` reports the skew of the estimated $M$ and
#   its own RMS, and `ck.SkewWarning` says when dropping the skew costs accuracy.
#
# ### Self-check
#
# 1. Why does a 3 x 4 projection matrix have 11 degrees of freedom and not 12, and which of the 11
#    does the chapter's camera model not have?
#    <details><summary>Answer</summary>$M$ and $cM$ give the same pixels, so the overall scale is not
#    determined: 12 - 1 = 11. The camera has 10 parameters; the eleventh freedom is a skew between
#    the pixel axes.</details>
# 2. You scale the world coordinates from millimetres to metres. What happens to the raw and to
#    the normalised condition number, and to the estimated camera?
#    <details><summary>Answer</summary>The raw condition number changes (here it falls, towards its
#    minimum near a unit of a few decimetres) and the raw estimate from noisy data changes with it;
#    the normalised condition number and the normalised estimate do not change at all.</details>
# 3. A decomposition returns $\det R = -1$ and every control point at negative depth. Which step
#    went wrong, and how do you repair it?
#    <details><summary>Answer</summary>Step 2, the sign of $s$: $-M$ projects like $M$, and the wrong
#    sign gives $-R$, $-T$. Take the sign from $\det \hat M_{:, :3} = s^3 f_x f_y$, which is positive
#    for every pose.</details>
# 4. With exact data, step 7 changes nothing. Why, and why must you keep it for noisy data?
#    <details><summary>Answer</summary>Exact data give $\hat M = sM$ without skew, so the rows from
#    step 6 are already orthonormal and their nearest rotation is themselves. With noise $\hat M$ has
#    a skew, the rows are not orthonormal, and step 7 replaces them by the nearest rotation (eq.
#    16-17).</details>
#
# ### Common mistakes (what the feedback of the exercises names)
#
# - All x equations first and then all y equations: a valid system, but not the layout of
#   eq. (33) with each point's two rows together.
# - Copying eq. (33)'s misprint: the coefficient of $m_{33}$ in the y row is $-y_iZ_i$.
# - Choosing the sign of $s$ by $T_z > 0$: it fails when the world origin is behind the
#   camera; use the determinant.
# - Forgetting to divide by $|s|$ (or by $s^2$ in the dot products of steps 4-5).
# - Stacking $R_1, R_2, R_3$ as the columns of $R$ instead of its rows.
# - Skipping step 7 on noisy data, or testing orthogonality without a tolerance.
# - Judging "behind the camera" by $T_z$, which is the depth of the world origin, instead of
#   the depths of the control points.
#
# **What comes next.** Notebook 06 puts the two methods side by side, first on exact data and
# then under the chapter's 0.1 mm and 0.5 px of noise, with thousands of trials.
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §3 (eq. 30-35), Question 2, and §4 for the comparison with the direct method.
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
# **Further research (leaves the chapter).** The chapter needs 3D control points on at least two
# planes. Find out (Hartley and Zisserman, §7.1 and the discussion of degenerate
# configurations) which point sets make the 2N x 12 system rank-deficient besides a plane,
# construct one of them for the chapter's camera (the camera centre and the points on one
# twisted cubic), and show with `numerical_rank` what happens to $A$. Then read how
# `cv2.calibrateCamera` initialises a *non-planar* target (its `CALIB_USE_INTRINSIC_GUESS`
# requirement) and explain why.
