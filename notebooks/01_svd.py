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
# with $U$ ($m \times m$) and $V$ ($n \times n$) orthogonal and $D$ ($m \times n$) zero except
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
# Read $A x = U (D (V^T x))$ from the right: $V^T$ turns the plane, $D$ stretches along the
# axes by $\sigma_1$ and $\sigma_2$, $U$ turns again. The unit circle therefore becomes an
# ellipse whose half-axes are $\sigma_1 u_1$ and $\sigma_2 u_2$, and the directions $v_1, v_2$
# are the ones that land on them:

# %%
theta = np.linspace(0, 2 * np.pi, 200)
circle = np.vstack([np.cos(theta), np.sin(theta)])
ellipse = A @ circle

fig, axes = plt.subplots(1, 2, figsize=(10, 4.8))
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
plt.show()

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
# make a bad matrix:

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
# the singular matrix $S$ above. The two large singular values barely move; the third jumps
# from rounding noise to about $\varepsilon$, and the condition number falls as $1/\varepsilon$.
# With noisy data a singular matrix is never exactly singular — which is why the chapter says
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
                                               description="log10 eps"),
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

c_normal = np.linalg.pinv(A_line.T @ A_line) @ A_line.T @ y     # eq. (15)
c_svd = ck.solve_least_squares(A_line, y)                       # from the SVD of A itself
print(f"eq. (15):            c0 = {c_normal[0]:.3f}, c1 = {c_normal[1]:.3f}")
print("ck.solve_least_squares agrees:", np.allclose(c_normal, c_svd))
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
# Either way is accepted: the normal equations of eq. (14)-(15) or the SVD of $A$. Note what
# to return: the *solution*, not the residual.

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
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    return Vt.T @ ((U.T @ b) / s)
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
# An example that will return in notebook 02: the points of a plane $aX + bY + cZ + d = 0$.
# Each point gives one row $(X_i, Y_i, Z_i, 1)$ and the unknown is $x = (a, b, c, d)$. Here
# are 20 points of the plane $2X - Y + 2Z = 300$, first exact, then with 1 mm of noise:

# %%
rng = np.random.default_rng(2)
XY = rng.uniform(-500.0, 500.0, size=(20, 2))
Zp = (300.0 - 2 * XY[:, 0] + XY[:, 1]) / 2
plane_points = np.column_stack([XY, Zp])
A_plane = np.column_stack([plane_points, np.ones(20)])

U_p, s_p, Vt_p = np.linalg.svd(A_plane)
print("singular values / sigma_1:", np.round(s_p[:3] / s_p[0], 3), " last < 1e-12:",
      s_p[3] / s_p[0] < 1e-12)
x_plane = Vt_p[-1]
x_plane = x_plane / x_plane[0] * 2                  # scale it so that a = 2, to compare
print("solution, scaled to a = 2:", np.round(x_plane, 3) + 0.0)

noisy = np.column_stack([plane_points + rng.standard_normal((20, 3)), np.ones(20)])
x_noisy, s_noisy = ck.solve_homogeneous(noisy)
print(f"with 1 mm noise: sigma_4 / sigma_1 = {s_noisy[3] / s_noisy[0]:.1e} (no longer 0)")
print("solution, scaled to a = 2:", np.round(x_noisy / x_noisy[0] * 2, 2) + 0.0)

# %% [markdown]
# The exact system returns $(2, -1, 2, -300)$ up to scale; with noise the smallest singular
# value is no longer zero but still stands far below the others, and its vector is close to
# the truth.
#
# ## Exercise 2 — solve a homogeneous system (2 points)
#
# The docstring asks for a **unit** vector. Any sign is fine (both $x$ and $-x$ are unit
# solutions); another length is not, because notebook 03 reads the scale of eq. (20) off the
# unit vector. `np.linalg.svd` returns $V^T$: mind rows and columns.

# %% nbgrader={"grade": false, "grade_id": "nb01_homogeneous_solution", "locked": false, "schema_version": 3, "solution": true}
def solve_homogeneous_student(A):
    """Unit-length solution of A x = 0 (§2.2.4).

    Parameters
    ----------
    A : (m, n) ndarray, m >= n - 1
        Of rank n - 1, or of full rank because of noise.

    Returns
    -------
    x : (n,) ndarray
        |x| = 1, the right singular vector of the smallest singular value of A.
        Either sign is accepted.
    """
    ### BEGIN SOLUTION
    _, _, Vt = np.linalg.svd(A)
    return Vt[-1]
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb01_homogeneous_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb01.check_homogeneous(solve_homogeneous_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb01.check_homogeneous(solve_homogeneous_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 6. Application 3: enforcing orthogonality (§2.2.5, eq. 16-17)
#
# In calibration we estimate the nine entries of a rotation matrix as if they were
# independent; with noisy data the estimate $\hat R$ is then *almost* orthogonal. For an
# orthogonal matrix every singular value is 1, so the repair is: take the SVD
# $\hat R = U D V^T$ (eq. 16) and replace $D$ by the identity, $R = U V^T$ (eq. 17). Among
# all orthogonal matrices, this one is the closest to $\hat R$ in the Frobenius norm.

# %%
rng = np.random.default_rng(3)
R_true = ck.rotation_from_angles(20.0, -35.0, 60.0, degrees=True)
R_hat = R_true + 0.05 * rng.standard_normal((3, 3))

U_r, s_r, Vt_r = np.linalg.svd(R_hat)
R_fixed = U_r @ Vt_r                                        # eq. (17)
print("singular values of the estimate:", np.round(s_r, 3))
print(f"max |R^T R - I|: estimate {np.abs(R_hat.T @ R_hat - np.eye(3)).max():.3f}, "
      f"repaired < 1e-9: {np.abs(R_fixed.T @ R_fixed - np.eye(3)).max() < 1e-9}")
print(f"det of the repaired matrix: {np.linalg.det(R_fixed):.3f}")
print(f"distance to the truth |R - R_true|_F: estimate {np.linalg.norm(R_hat - R_true):.3f}, "
      f"repaired {np.linalg.norm(R_fixed - R_true):.3f}")
print("ck.nearest_orthogonal agrees:", np.allclose(ck.nearest_orthogonal(R_hat), R_fixed))

# %% [markdown]
# The repair also brought the estimate closer to the true rotation. One caution: if
# $\det \hat R < 0$, the nearest orthogonal matrix is a *reflection*, not a rotation, and no
# amount of SVD makes it a camera. That signals a wrong sign earlier in the computation (the
# sign $s$ of §2.4.3), so `ck.nearest_orthogonal` refuses it:

# %%
try:
    ck.nearest_orthogonal(-R_hat)
except ValueError as error:
    print("ValueError:", error)

# %% [markdown]
# ## Exercise 3 — the nearest orthogonal matrix (2 points)

# %% nbgrader={"grade": false, "grade_id": "nb01_orthogonal_solution", "locked": false, "schema_version": 3, "solution": true}
def nearest_orthogonal_student(M):
    """The orthogonal matrix nearest to M (eq. 16-17).

    Parameters
    ----------
    M : (3, 3) ndarray
        An estimate of a rotation, with det M > 0.

    Returns
    -------
    R : (3, 3) ndarray
        R = U V^T, where M = U D V^T. It is a rotation (det R = +1).
    """
    ### BEGIN SOLUTION
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb01_orthogonal_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb01.check_nearest_orthogonal(nearest_orthogonal_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb01.check_nearest_orthogonal(nearest_orthogonal_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Summary
#
# - $A = U D V^T$: two rotations and a stretch. The singular values are $\sqrt{}$ of the
#   eigenvalues of $A^T A$; $V$ holds its eigenvectors (eq. 11-12).
# - The rank counts the singular values that are not negligible compared with $\sigma_1$; the
#   condition number $\sigma_1/\sigma_n$ (eq. 8) bounds how much errors grow. Noise turns
#   "exactly singular" into "nearly singular".
# - Inverse $V D^{-1} U^T$ (eq. 9); pseudo-inverse $V D_0^{-1} U^T$ (eq. 10).
# - Three uses: least squares $x = A^+ b$ (eq. 13-15); the homogeneous system — the last row of
#   $V^T$, a unit vector (§2.2.4); the nearest orthogonal matrix $U V^T$ (eq. 16-17).
#
# **What comes next.** Notebook 02 turns eq. (1) into a homogeneous system $A v = 0$ with eight
# unknowns, looks at its singular values for the cube — rank 7 — and at what coplanar points
# and noise do to them.
