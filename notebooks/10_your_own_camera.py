# %% [markdown]
# # 10 — Calibrate your own camera: Zhang's method on real photographs
#
# Every method so far needed a *non-coplanar* target: the chapter's cube (§1.1, §5.2 a), two
# chessboards at a right angle. Few people own one; almost everybody can print a chessboard.
# A flat board seen once does not determine a camera (notebook 02 showed the rank drop of
# coplanar points), but seen several times, tilted differently each time, it does. That is
# Zhang's planar method, the one behind OpenCV's `calibrateCamera`, MATLAB's Camera Calibrator
# and Bouguet's toolbox. It is built from the chapter's own tools: a homogeneous system solved by
# SVD (§2.2.4) for every view, another one for the intrinsics, and the refinement of
# notebook 07.
#
# **You will learn to**
#
# - print a board at exact scale and take photos that determine the camera well;
# - find the board in each photo, estimate a homography per view (a 2D cousin of eq. (33)),
#   and get the intrinsics in closed form from $V b = 0$;
# - refine everything with lens distortion, then judge the result: per-view errors, residuals
#   over the frame, coverage, $\pm 3\sigma$, a map of projection uncertainty, and
#   leave-one-view-out validation;
# - check the method against Zhang's own data and published result, export the camera to
#   OpenCV, undistort a photo and draw a virtual cube on the board.
#
# **You need** notebooks 01 (SVD), 05 (projection matrix, Hartley normalisation) and 07
# (refinement and uncertainty).
#
# **The data.** The worked example uses OpenCV's sample photographs (13 views of a 9 x 6-corner
# board, 30 mm squares) and Zhang's own data, both third-party and not in the repository
# (`calibkit.datasets` finds them in `../shared/data` or where `CALIBKIT_DATA` points). Without
# them the notebook still runs: the sections that need them say so, and your own photos work
# all the same.

# %%
# %matplotlib inline
import tempfile
from pathlib import Path

import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial.transform import Rotation

import calibkit as ck
from calibkit import datasets as ds
from calibkit import photos as ph
from calibkit import planar

ck.plotting.use_style()
np.set_printoptions(precision=4, suppress=True)

try:
    SAMPLES = ds.load_opencv_chessboard("left")
    ZHANG = ds.load_zhang()
    HAVE_DATA = True
    print("OpenCV's sample photos and Zhang's data found")
except FileNotFoundError as error:
    SAMPLES = ZHANG = None
    HAVE_DATA = False
    print(f"The real data are missing, so the worked example is skipped: {error}")

# %% [markdown]
# ## 1. Print a board
#
# `ck.chessboard_pattern` writes a one-page PDF: the board, and a 100 mm ruler beside it. Print
# it at **100 % (no "fit to page")**, measure the ruler and a row of squares with a real ruler,
# and use the *measured* square size: a printer that scales by 2 % scales every translation by
# 2 % (the intrinsics do not care, the poses do). Glue the print on something flat and stiff
# (a board that bends is not a plane). OpenCV counts the **inner** corners: 10 x 7 squares give
# a 9 x 6 pattern; with one count even and the other odd, the board has no symmetry that would
# make its first corner ambiguous.

# %%
pdf = Path(tempfile.mkdtemp()) / "board_9x6_20mm.pdf"
ck.chessboard_pattern(pdf, (9, 6), 20.0)
print(f"wrote {pdf.name}, {pdf.stat().st_size > 1000} (a real PDF)")
fig, layout = ck.chessboard.pattern_figure((9, 6), 20.0)
print(f"page {layout['page']}, {layout['size_mm'][0]:.0f} x {layout['size_mm'][1]:.0f} mm")
fig.set_size_inches(fig.get_size_inches() / 2.5)
fig

# %% [markdown]
# The same from a terminal: `python -m calibkit board --pattern 9x6 --square 20 --out
# board.pdf`.
#
# ## 2. Taking the photos
#
# The calibration can only learn what the photos show it:
#
# - **Lock focus and zoom** (and, on a phone, pick one lens and turn off any "lens
#   correction"): every setting is another camera.
# - **Fill the whole frame over the set of photos, corners included.** Distortion is largest at
#   the edges; if no corner lands there, the model there is a guess.
# - **Tilt the board** by 20-45 degrees, in different directions (left, right, up, down). Views
#   of parallel boards say nothing about the focal length (section 6 shows why).
# - Take **10-20 photos**, sharp and evenly lit, the whole board in each one.
# - Keep the board still while the shutter is open (motion blur moves corners).
#
# ## 3. Load a folder of photos
#
# `ph.read_photos` reads every image in a folder (grey levels, with Pillow) and checks they
# all have the same size. The worked example is OpenCV's `left01.jpg` ... `left14.jpg`.

# %%
if HAVE_DATA:
    photos = ph.read_photos(SAMPLES.paths[0].parent, glob="left*")
    print(f"{len(photos.names)} photos, {photos.image_size[0]} x {photos.image_size[1]} px: "
          f"{', '.join(photos.names[:4])}, ...")
    PATTERN, SQUARE = SAMPLES.pattern_size, SAMPLES.square_mm
else:
    photos = None
    print("OpenCV's sample photos are missing: set MY_FOLDER below to a folder of your own")

# %% [markdown]
# **Your own photos.** Put their folder here, with your board's pattern and measured square
# size (mm), and run the notebook again from here: everything below uses `photos`, `PATTERN`
# and `SQUARE`.

# %%
MY_FOLDER = None          # e.g. "~/Pictures/calibration"
MY_PATTERN, MY_SQUARE = (9, 6), 20.0
if MY_FOLDER is not None:
    photos = ph.read_photos(MY_FOLDER)
    PATTERN, SQUARE = MY_PATTERN, MY_SQUARE
    print(f"{len(photos.names)} of your photos loaded; skipped: {photos.skipped or 'none'}")

# %% [markdown]
# Or take them from the browser: choose files with the button, then run the cell after it.

# %% tags=["nbval-ignore-output"]
upload = widgets.FileUpload(accept="image/*", multiple=True, description="your photos")
upload

# %%
if upload.value:
    photos = ph.photos_from_upload(upload.value)
    PATTERN, SQUARE = MY_PATTERN, MY_SQUARE
    print(f"{len(photos.names)} uploaded photos")

# %% [markdown]
# ## 4. Find the board
#
# `ck.find_chessboard` extends notebook 09's saddle detector to photographs: it grows a grid
# from saddle points, checks that it is complete, smooth and alternates black and white, and
# refines each corner to sub-pixel accuracy. It returns the corners in OpenCV's order, or
# `None` when the whole board is not there. The first row is red, the first corner ringed.

# %%
if photos is not None:
    corners = ph.find_boards(photos.images, PATTERN)
    found = [c is not None for c in corners]
    print(f"board found in {sum(found)} of {len(found)} photos"
          + "".join(f"; not in {n}" for n, f in zip(photos.names, found, strict=True) if not f))
    cols = 5
    rows = -(-len(photos.names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(13, 2.1 * rows), layout="constrained")
    for ax in axes.flat[len(photos.names):]:
        ax.axis("off")
    for ax, name, image, c in zip(axes.flat, photos.names, photos.images, corners, strict=False):
        ck.plotting.draw_detection(ax, image, c, PATTERN, title=name)
    plt.show()
else:
    corners = None
    print("no photos: skipped")

# %% [markdown]
# ## 5. One view: a homography
#
# Put the board in its own plane, $Z = 0$. Then the third column of $R$ multiplies zero, and in
# OpenCV's frame (notebook 00)
#
# $$ s \begin{pmatrix} x \\ y \\ 1 \end{pmatrix} = K \,[r_1\; r_2\; r_3\; t]
#    \begin{pmatrix} X \\ Y \\ 0 \\ 1 \end{pmatrix}
#  = \underbrace{K\,[r_1\; r_2\; t]}_{H} \begin{pmatrix} X \\ Y \\ 1 \end{pmatrix}. $$
#
# $H$ is a $3 \times 3$ matrix known up to scale: eight unknowns. Eliminating $s$ as in
# eq. (30)-(33) gives two equations per corner, linear in the nine entries $h$ of $H$ (row
# after row): the projection matrix system of §3 with the $Z$ column gone. Four corners
# determine $H$; a 9 x 6 board gives 108 equations for 8 unknowns, solved by the SVD (§2.2.4).
#
# As in notebook 05, the raw numbers (board coordinates in mm, pixels up to 640, products of
# both) make columns of very different size. Hartley's normalisation fixes that: move each point
# set to its centroid and scale it to an RMS distance of $\sqrt 2$ (`ck.normalizing_transform`
# builds that similarity $T$), solve for $\tilde H$ in normalised coordinates, and undo:
# $H = T_{image}^{-1} \tilde H\, T_{board}$.
#
# **Exercise 1** (3 points). Write the normalised DLT.

# %% nbgrader={"grade": false, "grade_id": "nb10_homography_solution", "locked": false, "schema_version": 3, "solution": true}
def homography_student(board, image):
    """Homography H with (x, y, 1) ~ H (X, Y, 1), by the normalised DLT.

    Parameters
    ----------
    board : (N, 2) ndarray
        Board points (X, Y) in mm, N >= 4.
    image : (N, 2) ndarray
        Their pixels (x, y).

    Returns
    -------
    (3, 3) ndarray
        H, any nonzero scale.
    """
    ### BEGIN SOLUTION
    def apply(T, p):
        q = np.column_stack([p, np.ones(len(p))]) @ T.T
        return q[:, :2] / q[:, 2:]

    Tb, Ti = ck.normalizing_transform(board), ck.normalizing_transform(image)
    nb, ni = apply(Tb, board), apply(Ti, image)
    A = np.zeros((2 * len(nb), 9))
    for k, ((X, Y), (x, y)) in enumerate(zip(nb, ni, strict=True)):
        A[2 * k] = [X, Y, 1, 0, 0, 0, -x * X, -x * Y, -x]
        A[2 * k + 1] = [0, 0, 0, X, Y, 1, -y * X, -y * Y, -y]
    h = np.linalg.svd(A)[2][-1]
    return np.linalg.solve(Ti, h.reshape(3, 3) @ Tb)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb10_homography_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb10.check_homography(homography_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb10.check_homography(homography_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# calibkit's `planar.estimate_homography` does the same and then refines $H$ by minimising the
# distance in the image (the DLT minimises an algebraic error, like eq. (33)). On the first
# photo:

# %%
if corners is not None and corners[0] is not None:
    board = ck.board_points(PATTERN, SQUARE)
    H = planar.estimate_homography(board, corners[0])
    q = np.column_stack([board[:, :2], np.ones(len(board))]) @ H.T
    err = np.hypot(*(q[:, :2] / q[:, 2:] - corners[0]).T)
    print(f"{photos.names[0]}: the homography maps the board to its corners with an RMS of "
          f"{np.sqrt(np.mean(err**2)):.2f} px, worst {err.max():.2f} px")
else:
    print("no photos: skipped")

# %% [markdown]
# About a pixel, far above the corner noise: the lens bends the board's straight rows, and a
# homography maps lines to lines. Distortion will be the refinement's business (section 8).
#
# ## 6. All views: the intrinsics from $V b = 0$
#
# $r_1$ and $r_2$, the first two columns of a rotation, are orthonormal. With $h_1, h_2$ the
# first two columns of $H = K[r_1\; r_2\; t]$ (up to scale) that is $r_i = \lambda K^{-1} h_i$, so
#
# $$ h_1^T B h_2 = 0, \qquad h_1^T B h_1 = h_2^T B h_2, \qquad B = K^{-T} K^{-1}. $$
#
# $B$ is symmetric: six distinct entries $b = (B_{11}, B_{12}, B_{22}, B_{13}, B_{23}, B_{33})$,
# and each equation is linear in them. Write $h_i^T B h_j = v_{ij}^T b$; expanding the
# product, every mixed entry ($B_{12}$, $B_{13}$, $B_{23}$) appears twice, once for each order
# of the indices. Each view adds two rows, $v_{12}^T$ and $(v_{11} - v_{22})^T$, to a
# homogeneous system $V b = 0$ (§2.2.4 again). $b$ has five degrees of freedom, so three views
# in general position determine it. ($B$ is the *image of the absolute conic*: it depends on
# $K$ alone, not on where the camera is.)
#
# **Exercise 2** (3 points). Build $V$ from a stack of homographies.

# %% nbgrader={"grade": false, "grade_id": "nb10_v_solution", "locked": false, "schema_version": 3, "solution": true}
def intrinsic_system_student(homographies):
    """Zhang's system V b = 0 with b = (B11, B12, B22, B13, B23, B33).

    Parameters
    ----------
    homographies : (n, 3, 3) ndarray
        One homography per view, any scale.

    Returns
    -------
    (2 n, 6) ndarray
        Two rows per view, view after view: v12 (from h1^T B h2 = 0), then v11 - v22 (from
        h1^T B h1 = h2^T B h2), each a row of six coefficients of b. h_i is the i-th *column*
        of H. Another order of the rows, or another sign or scale of a row, has the same
        solution b and is accepted as well.
    """
    ### BEGIN SOLUTION
    def v(H, i, j):
        a, c = H[:, i], H[:, j]
        return np.array([a[0] * c[0], a[0] * c[1] + a[1] * c[0], a[1] * c[1],
                         a[2] * c[0] + a[0] * c[2], a[2] * c[1] + a[1] * c[2], a[2] * c[2]])

    return np.array([row for H in homographies
                     for row in (v(H, 0, 1), v(H, 0, 0) - v(H, 1, 1))])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb10_v_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb10.check_intrinsic_system(intrinsic_system_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb10.check_intrinsic_system(intrinsic_system_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# The unit solution $b$ is $B$ up to an unknown scale, of either sign. How do we get $K$ back?
# $K$ is upper triangular with $K_{33} = 1$ (with a skew $\gamma = K_{12}$ this time: Zhang
# allows one, the chapter's and OpenCV's cameras do not), so $K^{-1}$ is upper triangular too,
# and $B \propto K^{-T}K^{-1}$ is a product of a lower and an upper triangular factor. That is
# the shape of a Cholesky factorisation, which exists only for a positive definite matrix:
# think about what the sign of $b$ must be. Zhang also writes the answer out entry by entry
# (appendix B of his paper): $v_0$ first, then the scale, then $\alpha$, $\beta$, $\gamma$ and
# $u_0$. Either way works.
#
# **Exercise 3** (2 points). $K$ from $b$.

# %% nbgrader={"grade": false, "grade_id": "nb10_k_solution", "locked": false, "schema_version": 3, "solution": true}
def intrinsics_from_b_student(b):
    """K = [[alpha, gamma, u0], [0, beta, v0], [0, 0, 1]] from b = (B11, B12, B22, B13, B23, B33).

    Parameters
    ----------
    b : (6,) ndarray
        Any nonzero multiple of the entries of B = K^-T K^-1.

    Returns
    -------
    (3, 3) ndarray
    """
    ### BEGIN SOLUTION
    B11, B12, B22, B13, B23, B33 = b
    v0 = (B12 * B13 - B11 * B23) / (B11 * B22 - B12**2)
    lam = B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
    alpha = np.sqrt(lam / B11)
    beta = np.sqrt(lam * B11 / (B11 * B22 - B12**2))
    gamma = -B12 * alpha**2 * beta / lam
    u0 = gamma * v0 / beta - B13 * alpha**2 / lam
    return np.array([[alpha, gamma, u0], [0.0, beta, v0], [0.0, 0.0, 1.0]])
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb10_k_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb10.check_intrinsics_from_b(intrinsics_from_b_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb10.check_intrinsics_from_b(intrinsics_from_b_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# calibkit's `planar.closed_form_intrinsics` chains the two steps (in image coordinates centred
# and scaled by the image size, so that $V$ is well conditioned) and checks the singular values.
# On the sample photos:

# %%
if corners is not None:
    used = [i for i, c in enumerate(corners) if c is not None]
    board = ck.board_points(PATTERN, SQUARE)
    objs, imgs = [board] * len(used), [corners[i] for i in used]
    names = [photos.names[i] for i in used]
    Hs = np.array([planar.estimate_homography(board, c) for c in imgs])
    K0, s = planar.closed_form_intrinsics(Hs, photos.image_size)
    print("closed-form K (with Zhang's skew):")
    print(np.round(K0, 1))
    print("singular values of V / sigma_1:", np.round(s / s[0], 3))
else:
    print("no photos: skipped")

# %% [markdown]
# One singular value near zero (the solution), the next one well above it: the views pin $b$
# down. The closed form is within a few percent of the final answer below; it ignores
# distortion and minimises an algebraic error, so it is only the start.
#
# ### Why does this fail?
#
# Take views whose boards are all parallel: the board slides and turns *within its own plane*
# from one photo to the next, but never tilts differently.

# %%
K_demo = np.array([[800.0, 0, 320], [0, 790, 240], [0, 0, 1]])
tilt = np.array([0.4, 0.0, 0.0])
parallel = [(Rotation.from_rotvec(tilt) * Rotation.from_rotvec([0, 0, a])).as_rotvec()
            for a in (0.0, 0.6, 1.2, 1.8)]
spread = [(0.4, 0, 0), (0, 0.4, 0), (-0.3, -0.3, 0.2), (0.3, -0.3, -0.4)]
fig, ax = plt.subplots(figsize=(6, 3.5), layout="constrained")
for label, rotvecs in (("4 parallel boards", parallel), ("4 boards tilted differently", spread)):
    Hv = planar.views_homographies(K_demo, rotvecs)
    sv = planar.intrinsic_singular_values(Hv, (640, 480))
    ck.plotting.plot_singular_values(ax, sv, label=label, floor=1e-17)
    ratio = sv[4] / sv[0]
    print(f"{label}: sigma5/sigma1 = {'below 1e-9' if ratio < 1e-9 else f'{ratio:.2f}'}")
ax.legend()
plt.show()
try:
    planar.closed_form_intrinsics(planar.views_homographies(K_demo, parallel),
                                  (640, 480))
except ck.DegenerateConfigurationError as error:
    print(f"DegenerateConfigurationError: measured {error.quantity} below "
          f"{error.threshold:g}")

# %% [markdown]
# **Question (written, 2 points, marked by your instructor).** Why do parallel boards leave $V$
# with four (numerically) zero singular values instead of one? What would a fifth and sixth
# view of the same kind add, and what is the fix when you take the photos?

# %% [markdown] nbgrader={"grade": true, "grade_id": "nb10_parallel_answer", "locked": false, "points": 2, "schema_version": 3, "solution": true}
# **Model answer.** Two boards are parallel when their rotations differ only by a turn about
# the board's normal, $R' = R\,R_z(\theta)$. Then $r_1', r_2'$ are combinations of $r_1, r_2$:
# they span the same plane, and the pair of constraints "$K^{-1}h_1, K^{-1}h_2$ orthonormal up
# to scale" says the same thing about $B$ for both views (the orthonormality of one basis of a
# plane implies that of every rotated basis; translations change only $h_3$, which $V$ does not
# use). So every view contributes the same two independent rows, whatever their number: rank
# 2, and four of the six singular values vanish. $B$ is then known only on one plane's pair of
# directions, a 4-dimensional family of cameras fits all photos equally well, and in
# particular the focal length is not determined. More photos of the same kind add nothing; the
# fix is to tilt the board about *different* axes (20-45 degrees, left, right, up, down) so that
# at least three planes with different normals appear.

# %% [markdown]
# ## 7. Calibrate: closed form, then refinement
#
# `ck.calibrate_planar` runs the steps above, the extrinsics of every view from its homography
# ($r_1 = \lambda K^{-1}h_1$, $r_2 = \lambda K^{-1}h_2$, $r_3 = r_1 \times r_2$,
# $t = \lambda K^{-1} h_3$, then the nearest rotation, eq. (16)-(17)), and then refines
# *everything at once* as in notebook 07: $f_x, f_y, c_x, c_y$, the distortion terms you ask
# for, and six pose parameters per view, with an analytic Jacobian. That is the same minimum
# `cv2.calibrateCamera` reaches (the tests check it to 1e-6 in the RMS).

# %%
if corners is not None:
    models = {"pinhole (no distortion)": (), "radial k1, k2": ("k1", "k2"),
              "OpenCV's five (k1, k2, p1, p2, k3)": ("k1", "k2", "p1", "p2", "k3")}
    fits = {label: ck.calibrate_planar(objs, imgs, photos.image_size, distortion=d)
            for label, d in models.items()}
    for label, fit in fits.items():
        print(f"{label:<36} RMS {fit.rms:.3f} px   fx {fit.K[0, 0]:7.1f}  fy {fit.K[1, 1]:7.1f}"
              f"  cx {fit.K[0, 2]:6.1f}  cy {fit.K[1, 2]:6.1f}")
    result = fits["OpenCV's five (k1, k2, p1, p2, k3)"]
else:
    result = None
    print("no photos: skipped")

# %% [markdown]
# Distortion takes the RMS from 1.5 px to 0.2 px, the size of the corner noise.
# The five-term model buys little over $k_1, k_2$ here; section 11 asks whether it is worth its
# extra parameters.
#
# ## 8. Which views fit worst?
#
# The RMS of each view, as MATLAB's calibrator shows it. A view far above the others has a
# detection problem (a blurred photo, a corner caught on the wrong saddle) or a board that was
# not flat. Drop it and calibrate again:

# %%
if result is not None:
    fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
    ck.plotting.plot_view_rms(ax, result.view_rms, names, overall=result.rms)
    plt.show()
    worst = int(np.argmax(result.view_rms))
    keep = [i for i in range(len(imgs)) if i != worst]
    without = ck.calibrate_planar([objs[i] for i in keep], [imgs[i] for i in keep],
                                  photos.image_size)
    print(f"worst view {names[worst]} ({result.view_rms[worst]:.3f} px); without it: RMS "
          f"{without.rms:.3f} px, fx {without.K[0, 0]:.1f} (was {result.K[0, 0]:.1f}), "
          f"cx {without.K[0, 2]:.1f} (was {result.K[0, 2]:.1f})")
else:
    print("no photos: skipped")

# %% [markdown]
# Here no view stands out, and dropping the worst moves the intrinsics by less than their
# $3\sigma$ (section 10): keep it. With your own photos, look for a bar twice as tall as the
# rest.
#
# ## 9. Residuals over the frame, and coverage
#
# The residual vectors of every corner of every view, magnified. After a good fit they point
# every which way, with no pattern; a swirl or a radial pattern near the border means the
# distortion model is too simple there. The coverage map counts corners per cell of the frame:
# where it is empty the model is extrapolated.

# %%
if result is not None:
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2), layout="constrained")
    ck.plotting.plot_residual_vectors(axes[0], fits["pinhole (no distortion)"], imgs)
    axes[0].set_title("no distortion model: " + axes[0].get_title(), fontsize=9)
    ck.plotting.plot_residual_vectors(axes[1], result, imgs)
    axes[1].set_title("five-term model: " + axes[1].get_title(), fontsize=9)
    fig.colorbar(ck.plotting.plot_coverage(axes[2], imgs, photos.image_size), ax=axes[2],
                 shrink=0.8)
    plt.show()
else:
    print("no photos: skipped")

# %% [markdown]
# Without distortion the arrows form a radial pattern about the middle of the frame, outwards at
# the rim of the covered area and inwards between it and the centre: the pinhole camera has
# stretched its focal length to absorb what it can of the lens's radial distortion, and the
# rest is left over. With the distortion model they are noise. The coverage map shows the sample photos' weakness: the
# left edge and the corners of the frame hold no corner at all.
#
# ## 10. How certain: $\pm 3\sigma$ and projection uncertainty
#
# As in notebook 07, the covariance $\hat\sigma^2 (J^T J)^{-1}$ of all parameters comes from
# the Jacobian at the minimum, with $\hat\sigma^2 = \|r\|^2/(2N - p)$. It is what Bouguet's
# toolbox prints as $\pm 3\sigma$ (and what `cv2.calibrateCameraExtended` returns as standard
# deviations; the tests check they agree).

# %%
if result is not None:
    print(result.table(k=3, digits=4))
    k = result.intrinsic_names.index("k2")
    C = result.intrinsic_covariance
    print(f"\ncorrelation of k2 and k3: {C[k, k + 3] / np.sqrt(C[k, k] * C[k + 3, k + 3]):.2f}")
else:
    print("no photos: skipped")

# %% [markdown]
# $k_2$ and $k_3$ are uncertain by more than their own size: they trade off against each other
# (the correlation is close to $-1$). A parameter is not a measurement of the lens on its own;
# what matters is where the model sends a ray. The map propagates the intrinsics' covariance to
# the image: how far (1 $\sigma$, px) a fixed ray's image could move.

# %%
if result is not None:
    fig, ax = plt.subplots(figsize=(7, 4.8), layout="constrained")
    fig.colorbar(ck.plotting.plot_projection_uncertainty(ax, result), ax=ax, shrink=0.8)
    plt.show()
    sigma = planar.projection_uncertainty(result, [[320, 240], [20, 20]])
    print(f"centre of the frame: {sigma[0]:.2f} px; top-left corner: {sigma[1]:.1f} px")
else:
    print("no photos: skipped")

# %% [markdown]
# Half a pixel in the middle (mostly the uncertainty of $c_x, c_y$, which the poses partly
# absorb: mrcal's fuller analysis would count that), several pixels in the corners of the
# frame, where the coverage map was empty. Photos with the board in the corners would flatten
# this map.
#
# ## 11. Leave one view out
#
# A model with too many parameters fits its own data better and new data worse. Calibrate
# without each view in turn, fit only that view's pose with the intrinsics held, and measure
# its RMS: the *validation* error.

# %%
if result is not None:
    fig, ax = plt.subplots(figsize=(8, 3.2), layout="constrained")
    x = np.arange(len(imgs))
    for k, (label, d) in enumerate(models.items()):
        loo = planar.leave_one_out(objs, imgs, photos.image_size, distortion=d)
        ax.bar(x + (k - 1) * 0.27, loo, width=0.27, label=label)
        print(f"{label:<36} fit RMS {fits[label].rms:.3f} px, validation median "
              f"{np.median(loo):.3f} px")
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("validation RMS (px)")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    plt.show()
else:
    print("no photos: skipped")

# %% [markdown]
# Validation errors close to the fit's own RMS: neither distortion model overfits 13 views. The
# five-term model does not generalise better than $k_1, k_2$ here, so either is a sound choice;
# the pinhole model is a pixel off on every view.
#
# ## 12. Zhang's own data
#
# Zhang published five photos of his pattern (not a chessboard: 64 separate squares), the
# detected corners, and his result. His model has radial $k_1, k_2$ and a skew; we fit the same
# distortion (no skew, as OpenCV).

# %%
if HAVE_DATA:
    zhang = ck.calibrate_planar([ZHANG.model] * 5, list(ZHANG.image), ZHANG.image_size,
                                distortion=("k1", "k2"))
    pub = ZHANG.published
    print(f"{'':<8}{'calibkit':>12}{'Zhang':>12}")
    for name, ours, his in (("alpha", zhang.K[0, 0], pub["alpha"]),
                            ("beta", zhang.K[1, 1], pub["beta"]),
                            ("u0", zhang.K[0, 2], pub["u0"]), ("v0", zhang.K[1, 2], pub["v0"]),
                            ("k1", zhang.dist[0], pub["k1"]), ("k2", zhang.dist[1], pub["k2"])):
        print(f"{name:<8}{ours:>12.4f}{his:>12.4f}")
    print(f"RMS {zhang.rms:.3f} px; the skew Zhang found: {pub['gamma']:.3f} px")
else:
    print("Zhang's data are missing: skipped")

# %% [markdown]
# Within a third of a pixel of his focal lengths and centre, and within 0.001 of his
# distortion: the differences are below the $3\sigma$ of five views, and his skew of 0.2 px
# (an angle of 0.014 degrees between the pixel axes) accounts for part of them.
#
# ## 13. Use it: OpenCV, undistortion, a virtual cube
#
# `python -m calibkit calibrate PHOTOS_DIR --pattern 9x6 --square 30` does sections 3-10 from a
# terminal and writes `calibration.json` and an OpenCV YAML file; `cv2.FileStorage` reads the
# latter (rounded here for display):

# %%
if result is not None:
    print(ph.opencv_yaml(result, digits=4))
else:
    print("no photos: skipped")

# %% [markdown]
# Undistorting a photo: every pixel of the new image looks up where the calibrated lens would
# have put it (`planar.undistort_image`). The board's rows, bent by the lens, come out straight.

# %%
if result is not None:
    i = int(np.argmax([np.abs(c - np.array(photos.image_size) / 2).max() for c in imgs]))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), layout="constrained")
    straight = planar.undistort_image(photos.images[used[i]], result)
    for ax, image, title in ((axes[0], photos.images[used[i]], f"{names[i]} as taken"),
                             (axes[1], straight, "undistorted")):
        ax.imshow(image, cmap="gray")
        ax.set_title(title, fontsize=10)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.grid(False)
    ends = np.array(imgs[i])[[0, PATTERN[0] - 1]]
    axes[0].plot(*ends.T, "-", color=ck.plotting.COLORS["y"], lw=1)
    ab = planar.undistort_points(result, ends)
    axes[1].plot(result.K[0, 0] * ab[:, 0] + result.K[0, 2],
                 result.K[1, 1] * ab[:, 1] + result.K[1, 2], "-", color=ck.plotting.COLORS["y"],
                 lw=1)
    plt.show()
else:
    print("no photos: skipped")

# %% [markdown]
# The red line joins the two ends of the first row: on the photo the row bows away from it, on
# the undistorted image it lies on it.
#
# And the loop closes: each view's pose and the camera put a virtual 3-square cube on the board,
# standing on its first corner.

# %%
if result is not None:
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), layout="constrained")
    for ax, i in zip(axes, (0, len(imgs) // 2, len(imgs) - 1), strict=True):
        ck.plotting.draw_cube_on_board(ax, photos.images[used[i]], result.cameras[i],
                                       3 * SQUARE)
        ax.set_title(names[i], fontsize=10)
    plt.show()
else:
    print("no photos: skipped")

# %% [markdown]
# ## Summary
#
# - A plane seen once is a homography, $H = K[r_1\; r_2\; t]$: eight unknowns from a
#   homogeneous system like eq. (33), solved by SVD after Hartley's normalisation.
# - The orthonormality of $r_1, r_2$ gives two linear equations per view in the image of the
#   absolute conic $B = K^{-T}K^{-1}$; three views in general position determine it, and $K$
#   follows in closed form.
# - Parallel boards give the same two equations again and again: $V$ keeps rank 2 and the
#   singular values say so. Tilt the board about different axes.
# - The closed form is only a start: the joint refinement of the intrinsics, the distortion and
#   every pose (notebook 07's machinery) is the maximum-likelihood answer, the same one
#   OpenCV's `calibrateCamera` finds.
# - Judge a calibration by more than its RMS: per-view errors, residual patterns, coverage,
#   $\pm 3\sigma$, projection uncertainty over the frame, and validation on views it did not
#   see.
