# %% [markdown]
# # 01 — The singular value decomposition and its three uses
#
# Every step of the direct calibration method ends in a linear-algebra problem: a homogeneous
# system $A v = 0$ for the first eight unknowns, a rotation matrix that should be orthogonal but
# is not quite, and a small least-squares problem for $T_z$ and $f_x$. The chapter solves all
# three with one tool, the singular value decomposition (SVD, §2.2). This notebook builds it up
# on matrices small enough to check by hand.
#
# **You will learn to**
#
# - compute an SVD by hand for a 2 x 2 matrix and read it geometrically (§2.2.1);
# - read rank and condition number off the singular values, and build the inverse and the
#   pseudo-inverse from them (§2.2.2, eq. 8-12);
# - solve a least-squares problem (eq. 13-15), a homogeneous system (§2.2.4) and find the
#   nearest orthogonal matrix (eq. 16-17) — and write each one yourself.
#
# **You need** notebook 00 only for the notation; otherwise numpy and matrix products.

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $A = U D V^T$ | the SVD: $U$, $V$ orthogonal, $D$ diagonal with $\sigma_1 \ge \sigma_2 \ge \dots \ge 0$ (eq. 7) | |
# > | $u_i$, $v_i$ | the columns of $U$ and $V$, the singular vectors | 02-03: $v$ is the 8-vector of eq. (5); 04: $v_i$ are vanishing points |
# > | $C = \sigma_1/\sigma_n$ | the condition number (eq. 8) | |
# > | $A^+$ | the pseudo-inverse $V D^+ U^T$ (eq. 10) | |
# > | $\hat R$, $R$ | an estimated, almost orthogonal matrix, and the nearest rotation $U V^T$ (eq. 16-17) | |
# > | $\varepsilon$, $E$ | the size and direction of a perturbation, $\|E\|_F = 1$ | |
# > | $\sigma$ | a singular value | 06-07: $\sigma$ is also a noise level |
# >
# > Rows in code are points (notebook 00); `np.linalg.svd` returns $V^T$, not $V$, so $v_i$ is
# > *row* $i$ of `Vt`.

# %%
# %matplotlib inline
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

import calibkit as ck

ck.plotting.use_style()
np.set_printoptions(precision=3, suppress=True)


def show(a):
    """Print an array rounded to 3 decimals, without '-0.000'."""
    print(np.round(a, 3) + 0.0)


# %% [markdown]
# ## 1. The decomposition (§2.2.1)
#
# Any $m \times n$ matrix factors as
#
# $$A = U D V^T,$$
#
# with $U$ ($m \times m$) and $V$ ($n \times n$) orthogonal (each a rotation or a reflection,
# $\det = \pm 1$) and $D$ ($m \times n$) zero except
# for the diagonal $\sigma_1 \ge \sigma_2 \ge \dots \ge 0$, the *singular values*. The singular
# values are fixed by $A$; $U$ and $V$ are not unique (a column of $U$ and the matching column of
# $V$ can both change sign, for one).
#
# ### By hand, for a 2 x 2 matrix
#
# Take $A = \begin{pmatrix} 3 & 0 \\ 4 & 5 \end{pmatrix}$. Since $A^T A = V D^T D V^T$, the
# columns of $V$ are eigenvectors of $A^T A$ and its eigenvalues are $\sigma_i^2$ (eq. 12):
#
# $$A^T A = \begin{pmatrix} 25 & 20 \\ 20 & 25 \end{pmatrix}, \qquad
# \lambda_1 = 45,\ v_1 = \tfrac{1}{\sqrt 2}(1, 1), \qquad \lambda_2 = 5,\ v_2 = \tfrac{1}{\sqrt 2}(1, -1).$$
#
# So $\sigma_1 = \sqrt{45} \approx 6.708$ and $\sigma_2 = \sqrt 5 \approx 2.236$. The columns of
# $U$ follow from $A v_i = \sigma_i u_i$: $u_1 = (1, 3)/\sqrt{10}$, $u_2 = (3, -1)/\sqrt{10}$.
# Let us check every claim numerically:

# %%
A = np.array([[3.0, 0.0], [4.0, 5.0]])
print("A^T A =")
show(A.T @ A)

V = np.array([[1.0, 1.0], [1.0, -1.0]]) / np.sqrt(2)
sigma = np.sqrt([45.0, 5.0])
U = (A @ V) / sigma                     # column i is A v_i / sigma_i
print("sigma =", np.round(sigma, 3))
print("U * sqrt(10) =")
show(U * np.sqrt(10))
print("U is orthogonal:", np.allclose(U.T @ U, np.eye(2)))
print(f"det U = {np.linalg.det(U):.0f}, det V = {np.linalg.det(V):.0f}: both are reflections")
print("U D V^T = A:", np.allclose(U @ np.diag(sigma) @ V.T, A))

# %% [markdown]
# numpy computes the same thing with `np.linalg.svd`, which returns $U$, the singular values as
# a vector, and $V^T$ (not $V$). Its singular values agree exactly; its vectors agree up to
# sign:

# %%
U_np, s_np, Vt_np = np.linalg.svd(A)
print("numpy's singular values:", np.round(s_np, 3))
print("columns of U equal up to sign:", np.allclose(np.abs(U_np.T @ U), np.eye(2)))
print("rows of V^T equal up to sign:", np.allclose(np.abs(Vt_np @ V), np.eye(2)))

# %% [markdown]
# ### What the three factors do
#
# Read $A x = U (D (V^T x))$ from the right: $V^T$ turns (or mirrors) the plane, $D$ stretches
# along the axes by $\sigma_1$ and $\sigma_2$, $U$ turns (or mirrors) again. In our example
# both $U$ and $V$ are mirrors ($\det = -1$): an orthogonal matrix keeps lengths and angles,
# but it need not be a rotation. Either way the unit circle becomes an ellipse whose half-axes
# are $\sigma_1 u_1$ and $\sigma_2 u_2$, and the directions $v_1, v_2$ are the ones that land
# on them.
#
# The picture answers the question of §2.2.4 at a glance. Among all *unit* vectors $x$, which
# makes $\|A x\|$ smallest? The one that lands on the ellipse's **shortest** half-axis: $v_2$,
# the right singular vector of the smallest singular value, with $\|A v_2\| = \sigma_2$. The
# right panel walks once round the circle and plots $\|A x\|$: it never drops below
# $\sigma_2$, and it reaches it at $x = \pm v_2$. That is why the last row of $V^T$ solves a
# homogeneous system (section 5).

# %%
theta = np.linspace(0, 2 * np.pi, 200)
circle = np.vstack([np.cos(theta), np.sin(theta)])
ellipse = A @ circle

fig, axes = plt.subplots(1, 3, figsize=(14, 4.6))
axes[0].plot(*circle, color="0.4")
axes[1].plot(*ellipse, color="0.4")
for i, color in enumerate(["C0", "C1"]):
    axes[0].annotate("", V[:, i], (0, 0), arrowprops=dict(arrowstyle="->", color=color, lw=2))
    axes[0].text(*(1.12 * V[:, i]), f"$v_{i + 1}$", color=color, fontsize=12)
    tip = sigma[i] * U[:, i]
    axes[1].annotate("", tip, (0, 0), arrowprops=dict(arrowstyle="->", color=color, lw=2))
    axes[1].text(*(1.08 * tip), rf"$\sigma_{i + 1} u_{i + 1}$", color=color, fontsize=12)
axes[0].set(title="unit circle and the right singular vectors", xlabel="$x_1$",
            ylabel="$x_2$", aspect="equal", xlim=(-1.5, 1.5), ylim=(-1.5, 1.5))
axes[1].set(title=r"its image under $A$: half-axes $\sigma_i u_i$", xlabel="$(Ax)_1$",
            ylabel="$(Ax)_2$", aspect="equal", xlim=(-7.5, 7.5), ylim=(-7.5, 7.5))
length = np.linalg.norm(ellipse, axis=0)
angle_v2 = np.degrees(np.arctan2(V[1, 1], V[0, 1])) % 360        # where x = v_2 on the circle
axes[2].plot(np.degrees(theta), length, color="0.3")
for at in (angle_v2, (angle_v2 + 180) % 360):
    axes[2].plot(at, sigma[1], "o", color="C1")
axes[2].axhline(sigma[1], color="C1", lw=0.8, ls="--")
axes[2].axhline(sigma[0], color="C0", lw=0.8, ls="--")
axes[2].text(5, sigma[1] + 0.15, r"$\sigma_2$: reached at $x = \pm v_2$", color="C1")
axes[2].text(5, sigma[0] + 0.15, r"$\sigma_1$: at $x = \pm v_1$", color="C0")
axes[2].set(title=r"$\|A x\|$ for unit $x$ (angle of $x$)", xlabel="angle of x (°)",
            ylabel=r"$\|A x\|$", xlim=(0, 360), ylim=(0, 8), xticks=range(0, 361, 90))
plt.show()
print(f"smallest |A x| on the circle: {length.min():.3f}; sigma_2 = {sigma[1]:.3f}")

# %% [markdown]
# A non-square matrix works the same way. For a 4 x 2 matrix, $U$ is 4 x 4, $D$ is 4 x 2
# (two singular values, two rows of zeros below them), $V$ is 2 x 2:

# %%
B = np.array([[1.0, 2.0], [0.0, 1.0], [1.0, 0.0], [2.0, 1.0]])
U_b, s_b, Vt_b = np.linalg.svd(B)
D_b = np.zeros(B.shape)
D_b[:2, :2] = np.diag(s_b)
print("shapes: U", U_b.shape, " D", D_b.shape, " V^T", Vt_b.shape)
print("singular values:", np.round(s_b, 3))
print("U D V^T = B:", np.allclose(U_b @ D_b @ Vt_b, B))

# %% [markdown]
# ## 2. What the singular values tell (§2.2.2)
#
# ### Rank
#
# The rank is the number of non-zero singular values. In floating point "zero" means "tiny
# compared with $\sigma_1$": the matrix below has rank 2 (its third row is twice the second
# minus the first), and its third singular value comes out as rounding noise, around
# $10^{-16}$ — its exact value depends on the machine, so we only print how small it is.

# %%
S = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]])
s = np.linalg.svd(S, compute_uv=False)
print("sigma_1, sigma_2:", np.round(s[:2], 3))
print("sigma_3 / sigma_1 < 1e-12:", s[2] / s[0] < 1e-12)
print("numerical rank:", ck.numerical_rank(S), " (numpy agrees:", np.linalg.matrix_rank(S), ")")

# %% [markdown]
# ### Condition number (eq. 8)
#
# For a square matrix, $C = \sigma_1/\sigma_n$ says how much a relative error in the data can
# grow in the solution of $A x = b$. A matrix is *ill-conditioned* when $1/C$ approaches the
# machine precision ($\approx 2 \cdot 10^{-16}$ in double precision). Two nearly parallel rows
# make a bad matrix. **Predict first:** change the second entry of $b$ by 0.001, a change of
# 0.035 %. By how much, in per cent, will the solution $x$ change?

# %%
N = np.array([[1.0, 1.0], [1.0, 1.001]])
print(f"condition number of N: {ck.condition_number(N):.0f}")

b = np.array([2.0, 2.001])
x = np.linalg.solve(N, b)
b_moved = b + np.array([0.0, 0.001])            # a change of 0.035 % in b ...
x_moved = np.linalg.solve(N, b_moved)
rel_b = np.linalg.norm(b_moved - b) / np.linalg.norm(b)
rel_x = np.linalg.norm(x_moved - x) / np.linalg.norm(x)
print("x       =", np.round(x, 3) + 0.0)
print("x moved =", np.round(x_moved, 3) + 0.0)
print(f"relative change: b {100 * rel_b:.3f} %, x {100 * rel_x:.1f} %, "
      f"amplified {rel_x / rel_b:.0f} times (at most C)")

# %% [markdown]
# A change in the fourth digit of $b$ moved the solution by 100 %. Keep this in mind for
# calibration: the matrix $A$ of the direct method mixes entries of size $x_i X_i \approx 10^5$
# with entries of size $x_i \approx 10^2$, and noise in the image points plays the role of
# the change in $b$.
#
# ### Inverse and pseudo-inverse (eq. 9-10)
#
# Inverting $A = U D V^T$ factor by factor gives $A^{-1} = V D^{-1} U^T$ (eq. 9) — orthogonal
# matrices are inverted by transposing, the diagonal by inverting its entries. When some
# $\sigma_i = 0$ that fails, and the *pseudo-inverse* (eq. 10) inverts only the non-zero
# singular values and leaves zeros elsewhere:

# %%
U_a, s_a, Vt_a = np.linalg.svd(A)
A_inv = Vt_a.T @ np.diag(1 / s_a) @ U_a.T                   # eq. (9)
print("eq. (9) equals np.linalg.inv:", np.allclose(A_inv, np.linalg.inv(A)))

# %% [markdown]
# For the singular $S$ of the rank example, only the non-zero singular values are inverted:

# %%
U_s, s_s, Vt_s = np.linalg.svd(S)
keep = s_s > 1e-10 * s_s[0]
d0_inv = np.where(keep, 1 / np.where(keep, s_s, 1.0), 0.0)  # 1/sigma for the non-zero ones
S_plus = Vt_s.T @ np.diag(d0_inv) @ U_s.T                   # eq. (10)
print("eq. (10) equals np.linalg.pinv:", np.allclose(S_plus, np.linalg.pinv(S)))
print("and ck.pseudo_inverse:", np.allclose(S_plus, ck.pseudo_inverse(S)))
print("S S+ S = S:", np.allclose(S @ S_plus @ S, S), "  but S S+ = I:",
      np.allclose(S @ S_plus, np.eye(3)))

# %% [markdown]
# ### Eigenvectors (eq. 11-12)
#
# The columns of $U$ are eigenvectors of $A A^T$ and those of $V$ of $A^T A$, both with
# eigenvalues $\sigma_i^2$. This is how we found the SVD by hand above, and it is the link
# the chapter uses in §2.2.4: a zero singular value is a zero eigenvalue of $A^T A$.

# %%
print("A A^T u_i = sigma_i^2 u_i:", np.allclose(A @ A.T @ U_a, U_a * s_a**2))
print("A^T A v_i = sigma_i^2 v_i:", np.allclose(A.T @ A @ Vt_a.T, Vt_a.T * s_a**2))

# %% [markdown]
# ## 3. Perturb a matrix, watch its singular values
#
# How fragile is "rank 2"? Add a small random matrix $\varepsilon E$ (with $\|E\|_F = 1$) to
# the singular matrix $S$ above. **Predict first:** what happens to the two large singular
# values, and to the third, which was rounding noise? How does the condition number change
# with $\varepsilon$? Then look at the figure: the two large singular values barely move; the
# third jumps from rounding noise to about $\varepsilon$, and the condition number falls as
# $1/\varepsilon$. With noisy data a singular matrix is never exactly singular — which is why the chapter says
# that noise makes the rank of the calibration matrix "maximum" (§2.3), and why we must look
# at the *size* of the smallest singular value, not at whether it is zero.
# `ck.widgets.perturbed_spectrum` computes the spectrum; first for four fixed sizes:

# %%
fig, ax = plt.subplots(figsize=(6.5, 4.2))
for log_eps in (None, -12, -8, -4, -1):
    spec = ck.widgets.perturbed_spectrum(log_eps, "singular")
    name = "no perturbation" if log_eps is None else rf"$\varepsilon = 10^{{{log_eps}}}$"
    ck.plotting.plot_singular_values(ax, spec.singular_values, label=name)
ax.set_title(r"singular values of $S + \varepsilon E$")
ax.legend(fontsize=8)
plt.show()

for log_eps in (-8, -4, -1):
    spec = ck.widgets.perturbed_spectrum(log_eps, "singular")
    print(f"eps = 1e{log_eps:<3d}: sigma_3 = {spec.singular_values[2]:.2e}, "
          f"C = {spec.condition_number:.1e}, numerical rank {spec.rank}")

# %% [markdown]
# (The unperturbed $\sigma_3$ is drawn at the plot's floor, $10^{-16}\sigma_1$, with an open
# triangle: it is rounding noise. At $\varepsilon = 10^{-12}$ the perturbation is still below
# our rank threshold of $10^{-10}\sigma_1$, so the rank stays 2.)
#
# Now try it yourself: move the slider, and switch to the well-conditioned matrix to see that
# small perturbations hardly matter there.

# %% tags=["nbval-ignore-output"]
# axes drawn once, then only the spectrum at each move
spectrum_figure = ck.plotting.LiveFigure(figsize=(6, 4), margins=(0.14, 0.9, 0.13, 0.88))


def spectrum_widget(log10_eps=-6.0, matrix="singular"):
    spec = ck.widgets.perturbed_spectrum(log10_eps, matrix)
    ax = spectrum_figure.axes
    ck.plotting.plot_singular_values(ax, spec.singular_values, annotate=True, plain_ticks=True)
    ax.set_ylim(1e-17, 1e2)
    ax.set_title(rf"{matrix} + $10^{{{log10_eps:.1f}}}$ E: C = {spec.condition_number:.2e}, "
                 f"rank {spec.rank}")
    spectrum_figure.show()


spectrum_ui = ck.widgets.interact(spectrum_widget,
                 log10_eps=widgets.FloatSlider(value=-6, min=-15, max=0, step=0.5,
                                               description="log10 eps",
                                               continuous_update=False),
                 matrix=widgets.Dropdown(options=sorted(ck.widgets.BASE_MATRICES),
                                         value="singular"))

# %% [markdown]
# ## 4. Application 1: least squares (§2.2.3, eq. 13-15)
#
# With more equations than unknowns, $A x = b$ ($A$ is $m \times n$, $m > n$) usually has no
# exact solution. The least-squares solution minimises $\|A x - b\|^2$. Multiplying by $A^T$
# gives the square *normal equations* $A^T A x = A^T b$ (eq. 14), solved with the
# pseudo-inverse, $x = (A^T A)^+ A^T b$ (eq. 15).
#
# A familiar case: fit a line $y = c_0 + c_1 t$ through twelve noisy measurements. Each
# measurement is one row $(1, t_i)$ of $A$ and one entry $y_i$ of $b$.

# %%
rng = np.random.default_rng(1)
t = np.linspace(0.0, 10.0, 12)
y = 2.0 + 0.5 * t + 0.3 * rng.standard_normal(t.size)
A_line = np.column_stack([np.ones_like(t), t])

c_svd = ck.solve_least_squares(A_line, y)                       # from the SVD of A itself
print(f"least squares: c0 = {c_svd[0]:.3f}, c1 = {c_svd[1]:.3f}")
print(f"residual norm |A c - y| = {np.linalg.norm(A_line @ c_svd - y):.3f}")
print(f"condition number: A {ck.condition_number(A_line):.1f}, "
      f"A^T A {ck.condition_number(A_line.T @ A_line):.1f} (the square)")

fig, ax = plt.subplots(figsize=(6.5, 4))
ax.plot(t, y, "o", label="measurements")
ax.plot(t, A_line @ c_svd, "-", label=f"least-squares line $y = {c_svd[0]:.2f} + {c_svd[1]:.2f} t$")
ax.vlines(t, y, A_line @ c_svd, color="0.45", lw=0.9, label="residuals")
ax.set(xlabel="t (s)", ylabel="y (mm)", title="least squares: 12 equations, 2 unknowns")
ax.legend()
plt.show()

# %% [markdown]
# Forming $A^T A$ squares the condition number. Here that is harmless (about 11 becomes about
# 130), but with $C(A) = 10^8$ the normal equations would lose every digit; calibkit therefore
# works on the SVD of $A$ itself, $x = A^+ b$, which gives the same vector (eq. 15 rewritten).
#
# ## Exercise 1 — least squares (2 points)
#
# Write the least-squares solution yourself, from `np.linalg.svd` (section 2 built the
# pseudo-inverse from it) or any other stable method. One of the grader's systems has
# $C(A) = 10^7$: there the normal equations, $C^2 = 10^{14}$, keep only two or three digits,
# and the grader tells you so. Return the *solution*, not the residual.

# %% nbgrader={"grade": false, "grade_id": "nb01_lstsq_solution", "locked": false, "schema_version": 3, "solution": true}
def solve_least_squares_student(A, b):
    """Least-squares solution of A x = b (eq. 13-15).

    Parameters
    ----------
    A : (m, n) ndarray, m >= n, of full column rank
    b : (m,) ndarray

    Returns
    -------
    x : (n,) ndarray
        The x that minimises |A x - b|. Only x: not the residual, not a tuple.
    """
    ### BEGIN SOLUTION
    Q, upper = np.linalg.qr(A)                 # A = Q R: then R x = Q^T b, no squaring
    return np.linalg.solve(upper, Q.T @ b)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb01_lstsq_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb01.check_least_squares(solve_least_squares_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb01.check_least_squares(solve_least_squares_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 5. Application 2: the homogeneous system (§2.2.4)
#
# A system $A x = 0$ always has the useless solution $x = 0$, and if $x$ solves it so does any
# multiple $c\,x$. What we want is the *direction* of $x$, so we fix its length, $\|x\| = 1$.
# If $\mathrm{rank}(A) = n - 1$, exactly one singular value is zero and its right singular
# vector — the last column of $V$, the last row of numpy's $V^T$ — spans the solutions
# (by eq. 12, it is the eigenvector of $A^T A$ for the eigenvalue 0). With noise no singular
# value is exactly zero; the same vector, for the *smallest* one, then minimises
# $\|A x\|$ among unit vectors.
#
# An example: the line $a X + b Y + c = 0$ through points of the plane. Each point gives one row
# $(X_i, Y_i, 1)$ and the unknown is $x = (a, b, c)$. Here are 20 points of the line
# $3X - 4Y = 600$, first exact, then with 2 mm of noise:

# %%
rng = np.random.default_rng(2)
X_line = rng.uniform(-500.0, 500.0, 20)
line_points = np.column_stack([X_line, (3 * X_line - 600.0) / 4])
A_line2 = np.column_stack([line_points, np.ones(20)])

x_line, s_l = ck.solve_homogeneous(A_line2)        # the unit vector and the singular values
print("singular values / sigma_1:", np.round(s_l[:2] / s_l[0], 3), " last < 1e-12:",
      s_l[2] / s_l[0] < 1e-12)
print("solution, scaled to a = 3:", np.round(x_line / x_line[0] * 3, 3) + 0.0)

noisy = np.column_stack([line_points + 2.0 * rng.standard_normal((20, 2)), np.ones(20)])
x_noisy, s_noisy = ck.solve_homogeneous(noisy)
print(f"with 2 mm noise: sigma_3 / sigma_1 = {s_noisy[2] / s_noisy[0]:.1e} (no longer 0)")
print("solution, scaled to a = 3:", np.round(x_noisy / x_noisy[0] * 3, 2) + 0.0)

# %% [markdown]
# The exact system returns $(3, -4, -600)$ up to scale; with noise the smallest singular
# value is no longer zero but still stands far below the others, and its vector is close to
# the truth.
#
# ## Exercise 2 — a plane through 3D points, as a homogeneous system (2 points)
#
# Now one dimension up, and without `ck.solve_homogeneous`: find the plane
# $aX + bY + cZ + d = 0$ through a set of 3D points (notebook 02 will ask whether the cube's
# points lie in one). Set up the system $A x = 0$ yourself and solve it with `np.linalg.svd`,
# returning the **unit** vector $x = (a, b, c, d)$ that minimises $\|A x\|$ (§2.2.4). Any sign
# is fine; another length is not (not even a unit normal $(a, b, c)$), because notebook 03
# reads the scale of eq. (20) off the unit vector. `np.linalg.svd` returns $V^T$, not $V$:
# mind rows and columns. The grader's points are noisy, so no singular value is exactly 0.

# %% nbgrader={"grade": false, "grade_id": "nb01_homogeneous_solution", "locked": false, "schema_version": 3, "solution": true}
def fit_plane_student(points):
    """The plane a X + b Y + c Z + d = 0 through points, as a unit vector (§2.2.4).

    Parameters
    ----------
    points : (N, 3) ndarray
        N >= 3 points (X, Y, Z) in mm, not all on one line; possibly noisy.

    Returns
    -------
    x : (4,) ndarray
        (a, b, c, d) with |x| = 1 that minimises |A x|, A having one row (X_i, Y_i, Z_i, 1)
        per point. Either sign is accepted.
    """
    ### BEGIN SOLUTION
    rows = np.hstack([np.asarray(points, dtype=float), np.ones((len(points), 1))])
    return np.linalg.svd(rows)[2][-1]
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb01_homogeneous_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb01.check_plane(fit_plane_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb01.check_plane(fit_plane_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 6. Application 3: enforcing orthogonality (§2.2.5, eq. 16-17)
#
# In calibration we estimate the nine entries of a rotation matrix as if they were
# independent; with noisy data the estimate $\hat R$ is then *almost* orthogonal. For an
# orthogonal matrix every singular value is 1, so the repair is: take the SVD
# $\hat R = U D V^T$ (eq. 16) and replace $D$ by the identity, $R = U V^T$ (eq. 17). Among
# all orthogonal matrices, this one is the closest to $\hat R$ in the Frobenius norm.
#
# **Predict first:** the repaired $R$ is the nearest rotation to the *estimate*. Will it also
# be closer to the *true* rotation than the estimate was?

# %%
rng = np.random.default_rng(3)
R_true = ck.rotation_from_angles(20.0, -35.0, 60.0, degrees=True)
R_hat = R_true + 0.05 * rng.standard_normal((3, 3))

s_r = np.linalg.svd(R_hat, compute_uv=False)
R_fixed = ck.nearest_orthogonal(R_hat)                      # eq. (17)
print("singular values of the estimate:", np.round(s_r, 3))
print(f"max |R^T R - I|: estimate {np.abs(R_hat.T @ R_hat - np.eye(3)).max():.3f}, "
      f"repaired < 1e-9: {np.abs(R_fixed.T @ R_fixed - np.eye(3)).max() < 1e-9}")
print(f"det of the repaired matrix: {np.linalg.det(R_fixed):.3f}")
print(f"distance to the truth |R - R_true|_F: estimate {np.linalg.norm(R_hat - R_true):.3f}, "
      f"repaired {np.linalg.norm(R_fixed - R_true):.3f}")

# %% [markdown]
# The repair also brought the estimate closer to the true rotation. One caution: if
# $\det \hat R < 0$, the nearest orthogonal matrix is a *reflection*, not a rotation, and no
# amount of SVD makes it a camera. Where can such an estimate come from? Not from a wrong sign
# $s$ in the direct method (§2.4.3): there the third row is built as $R_3 = R_1 \times R_2$, so
# $\det \hat R$ stays positive whatever $s$ is, and a wrong $s$ shows up instead as a negative
# $f_x$ (notebook 03). It comes from methods that estimate all nine entries at once with an
# unknown overall sign, as the projection matrix $M$ of §3.2 is (notebook 05, section 6). So
# `ck.nearest_orthogonal` refuses it:

# %%
try:
    ck.nearest_orthogonal(-R_hat)
except ValueError as error:
    print("ValueError:", error)

# %% [markdown]
# ## Exercise 3 — a rotation from two estimated rows (2 points)
#
# This is exactly what the direct method will need (§2.4.2 and §2.4.4). It estimates the first
# two *rows* $R_1, R_2$ of the rotation from noisy data, so they come out of unit length but
# not quite perpendicular. The third row is fixed by the other two, $R_3 = R_1 \times R_2$
# (a right-handed frame), and the three stacked rows are then made orthogonal by eq. (16)-(17).
# Write that, with `np.linalg.svd` (the cell above used calibkit's `nearest_orthogonal`).
# The grader's rows are never perpendicular, and in one case they are far from it.

# %% nbgrader={"grade": false, "grade_id": "nb01_orthogonal_solution", "locked": false, "schema_version": 3, "solution": true}
def rotation_from_rows_student(r1, r2):
    """The rotation nearest to the matrix with rows r1, r2 and r1 x r2 (§2.4.4, eq. 16-17).

    Parameters
    ----------
    r1, r2 : (3,) ndarray
        Estimates of the first two rows of a rotation: unit length, nearly perpendicular.

    Returns
    -------
    R : (3, 3) ndarray
        A rotation (det R = +1), its rows close to r1, r2 and r1 x r2.
    """
    ### BEGIN SOLUTION
    parts = np.linalg.svd(np.array([r1, r2, np.cross(r1, r2)]))
    return parts.U @ parts.Vh
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb01_orthogonal_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb01.check_rotation_from_rows(rotation_from_rows_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb01.check_rotation_from_rows(rotation_from_rows_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Summary
#
# - $A = U D V^T$: two orthogonal maps (rotations or reflections; in the 2 x 2 example both
#   are reflections) and a stretch. The singular values are $\sqrt{}$ of the
#   eigenvalues of $A^T A$; $V$ holds its eigenvectors (eq. 11-12).
# - The rank counts the singular values that are not negligible compared with $\sigma_1$; the
#   condition number $\sigma_1/\sigma_n$ (eq. 8) bounds how much errors grow. Noise turns
#   "exactly singular" into "nearly singular".
# - Inverse $V D^{-1} U^T$ (eq. 9); pseudo-inverse $V D_0^{-1} U^T$ (eq. 10).
# - Three uses: least squares $x = A^+ b$ (eq. 13-15); the homogeneous system — the last row of
#   $V^T$, a unit vector, the direction the ellipse shrinks most (§2.2.4); the nearest
#   orthogonal matrix $U V^T$ (eq. 16-17).
#
# ### Self-check
#
# 1. $A$ is $7 \times 8$. How many solutions of $A x = 0$ with $\|x\| = 1$ are there at least,
#    and how many rows does `np.linalg.svd(A, full_matrices=False)[2]` have?
#    <details><summary>Answer</summary>At least one line of them (rank at most 7), so at least
#    the pair $\pm x$. The reduced $V^T$ has only 7 rows: the null vector, the 8th row of the full
#    $V^T$, is missing from it.</details>
# 2. Why does the least-squares solution through $A^T A$ lose digits that the SVD of $A$ keeps?
#    <details><summary>Answer</summary>$C(A^T A) = C(A)^2$: at $C(A) = 10^7$ the normal
#    equations work with $10^{14}$, leaving about two of sixteen digits.</details>
# 3. An orthogonal matrix has $\det = -1$. Can the SVD turn it into a rotation?
#    <details><summary>Answer</summary>No: it is already orthogonal, so $U V^T$ returns it
#    unchanged. A reflection needs a sign fixed at its source (the sign of $M$ in §3.2).</details>
# 4. In the ellipse picture, where does $\|A x\|$ take its largest value on the unit circle?
#    <details><summary>Answer</summary>At $x = \pm v_1$, where it equals $\sigma_1$.</details>
#
# ### Common mistakes (the grader names each)
#
# - Taking a column of numpy's `Vt` (`Vt[:, -1]`) instead of its last row; or the first row,
#   which belongs to the *largest* singular value.
# - `full_matrices=False` on a wide matrix: the null vector is not among the rows returned.
# - Returning a vector of another length where a unit vector is asked for.
# - The normal equations on an ill-conditioned $A$; returning the residual, or numpy's whole
#   `lstsq` tuple.
# - Returning $U D V^T$ (the input itself) or $V U^T$ (the transpose) instead of $U V^T$;
#   stacking estimated rows as columns; $R_2 \times R_1$ for the third row (a reflection);
#   Gram-Schmidt, which gives a rotation but not the nearest one.
#
# **What comes next.** Notebook 02 turns eq. (1) into a homogeneous system $A v = 0$ with eight
# unknowns, looks at its singular values for the cube, and at what coplanar points and noise
# do to them.
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §2.2 (eq. 7-17).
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
# - G. H. Golub and C. F. Van Loan, *Matrix Computations*, 4th ed., Johns Hopkins 2013, ch. 2
#   and 8 (the SVD, its computation and its perturbation theory).
#
# **Further research (leaves the chapter).** numpy's `svd` calls LAPACK's `gesdd`. Read how the
# SVD is actually computed (Golub and Van Loan, *Matrix Computations*, ch. 8: bidiagonalisation,
# then implicit QR or divide and conquer), and why nobody solves $A v = 0$ through the
# eigenvectors of $A^T A$ as §2.2.4 describes it. Show the reason numerically: build a 30 x 8
# matrix with $\sigma_8/\sigma_1 = 10^{-9}$ and compare the singular vector of `svd(A)` with the
# eigenvector of `eigh(A.T @ A)`. How many correct digits does each give, and why?
