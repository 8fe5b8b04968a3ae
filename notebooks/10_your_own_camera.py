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
# (`calibkit.beyond.datasets` finds them in `../shared/data` or where `CALIBKIT_DATA` points). Without
# them the notebook still runs: the sections that need them say so, and your own photos work
# all the same.

# %% [markdown]
# > **Notation in this notebook.** This notebook follows Zhang and OpenCV, not the chapter, so
# > several symbols change meaning; the bridge below shows that the cameras are the same.
# >
# > | symbol | here (Zhang, OpenCV) | in the chapter and notebooks 00-09 |
# > |---|---|---|
# > | $K$ | $\begin{pmatrix} f_x & \gamma & c_x \\ 0 & f_y & c_y \\ 0 & 0 & 1 \end{pmatrix}$, with $+f$ | 05: $M = K_{ch}[R \mid T]$ with $K_{ch} = \begin{pmatrix} -f_x & 0 & o_x \\ 0 & -f_y & o_y \\ 0 & 0 & 1 \end{pmatrix}$ |
# > | $\alpha, \beta$ | Zhang's names for $f_x, f_y$ (exercise 3, section 12) | $\alpha$ is the aspect ratio $f_x/f_y$; $\alpha, \beta, \gamma$ the rotation angles in 00 |
# > | $\gamma$ | Zhang's skew, $K_{12}$ | 02-03: the unknown scale of $\bar v$ (eq. 5, 20) |
# > | $c_x, c_y$ = $u_0, v_0$ | the principal point (OpenCV, Zhang) | $o_x, o_y$, the image centre |
# > | $(x, y)$, $(u, v)$ | pixels (OpenCV, Zhang) | $(x_{im}, y_{im})$ |
# > | $R, t$ | OpenCV's camera frame ($X$ right, $Y$ down) | $R, T$ with $X$ left, $Y$ up: $R_{cv} = DR$, $t_{cv} = DT$ (00, section 6) |
# > | $r_1, r_2, r_3$ | the *columns* of $R$ | 03: $R_1, R_2, R_3$ are its *rows* |
# > | $\lambda$ | Zhang's scale factors: of $[r_1\ r_2\ t] = \lambda K^{-1}H$ (section 7) and of $B$ in his appendix | 07: $\lambda$ is the damping of Levenberg-Marquardt |
# > | $s$ | the unknown scale in $s\,(x, y, 1)^T = K[R \mid t]\,(X, Y, Z, 1)^T$ | 03: the sign of §2.4.3; 05: the scale of $\hat M = sM$; 00: $s_x, s_y$ the pixel size |
# > | $H$, $h_i$ | a view's homography and its columns | |
# > | $B$, $b$, $V$ | $B = K^{-T}K^{-1}$, its six entries, the system $V b = 0$ | |
# > | $k_1, k_2, k_3, p_1, p_2$ | OpenCV's distortion terms | 07-08: $k_1$ radial; Tsai's $\kappa_1$ |
# >
# > The sign rules of this method (the sign of $b$, and of $\lambda$ from $t_z > 0$) are in
# > notebook 00's [Signs in one page](00_camera_model.ipynb#signs-in-one-page).

# %%
# %matplotlib inline
import tempfile
from pathlib import Path

import cv2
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
# **From the chapter's $-f$ to OpenCV's $+f$.** Eq. (31) is $M = K_{ch}[R \mid T]$ with the
# minus signs inside $K_{ch}$. Since $K_{ch} = K\,D$ with $D = \mathrm{diag}(-1, -1, 1)$ and
# $D^2 = I$, the same matrix is $M = K\,D\,[R \mid T] = K\,[R_{cv} \mid t_{cv}]$: OpenCV's $K$
# with $+f$, and the camera frame turned by a half turn about the optical axis. The chapter's
# camera, checked:

# %%
chapter = ck.chapter_camera()
K_ch = np.array([[-chapter.fx, 0, chapter.ox], [0, -chapter.fy, chapter.oy], [0, 0, 1]])
K_cv, R_cv, t_cv = chapter.to_opencv()
print("eq. (31) = K_ch [R | T]:", np.allclose(chapter.projection_matrix(),
                                             K_ch @ np.column_stack([chapter.R, chapter.T])))
print("K_ch = K D:", np.allclose(K_ch, K_cv @ np.diag([-1.0, -1.0, 1.0])))
print("eq. (31) = K [R_cv | t_cv]:", np.allclose(chapter.projection_matrix(),
                                                K_cv @ np.column_stack([R_cv, t_cv])))

# %% [markdown]
# ## 1. Print a board
#
# `ck.chessboard_pattern` writes a one-page PDF: the board, and a 100 mm ruler beside it. Print
# it at **100 % (no "fit to page")**, measure the ruler and a row of squares with a real ruler,
# and use the *measured* square size, **in both directions**. A printer that scales the page
# by 2 % in both directions scales every translation by 2 % and leaves the intrinsics alone (a
# uniformly larger board farther away gives the same photos). One that stretches only one
# direction (paper feed is a common culprit) makes the squares rectangles: the board model is
# then wrong, and no camera fits it exactly, so the intrinsics absorb part of the error. Glue the print on something flat and stiff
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
# ## 3. Your photos, or the sample photos
#
# First the board: its **inner** corners, columns x rows (a board of 10 x 7 squares is 9 x 6),
# and the side of a square as you measured it on the print, in mm.

# %%
MY_PATTERN = (9, 6)       # inner corners (columns, rows) of YOUR board
MY_SQUARE = 20.0          # side of one square of YOUR print, mm (measured)

# %% [markdown]
# Then where the photos come from: `PHOTOS_FROM` is `"folder"`, `"upload"` or `"samples"`.
#
# - `"folder"` (the way for more than a few photos): in JupyterLab's file browser (left bar)
#   make a new folder beside this notebook, named as `MY_FOLDER` below, and drag your photos
#   into it. The file browser sends big files in pieces, so a whole set of phone photos goes
#   through.
# - `"upload"`: the button below, for two or three photos. It sends everything in one message,
#   and a message of more than about 10 MB (three 12 MP photos) is dropped on the way: the
#   button then shows (0) and nothing arrives.
# - `"samples"`: OpenCV's sample photos `left01.jpg` ... `left14.jpg` (13 views of a 9 x 6
#   board, 30 mm squares), the worked example of this notebook. Every result below says which
#   photos it came from.

# %% tags=["nbval-ignore-output"]
PHOTOS_FROM = "samples"   # "folder", "upload" or "samples"
MY_FOLDER = "my_photos"   # for "folder": beside this notebook, or any path
UPLOAD_LIMIT_MB = 10      # what the upload button carries at most, in all
upload = widgets.FileUpload(accept="image/*", multiple=True, description="your photos")
upload

# %% [markdown]
# After choosing files with the button (if you use it), run the next cell: it reads the photos
# from where `PHOTOS_FROM` says, and only from there.

# %%
def choose_photos(source):
    """(photos, pattern, square, where) from the chosen source; photos None if none arrived."""
    if source == "samples":
        if not HAVE_DATA:
            print("OpenCV's sample photos are not on this computer: choose 'folder' or 'upload'")
            return None, MY_PATTERN, MY_SQUARE, "no photos"
        folder = SAMPLES.paths[0].parent
        found = ph.read_photos(folder, glob="left*")
        return found, SAMPLES.pattern_size, SAMPLES.square_mm, "OpenCV's sample photos"
    if source == "upload":
        files = list(upload.value)
        size_mb = sum(len(f["content"]) for f in files) / 1e6
        print(f"{len(files)} file(s) arrived through the upload button, {size_mb:.1f} MB in all")
        if not files:
            print(f"Nothing arrived. If you chose photos and the button shows (0), they were "
                  f"more than the button carries (about {UPLOAD_LIMIT_MB} MB in all): put them "
                  f"in the folder {MY_FOLDER!r} with JupyterLab's file browser and set "
                  f"PHOTOS_FROM = 'folder'")
            return None, MY_PATTERN, MY_SQUARE, "no photos"
        return ph.photos_from_upload(files), MY_PATTERN, MY_SQUARE, "your uploaded photos"
    if source == "folder":
        folder = Path(MY_FOLDER).expanduser()
        if not folder.is_dir():
            print(f"There is no folder {str(folder)!r} here ({Path.cwd()}): make it with "
                  f"JupyterLab's file browser (New Folder), drag your photos into it and run "
                  f"this cell again")
            return None, MY_PATTERN, MY_SQUARE, "no photos"
        files = [f for f in folder.iterdir() if f.suffix.lower() in ph.IMAGE_SUFFIXES]
        print(f"{len(files)} photo(s) in {folder}, "
              f"{sum(f.stat().st_size for f in files) / 1e6:.1f} MB in all")
        return ph.read_photos(folder), MY_PATTERN, MY_SQUARE, f"your photos in {folder}"
    raise ValueError(f"PHOTOS_FROM must be 'folder', 'upload' or 'samples'; got {source!r}")


try:
    photos, PATTERN, SQUARE, FROM = choose_photos(PHOTOS_FROM)
except ValueError as error:           # no images in the folder, sizes that differ, ...
    print(f"The photos could not be used: {error}")
    photos, PATTERN, SQUARE, FROM = None, MY_PATTERN, MY_SQUARE, "no photos"
if photos is not None:
    FROM = f"{FROM} ({len(photos.names)} photos, {photos.image_size[0]} x " \
           f"{photos.image_size[1]} px)"
    print(f"using {FROM}: {', '.join(photos.names[:4])}{', ...' if len(photos.names) > 4 else ''}")
    print(f"board: {PATTERN[0]} x {PATTERN[1]} inner corners, {SQUARE:g} mm squares")
    for name, reason in photos.skipped.items():
        print(f"  skipped {name}: {reason}")
else:
    print("no photos: the calibration cells below will say so and skip")

# %% [markdown]
# ## 4. Find the board
#
# `ck.find_chessboard` extends notebook 09's saddle detector to photographs: it grows a grid
# from saddle points, checks that it is complete, smooth and alternates black and white, and
# refines each corner to sub-pixel accuracy. It returns the corners in OpenCV's order, or
# `None` when the whole board is not there. The first row is red, the first corner ringed.

# %%
corners = None
if photos is not None:
    found_corners = ph.find_boards(photos.images, PATTERN)
    found = [c is not None for c in found_corners]
    print(f"{FROM}: board found in {sum(found)} of {len(found)} photos"
          + "".join(f"; not in {n}" for n, f in zip(photos.names, found, strict=True) if not f))
    cols = 5
    rows = -(-len(photos.names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(13, 2.1 * rows), layout="constrained",
                             squeeze=False)
    for ax in axes.flat[len(photos.names):]:
        ax.axis("off")
    for ax, name, image, c in zip(axes.flat, photos.names, photos.images, found_corners,
                                  strict=False):
        ck.plotting.draw_detection(ax, image, c, PATTERN, title=name)
    plt.show()
    if sum(found) < planar.MIN_VIEWS:
        try:                       # the command's own message, with its hint about the pattern
            ph.calibrate_photos(photos.names, found_corners, PATTERN, SQUARE, photos.image_size,
                                pattern_name="MY_PATTERN")
        except ck.CalibrationError as error:
            print(f"The calibration stops here: {error}")
    else:
        corners = found_corners
else:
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
# homography maps lines to lines. Distortion will be the refinement's business (section 7).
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

# %% [markdown]
# > **Before you use Zhang's appendix B:** its formula for $u_0$ has a widely reported typo.
# > The printed version divides $\gamma v_0$ by $\alpha$; it must be divided by $\beta$. Derive
# > that line yourself (or use the Cholesky route); the check's skewed case catches the typo.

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
# **$K$ from $b$, written out** (Zhang's appendix B, with the $u_0$ line corrected). With $b$
# scaled so that $B = \mu K^{-T}K^{-1}$ for some $\mu > 0$ (flip the sign of $b$ if
# $B_{11} < 0$):
#
# $$v_0 = \frac{B_{12}B_{13} - B_{11}B_{23}}{B_{11}B_{22} - B_{12}^2}, \qquad
# \mu = B_{33} - \frac{B_{13}^2 + v_0\,(B_{12}B_{13} - B_{11}B_{23})}{B_{11}},$$
#
# $$\alpha = \sqrt{\mu / B_{11}}, \qquad
# \beta = \sqrt{\frac{\mu B_{11}}{B_{11}B_{22} - B_{12}^2}}, \qquad
# \gamma = -\frac{B_{12}\,\alpha^2\beta}{\mu}, \qquad
# u_0 = \frac{\gamma v_0}{\beta} - \frac{B_{13}\,\alpha^2}{\mu}.$$
#
# (Zhang calls the scale $\lambda$; we write $\mu$ to keep $\lambda$ for the scale of the
# extrinsics in section 7.) The typo matters only when there is a skew: with $\gamma = 0$ the
# first term of $u_0$ vanishes either way, which is why it survives tests on skew-free cameras.
# A negative $\mu$ means $B$ is not positive definite: the views do not determine a camera.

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
#
# **Predict first.** Each view adds two rows to $V$, so four views give eight rows for six
# unknowns. With four *parallel* boards, what rank will $V$ have, that is, how many of its six
# singular values will be (numerically) zero? And with four boards tilted in different
# directions? Write your two numbers down, then run the cell.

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
# <details><summary>Answer</summary>
#
# Parallel boards: rank 2, four singular values at rounding level (the plot's floor), however
# many views there are, and the closed form refuses them. Boards tilted differently: rank 5,
# one zero singular value whose vector is the solution $b$ ($\sigma_5/\sigma_1 = 0.07$
# above). The written question below asks why.
# </details>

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
# directions: the null space of $V$ is 4-dimensional; since $b$ counts only up to scale, that
# leaves a 3-parameter family of $K$ that fits all photos equally well, and in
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
# for, and six pose parameters per view, with an analytic Jacobian.
#
# **Predict first.** Without a distortion model the best pinhole camera fits the corners with
# an RMS of about 1.5 px (you will see the exact value). How far will OpenCV's five
# distortion terms bring it down: to half, to a tenth, or to the corner noise itself? And will
# $f_x$ move?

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
    print(f"(from {FROM})")
else:
    result = None
    print("no photos: skipped")

# %% [markdown]
# <details><summary>Answer</summary>
#
# From 1.548 px to 0.192 px, eight times less, and $f_x$ drops by 21 px (554.1 to 532.8): the
# pinhole model had stretched its focal length to absorb part of the barrel distortion. The
# RMS here is per corner, of the distance in the image; section 10 turns it into the noise per
# coordinate that the course compares with corner detectors (notebook 07's convention box).
# The five-term model buys little over $k_1, k_2$ (0.192 against 0.200 px); section 11 asks
# whether it is worth its extra parameters.
# </details>
#
# The same photos through `cv2.calibrateCamera`, with its default model (the same five terms):

# %%
if result is not None:
    rms_cv, K_cv, dist_cv, _, _ = cv2.calibrateCamera(
        [o.astype(np.float32) for o in objs], [c.astype(np.float32) for c in imgs],
        photos.image_size, None, None)
    print(f"OpenCV:   RMS {rms_cv:.3f} px, fx {K_cv[0, 0]:.1f}, fy {K_cv[1, 1]:.1f}, "
          f"cx {K_cv[0, 2]:.1f}, cy {K_cv[1, 2]:.1f}")
    print(f"calibkit: RMS {result.rms:.3f} px, fx {result.K[0, 0]:.1f}, fy {result.K[1, 1]:.1f}, "
          f"cx {result.K[0, 2]:.1f}, cy {result.K[1, 2]:.1f}")
else:
    print("no photos: skipped")

# %% [markdown]
# **The sign and size of $\lambda$.** $[r_1\; r_2\; t] = \lambda K^{-1} H$ fixes $\lambda$ only
# up to sign, and $H$ comes out of the SVD with either sign. Here a sign rule is safe: the
# world origin is the board's first corner, a point the camera sees, so it lies in front of the
# camera and $t_z > 0$ decides (notebook 00, [Signs in one page](00_camera_model.ipynb#signs-in-one-page);
# for the cube of notebook 05 the same rule was not safe). Its size should make $r_1$ *and*
# $r_2$ unit vectors, but with noise (and distortion) $\|K^{-1}h_1\|$ and $\|K^{-1}h_2\|$
# differ: taking $\lambda$ from $h_1$ alone, as Zhang does, leaves $r_2$ a little too long or
# short, which the nearest rotation (eq. 16-17) and then the refinement absorb. On the sample
# photos, with the closed-form $K$:

# %%
if corners is not None:
    Kinv = np.linalg.inv(K0)
    ratios, flipped, depths = [], 0, []
    for H in Hs:
        a1, a2 = np.linalg.norm(Kinv @ H[:, 0]), np.linalg.norm(Kinv @ H[:, 1])
        t = Kinv @ H[:, 2] / a1                     # lambda = +1/|K^-1 h1| ...
        if t[2] < 0:                                # ... unless that puts the board behind
            t, flipped = -t, flipped + 1
        ratios.append(a2 / a1)
        depths.append(t[2])
    print(f"lambda from h1 / lambda from h2: {min(ratios):.4f} to {max(ratios):.4f} over "
          f"{len(Hs)} views")
    print(f"t_z > 0 flipped the sign of lambda for {flipped} of {len(Hs)} homographies; "
          f"t_z then from {min(depths):.0f} to {max(depths):.0f} mm")
else:
    print("no photos: skipped")

# %% [markdown]
# The two scales differ by up to 5 % (0.9531 to 1.0521): more than the corner noise alone
# would do, because the closed-form $K$ ignores distortion. calibkit's homographies come with
# a sign that already puts every board in front (no flip was needed), but the rule is there
# for any $H$, and the boards lie 268 to 535 mm from the camera, all in front.

#
# ## 8. Which views fit worst?
#
# The RMS of each view, as MATLAB's calibrator shows it. A view far above the others has a
# detection problem (a blurred photo, a corner caught on the wrong saddle) or a board that was
# not flat. Drop it and calibrate again:

# %%
if result is not None:
    rejected = {n: "board not found" for n, c in zip(photos.names, corners, strict=True)
                if c is None}
    rejected.update(photos.skipped)
    fig, ax = plt.subplots(figsize=(8, 3.4), layout="constrained")
    ck.plotting.plot_view_rms(ax, result.view_rms, names, overall=result.rms, rejected=rejected)
    ax.set_title(f"{FROM}: " + ax.get_title(), fontsize=10)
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
                 shrink=0.8, label="corners per cell")
    fig.suptitle(FROM, fontsize=10)
    plt.show()
else:
    print("no photos: skipped")

# %% [markdown]
# Mind the scales: each panel magnifies its arrows until the longest is 40 px long, so the two
# use different magnifications, given in their titles and here:

# %%
if result is not None:
    for label, fit in (("no distortion", fits["pinhole (no distortion)"]), ("five-term", result)):
        largest = np.abs(np.concatenate(fit.residuals)).max()
        print(f"{label:<14} largest residual component {largest:.2f} px: arrows x "
              f"{40 / largest:.0f}")
else:
    print("no photos: skipped")

# %% [markdown]
# Two more ways to read the same residuals: their histogram against the normal distribution of
# the noise the fit estimated ($\hat\sigma$ per coordinate), and their length against the
# distance from the principal point (a model too simple for the lens leaves its error at the
# edge).

# %%
if result is not None:
    fig, axes = plt.subplots(1, 2, figsize=(13, 3.8), layout="constrained")
    ck.plotting.plot_residual_histogram(axes[0], result)
    ck.plotting.plot_residual_radius(axes[1], result, imgs)
    fig.suptitle(FROM, fontsize=10)
    plt.show()
    res = np.concatenate(result.residuals)
    print(f"sigma estimated {result.sigma:.3f} px; {np.sum(np.abs(res) > 3 * result.sigma)} of "
          f"{res.size} residual coordinates beyond 3 sigma (a normal distribution: "
          f"{0.0027 * res.size:.1f})")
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
# deviations). The table's last line gives $\hat\sigma$, the noise *per coordinate*: about
# $1/\sqrt 2$ of the per-corner RMS of section 7, less a little for the parameters fitted.

# %%
if result is not None:
    print(f"{FROM}:")
    print(result.table(k=3, digits=4))
    k = result.intrinsic_names.index("k2")
    C = result.intrinsic_covariance
    print(f"\ncorrelation of k2 and k3: {C[k, k + 3] / np.sqrt(C[k, k] * C[k + 3, k + 3]):.2f}")
    undetermined = ph.undetermined_terms(result)
    for term, why in undetermined.items():
        print(f"warning: {term} is not determined by these views: {why}")
    print(ph.fix_advice(result, undetermined) or "every term is determined by these views")
    fig, ax = plt.subplots(figsize=(6.5, 5.2), layout="constrained")
    fig.colorbar(ck.plotting.plot_correlation(ax, result, undetermined), ax=ax, shrink=0.8)
    plt.show()
else:
    print("no photos: skipped")

# %% [markdown]
# $k_2$ and $k_3$ are uncertain by more than their own size: they trade off against each other
# (the correlation is close to $-1$). A parameter is not a measurement of the lens on its own;
# what matters is where the model sends a ray. The map answers that the way mrcal does: take the
# point the camera sees at a pixel (at infinity here), tie it to the boards through their poses,
# and ask how far (1 $\sigma$, worst direction, px) its image moves when another calibration,
# from other noise, moves the intrinsics *and* re-fits the poses. The covariance of every
# parameter, poses included, carries that re-fit. On the right, for comparison, the poses held:
# the intrinsics' covariance alone.

# %%
if result is not None:
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.8), layout="constrained")
    for ax, held in zip(axes, (False, True), strict=True):
        fig.colorbar(ck.plotting.plot_projection_uncertainty(ax, result, fixed_poses=held),
                     ax=ax, shrink=0.8)
    fig.suptitle(FROM, fontsize=10)
    plt.show()
    w, h = photos.image_size
    where = {"centre": (w / 2, h / 2), "top-left": (0, 0), "top-right": (w - 1, 0),
             "bottom-left": (0, h - 1), "bottom-right": (w - 1, h - 1)}
    for label, held in (("tied to the boards (mrcal)", False), ("poses held", True)):
        sigma = planar.projection_uncertainty(result, list(where.values()), fixed_poses=held)
        print(f"{label:<27}" + ", ".join(f"{n} {v:.2f} px" for n, v in zip(where, sigma,
                                                                             strict=True)))
else:
    print("no photos: skipped")

# %% [markdown]
# With the poses held, half a pixel in the middle: mostly the uncertainty of $c_x, c_y$. Tied to
# the boards, a seventh of a pixel: a shift of the centre that a turn of every pose undoes moves
# the point with the boards, and no world point lands elsewhere. In the corners of the frame,
# where the coverage map was empty, both say about 5 to 12 px: there the distortion model is a
# guess.
# Photos with the board in the corners would flatten this map.
#
# Where the calibration put the boards (as MATLAB's "show extrinsics" does), and what the lens
# does to the image: how far the distortion moves each point from where a pinhole camera with
# the same $K$ would put it.

# %%
if result is not None:
    fig = plt.figure(figsize=(14, 5), layout="constrained")
    ck.plotting.plot_board_poses(fig.add_subplot(1, 2, 1, projection="3d"), result, board)
    ax = fig.add_subplot(1, 2, 2)
    fig.colorbar(ck.plotting.plot_distortion(ax, result), ax=ax, shrink=0.8,
                 label="displacement (px)")
    fig.suptitle(FROM, fontsize=10)
    plt.show()
else:
    print("no photos: skipped")
#
# ## 11. Leave one view out
#
# A model with too many parameters fits its own data better and new data worse. Calibrate
# without each view in turn, fit only that view's pose with the intrinsics held, and measure
# its RMS: the *validation* error.
#
# **Predict first.** Which of the three models will have the lowest validation error: the
# five-term model, which fits best, or $k_1, k_2$ with three parameters fewer? And will the
# pinhole model's validation error be above or below its fit RMS of 1.548 px?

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
# <details><summary>Answer</summary>
#
# Validation medians of 0.194 px (five terms) and 0.200 px ($k_1, k_2$), each close to its own
# fit RMS: neither distortion model overfits 13 views, and the extra terms gain a hundredth of a
# pixel, so either is a sound choice. The pinhole model's validation median, 1.451 px, is not
# above its fit RMS, but a median over views is not an RMS over all corners (the views with
# most of the frame's rim, where distortion is largest, lie above it); what matters is that the
# pinhole camera stays more than a pixel off, seven times the distortion models' error.
# </details>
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
# Within 0.3 px of his focal lengths and 0.22 px of his centre, and within 0.001 of his
# distortion terms. The models differ (his has a skew of 0.204 px, ours none), so the last
# tenths of a pixel are not expected to agree.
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
#
# ### The methods of the course side by side
#
# | method | unknowns | minimal data | critical configurations (no unique answer) |
# |---|---|---|---|
# | direct method, §2.3-2.4 (02-03) | 8 entries of $\bar v$ (7 up to scale), then $T_z$ and $f_x$; the centre is given | 7 non-coplanar points | all points on a plane (rank 5, notebook 02); a wrong centre biases everything (03, section 8) |
# | vanishing points, §2.5 (04) | $o_x, o_y$, then $f_x$; $\alpha$ is given | 3 vanishing points of mutually orthogonal directions, 2 lines each | a family of lines parallel to the image plane (vanishing point at infinity, e.g. a level camera); an unknown $\alpha$ (Question 1.3) |
# | projection matrix, §3 (05) | 11 (the 12 entries of $M$ up to scale): 10 camera parameters and a skew | 6 points (5½ in principle), not all on a plane | all points on a plane; points on a twisted cubic through the camera centre (Hartley and Zisserman, §7.1) |
# | Zhang's planar method (10) | 5 intrinsics (4 without skew), 6 per view, plus distortion | 3 views of a plane (2 without skew), 4 points each | boards that are all parallel (rank 2, section 6), which includes views that differ by a pure translation |
#
# ### Self-check
#
# 1. A board seen in one photo gives a homography with 8 degrees of freedom; the pose takes 6.
#    How many constraints on $K$ does one view give, and how many views do you need?
#    <details><summary>Answer</summary>8 - 6 = 2 per view ($r_1 \perp r_2$, $|r_1| = |r_2|$).
#    $b$ has 5 degrees of freedom, so 3 views in general position (2 if the skew is fixed to
#    0).</details>
# 2. Your solution of $V b = 0$ has $B_{11} < 0$. Is it wrong?
#    <details><summary>Answer</summary>No: the SVD's null vector has an arbitrary sign. Flip
#    $b$ so that $B$ is positive definite before taking square roots; if it is still not
#    positive definite, the views do not determine a camera.</details>
# 3. Your $K$ from $b$ matches the truth on every test camera without skew but not on one with
#    a 2 px skew; only $u_0$ is off. What happened?
#    <details><summary>Answer</summary>The $u_0$ formula with $\gamma v_0/\alpha$ (the typo in
#    Zhang's appendix) instead of $\gamma v_0/\beta$: the two agree whenever $\gamma = 0$.</details>
# 4. OpenCV reports $c_x = 342.6$ for these photos. What are the chapter's $o_x$ and the
#    entries of its $K_{ch}$?
#    <details><summary>Answer</summary>$o_x = c_x = 342.6$: the centre is the same number in
#    both models. $K_{ch}$ has $-f_x$ and $-f_y$ on its diagonal; the rotation and
#    translation differ by $D$.</details>
# 5. Your calibration has an RMS of 0.19 px. Is the camera known to 0.19 px everywhere in the
#    image?
#    <details><summary>Answer</summary>No: the RMS measures the fit at the corners you gave it.
#    Where no corner fell (the coverage map's empty cells) the model is extrapolated; the
#    uncertainty map of section 10 shows several pixels in the frame's corners.</details>
#
# ### Common mistakes (the grader names each)
#
# - The DLT on raw pixels and millimetres (badly conditioned); rows of $A$ in the wrong order;
#   $H$ returned for the normalised points without undoing $T$.
# - $v_{ij}$ without the doubled mixed terms, or with the indices of $h$ swapped (rows for
#   columns).
# - $K$ from $b$ without fixing the sign of $b$ first; the $u_0$ typo; $\alpha$ and $\beta$ swapped.
# - In the photos: parallel boards, a board that never reaches the frame's corners, autofocus
#   left on, a printed square size taken from the PDF instead of measured.
#
# **What comes next.** This is the end of the course's path from the chapter to your own
# camera. From here: calibrate two cameras together (stereo calibration, OpenCV's
# `stereoCalibrate`, and rectification), a camera on a robot (hand-eye calibration), or a lens
# that needs more than five terms (fisheye models, mrcal's splined models and its fuller
# uncertainty analysis).
#
# ## References
#
# - The chapter: *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`),
#   §2.2.4 (the SVD of a homogeneous system) and §4.1 (the guidelines).
# - Z. Zhang, "A flexible new technique for camera calibration", *IEEE PAMI* 22(11), 2000, and
#   its technical report MSR-TR-98-71 (appendix B: $K$ from $b$; mind the $u_0$ line).
# - E. Trucco and A. Verri, *Introductory Techniques for 3-D Computer Vision*, 1998, ch. 6.
# - R. Y. Tsai, "A versatile camera calibration technique ...", *IEEE J. Robotics and
#   Automation* 3(4), 1987.
# - R. I. Hartley, "In defense of the eight-point algorithm", *IEEE PAMI* 19(6), 1997.
# - J. Heikkilä and O. Silvén, "A four-step camera calibration procedure with implicit image
#   correction", *CVPR* 1997 (the distortion model OpenCV uses).
# - R. Hartley and A. Zisserman, *Multiple View Geometry in Computer Vision*, 2nd ed., 2004,
#   ch. 7 (computing $P$, degenerate configurations) and 8 (the image of the absolute conic).
# - J.-Y. Bouguet, *Camera Calibration Toolbox for Matlab*, Caltech (the $\pm 3\sigma$ output).
# - OpenCV, `calib3d`: `calibrateCamera`, `calibrateCameraExtended`, `findChessboardCorners`.
#
# **Further research (leaves the chapter).** Build a right-angle target from two boards glued
# at 90° (two printed boards on the inside faces of a box lid) and photograph it once. Calibrate
# that single photo with the projection matrix method of notebook 05 (the two planes make it
# non-coplanar), then with Zhang's method on ten photos of one of the boards, and compare $K$
# and the uncertainty of each. Then reproduce Zhang's noise study (his section 5.1): error in
# $f_x$ and $c_x$ against the corner noise from 0.1 to 1.5 px, for 3 to 15 views.
