# %% [markdown]
# # 09 — From pixels to control points
#
# Every notebook so far has cheated in one place. The image points came straight out of
# eq. (1): we *computed* where the control points land and handed those numbers to the
# calibration. A real camera gives us pixels, and somebody has to find the control points in
# them. The chapter lists this as the second design question of a calibration (§1.1): how do
# we extract the image correspondences, and how accurately? Its answer is short — corner
# detection and line fitting, hand-picked starting points, sub-pixel refinement — and this
# notebook builds each piece and measures it.
#
# **You will learn to**
#
# - render the virtual cube into a grey-level image, with anti-aliasing, blur and sensor noise,
#   so that the true position of every corner is known exactly;
# - find chessboard corners with a saddle detector, and locate them to a small fraction of a
#   pixel by fitting a quadratic surface;
# - tell which detected corner is which control point, starting from a few picked by hand,
#   and report what does not pair instead of forcing it;
# - fit the board's edge lines for the vanishing points of §2.5;
# - follow an error from the pixels to the focal length: how many hundredths of a pixel of
#   corner error cost how much of $f_x$.
#
# **You need** notebook 00 (the cube and the chapter's camera), notebook 04 (vanishing points)
# and notebook 05 (the projection matrix method, `ck.calibrate_projection`).

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $(x, y)$ | pixel coordinates in the rendered image, origin top-left, $y$ down | 00: $(x, y)$ is the image plane in mm, $(x_{im}, y_{im})$ the pixels |
# > | point / corner $k$ | control point number $k$ counted **from 0**, as Python indexes `cube.points[k]` | the chapter numbers its points from 1: its $X_1$ is our point 0 |
# > | blur | the standard deviation of the Gaussian blur, px | |
# > | noise | the standard deviation of the added grey-level noise (0-255 scale) | 06-07: the noise is in pixels of position |
# > | corner RMS | per corner, $\sqrt{\mathrm{mean}\,\|e_k\|^2}$ of the 2D error $e_k$ | per coordinate it is $1/\sqrt 2$ of that |
# > | $v_1, v_2, v_3$ | vanishing points, as in notebook 04 | |

# %%
# %matplotlib inline
import cv2
import ipywidgets as widgets
import matplotlib.pyplot as plt
import numpy as np

import calibkit as ck
from calibkit.beyond.features import (
    corner_error_experiment,
    detect_corners,
    fit_edge_lines,
    match_corners,
    match_nearest,
    parabola_peak,
    project_with_matrix,
    refine_corners,
    saddle_response,
)
from calibkit.beyond.render import LEVELS, degrade, render_target, visible_faces

ck.plotting.use_style()
np.set_printoptions(precision=3, suppress=True)

camera, cube = ck.chapter_camera(), ck.calibration_cube()
truth = camera.project(cube.points)        # the ground truth of every corner, eq. (1)

# %% [markdown]
# ## 1. A picture of the cube
#
# Graphics is the easy direction (§1.1): given the cube and the camera, drawing the image is a
# matter of projecting polygons. `render_target` does exactly that for the chapter's camera
# (§5.2 b): each face of the cube is a polygon, each chessboard is a white board on its face, and
# each black square is a polygon on the board. Three rules make the picture a faithful one:
#
# - **back-face culling**: a face is drawn only if its outward normal points towards the
#   camera centre; the chapter camera sees three of the six faces;
# - **depth order**: visible faces are painted far to near, each followed by its board and its
#   squares (the painter's algorithm);
# - **anti-aliasing**: every pixel is sampled on an 8 x 8 grid and takes the mean of its 64
#   samples, as a sensor element integrates the light that falls on it. A pixel that an edge
#   cuts in two gets an intermediate grey — and that grey is what will let us locate the edge
#   to a fraction of a pixel.
#
# The grey levels are a design decision of ours: a dark background, a mid-grey blank paint for
# the cube (its margins and its top), a white board and black squares. The mid-grey margin
# makes the outer edge of each board a visible line.

# %%
image = render_target(camera, cube)

print("grey levels:", {k: int(v) for k, v in LEVELS.items()})
print("faces drawn, far to near:", visible_faces(camera, cube))
print("image:", image.shape, "grey levels from", image.min(), "to", image.max())

# %%
k = 21                                     # a control point on the face Y_w = 0
cx, cy = np.round(truth[k]).astype(int)
fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
axes[0].imshow(image, cmap="gray", vmin=0, vmax=255)
axes[0].plot(*truth.T, "+", color=ck.plotting.COLORS["points"], ms=7, label="true corners, eq. (1)")
axes[0].add_patch(plt.Rectangle((cx - 8.5, cy - 8.5), 17, 17, fill=False, ec="c", lw=1.5))
axes[0].set(title="The rendered cube (chapter camera, 512 x 512)", xlabel="x (px)",
            ylabel="y (px)")
axes[0].legend(loc="lower right")
axes[1].imshow(image, cmap="gray", vmin=0, vmax=255)
for ax in axes:
    ax.grid(False)
axes[1].plot(*truth[k], "+", color=ck.plotting.COLORS["points"], ms=16, mew=2)
axes[1].set(xlim=(cx - 8.5, cx + 8.5), ylim=(cy + 8.5, cy - 8.5), xlabel="x (px)",
            ylabel="y (px)", title=f"Control point {k}: anti-aliased pixels")
plt.show()

# %% [markdown]
# The cube of Figure 1, seen as in Figure 7. Zoomed in, the corner is not a sharp cross: the
# pixels its edges cut are grey. Integer pixel coordinates are pixel *centres*, x to the right,
# y down, the same convention as `Camera.project` and OpenCV.
#
# A real lens is never perfectly sharp and a real sensor is never silent. `degrade` (and the
# `blur`, `noise` arguments of `render_target`) add a Gaussian blur of a given standard
# deviation in pixels and white noise in grey levels out of 255, from a seeded generator.

# %%
levels = [(0.0, 0.0), (1.0, 2.0), (2.0, 8.0)]
fig, axes = plt.subplots(1, 3, figsize=(11, 3.9))
for ax, (blur, noise) in zip(axes, levels, strict=True):
    ax.imshow(degrade(image, blur, noise, seed=1), cmap="gray", vmin=0, vmax=255)
    ax.grid(False)
    ax.plot(*truth[k], "+", color=ck.plotting.COLORS["points"], ms=14, mew=2)
    ax.set(xlim=(cx - 12.5, cx + 12.5), ylim=(cy + 12.5, cy - 12.5), xlabel="x (px)",
           ylabel="y (px)", title=f"blur {blur:g} px, noise {noise:g}")
plt.show()

# %% [markdown]
# ## 2. Finding candidate corners
#
# What makes a chessboard corner different from everything else in the image? Around it, the
# grey level rises in two opposite quadrants and falls in the other two: the smoothed image is a
# **saddle**. The matrix of second derivatives, the Hessian $H = [[I_{xx}, I_{xy}], [I_{xy},
# I_{yy}]]$, has one positive and one negative eigenvalue there, so $\det H < 0$. Along a
# straight edge one eigenvalue vanishes and $\det H \approx 0$; in a flat region both do.
#
# `saddle_response` computes $-\sigma^4 \det H$ with Gaussian derivatives at a scale
# $\sigma = 1.5$ px; `detect_corners` keeps its local maxima that reach 20 % of the strongest.

# %%
response = saddle_response(image)
found, strength = detect_corners(image, return_response=True)
dist = np.hypot(*(found[:, None, :] - truth[None]).transpose(2, 0, 1)).min(axis=1)
is_corner = dist < 1.0

print(f"candidates: {len(found)}, of which {is_corner.sum()} lie within 1 px of a control point")
print(f"weakest chessboard corner: {strength[is_corner].min() / strength.max():.2f} of the "
      f"strongest response; strongest other candidate: "
      f"{strength[~is_corner].max() / strength.max():.2f}")
print(f"largest distance of a candidate from its corner: {dist[is_corner].max():.2f} px")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 5.2))
im = axes[0].imshow(np.maximum(response, 0) / response.max(), cmap="magma")
fig.colorbar(im, ax=axes[0], shrink=0.8, label="saddle response / max")
axes[0].set(title=r"Saddle response $-\sigma^4 \det H$", xlabel="x (px)", ylabel="y (px)")
axes[1].imshow(image, cmap="gray", vmin=0, vmax=255)
axes[1].plot(*found[is_corner].T, "o", mfc="none", mec="c", ms=8, label="near a control point")
axes[1].plot(*found[~is_corner].T, "x", color="orange", ms=6, label="other candidates")
axes[1].set(title="Candidates from detect_corners", xlabel="x (px)", ylabel="y (px)")
for ax in axes:
    ax.grid(False)
axes[1].legend(loc="lower right")
plt.show()

# %% [markdown]
# All 32 control points are found, to within half a pixel — and so are 29 other points: the
# T junctions where a square meets the edge of its board, the board's own corners, the cube's
# corners. They answer the saddle test too, but at most 0.53 times as strongly as the weakest
# chessboard corner. We do not try to
# make the detector perfect; the matching step below decides which candidate is which control
# point, and says what it could not place.
#
# How did `detect_corners` get *half* a pixel and not just the nearest pixel? It fitted a
# parabola through the response at the maximum and its two neighbours, once along x and once
# along y. That is the first exercise.

# %% [markdown]
# ## Exercise 1 — a sub-pixel peak from three samples (2 points)
#
# Three samples $f_-, f_0, f_+$ at positions $-1, 0, +1$, with $f_0$ the largest. The parabola
# through them has its vertex at an offset $\delta$ from the middle sample. Find $\delta$:
# write the parabola as $f(t) = a t^2 + b t + c$, read $a, b, c$ off the three samples, and set
# $f'(\delta) = 0$. Three equal samples have no peak: return 0.0 for them.

# %% nbgrader={"grade": false, "grade_id": "nb09_parabola_solution", "locked": false, "schema_version": 3, "solution": true}
def parabola_peak_student(f_minus, f_zero, f_plus):
    """Offset of the vertex of the parabola through (-1, f_minus), (0, f_zero), (1, f_plus).

    Parameters
    ----------
    f_minus, f_zero, f_plus : float
        Three samples at -1, 0 and +1.

    Returns
    -------
    float
        The vertex's position relative to the middle sample (between -0.5 and 0.5 when
        f_zero is the largest sample); 0.0 when the three samples lie on a line.
    """
    ### BEGIN SOLUTION
    curvature = f_minus - 2.0 * f_zero + f_plus
    if curvature == 0:
        return 0.0
    return (f_minus - f_plus) / (2.0 * curvature)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb09_parabola_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb09.check_parabola_peak(parabola_peak_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb09.check_parabola_peak(parabola_peak_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# The parabola is exact for a parabola and close for any smooth peak. For a peak we know the
# shape of, we can do better: across a blurred edge the image *gradient* is a Gaussian, and the
# logarithm of a Gaussian is a parabola. Fitting the parabola to the logs makes the vertex exact
# (section 6 uses it for the edge lines):

# %%
t = np.array([-1.0, 0.0, 1.0])
for centre in (0.1, 0.3, 0.45):
    g = np.exp(-(t - centre) ** 2 / (2 * 1.2**2))          # a Gaussian gradient profile
    print(f"true centre {centre:.2f}: parabola {parabola_peak(*g):.3f}, "
          f"parabola of the logs {parabola_peak(*np.log(g)):.3f}")

# %% [markdown]
# ## 3. Sub-pixel refinement
#
# Half a pixel is not enough: the chapter asks for sub-pixel accuracy (§1.1), and section 7
# will show that half a pixel of image error costs this camera a few percent of its focal
# length. We refine each corner with a **saddle fit**:
#
# 1. smooth the image a little (Gaussian, $\sigma = 1$ px);
# 2. sample it on an 11 x 11 grid centred on the current estimate (cubic interpolation between
#    pixels), and fit a quadratic $a u^2 + b uv + c v^2 + d u + e v + g$ by weighted least
#    squares;
# 3. move to the quadratic's stationary point, where its gradient vanishes; repeat until the
#    move is below $10^{-4}$ px. A fit with $4ac - b^2 \ge 0$ is no saddle and is rejected.
#
# Why is the fixed point the corner? Seen through a symmetric blur, a chessboard corner is
# point-symmetric: $I(p + d) = I(p - d)$ — also when perspective skews the squares. On a grid
# centred exactly on $p$ the odd terms $d, e$ of the fit vanish, so the iteration stops there.
#
# We start from the candidates of section 2, and compare with OpenCV's `cornerSubPix`, which
# solves a different least-squares problem (every image gradient in the window is orthogonal to
# the vector from the corner), started from the same points with the same window.

# %%
def nearest_candidate(points, candidates):
    d = np.hypot(*(points[:, None, :] - candidates[None]).transpose(2, 0, 1))
    return candidates[d.argmin(axis=1)]


def opencv_subpix(img, start, window=5):
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 40, 1e-3)
    pts = np.ascontiguousarray(start, dtype=np.float32).reshape(-1, 1, 2)
    return cv2.cornerSubPix(img.astype(np.float32), pts, (window, window), (-1, -1),
                            criteria).reshape(-1, 2)


def rms(errors):
    return float(np.sqrt(np.mean(np.sum(np.asarray(errors) ** 2, axis=1))))


noisy = render_target(camera, cube, blur=1.0, noise=2.0, seed=7)
errors = {}
for name, img in (("clean", image), ("blur 1, noise 2", noisy)):
    start = nearest_candidate(truth, detect_corners(img))
    ours = refine_corners(img, start, window=5, sigma=1.0)
    theirs = opencv_subpix(img, start, window=5)
    errors[name] = ours - truth
    print(f"{name:>16}: detection RMS {rms(start - truth):.3f} px -> saddle fit "
          f"{rms(ours - truth):.3f} px; cv2.cornerSubPix {rms(theirs - truth):.3f} px "
          f"(ratio {rms(ours - truth) / rms(theirs - truth):.2f})")

# %%
fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
bins = np.linspace(0, 0.06, 25)
for name, err in errors.items():
    axes[0].hist(np.hypot(*err.T), bins=bins, alpha=0.6, label=name)
    axes[1].plot(*err.T, "o", ms=5, alpha=0.8, label=name)
axes[0].set(title="Refined corners: distance from the truth", xlabel="error (px)",
            ylabel="number of corners")
axes[0].legend()
axes[1].axhline(0, color="k", lw=0.8)
axes[1].axvline(0, color="k", lw=0.8)
axes[1].set(title="Error vectors (refined - true)", xlabel="dx (px)", ylabel="dy (px)",
            aspect="equal", xlim=(-0.06, 0.06), ylim=(-0.06, 0.06))
axes[1].legend()
plt.show()

# %% [markdown]
# From about 0.3 px to under two hundredths: the saddle fit is several times more accurate than
# `cornerSubPix` on these corners.
# Blur and noise of 2 grey levels barely change it: the fit averages 121 samples. Part of the
# last hundredth of a pixel may be the renderer's own, which samples each pixel on a finite
# grid.
#
# One warning before we use this on photographs. A real corner — of a window, a roof, a
# building's edge — is usually an **L**: one bright wedge on a dark ground. It is not
# point-symmetric and has no saddle; the quadratic fit runs away from it and `refine_corners`
# returns NaN for it. `refine_corners(..., method="gradient")` is the tool for a corner where
# straight edges meet: it finds the point that every gradient in the window points away from, as
# `cornerSubPix` does. A feature detector's corner is something else again. The corners published
# with the Oxford Merton College photographs are Harris corners: maxima of a structure-tensor
# response, which sit inside a corner's bright wedge rather than at its tip, and often on plain
# stone texture. `method="harris"` refines exactly that response; started at the published corners
# it converges on nine in ten and lands 0.38 px RMS (median 0.2 px) from them, and reports the
# rest with a reason (`return_status=True`), while the edge-intersection methods, ours and
# OpenCV's, move them by 1.2 px or more. Pick the method
# for the kind of corner you have.

# %% [markdown]
# ## 4. Which corner is which? Hand-picked seeds
#
# A list of sub-pixel points is not yet a calibration: we need to know *which* control point
# each one is. The chapter's recipe is semi-automatic (§1.1): pick a few control points by hand,
# then let the geometry do the rest. We simulate the clicks: 8 control points, two at the ends of
# the first and last rows of each board, clicked with up to 1.5 px of error, then refined.
#
# Eight 3D-2D pairs on two faces are enough for a first projection matrix (§3.1 needs 6
# non-coplanar ones). That matrix predicts where *every* control point should be. Each
# prediction then takes the detection near it — but only when the choice is unambiguous:
#
# - exactly one detection lies within the radius of the prediction (0.4 times the distance to
#   the nearest other predicted control point, so neighbours cannot share), and
# - that detection is no other control point's only candidate.
#
# Everything else is *reported*: control points with no detection (missing), with several
# (ambiguous), and detections nobody claimed (unmatched). A silent wrong pair would do far more
# damage to the calibration than a missing one.

# %%
seed_index = np.array([0, 3, 12, 15, 16, 19, 28, 31])
rng = np.random.default_rng(9)
clicks = truth[seed_index] + rng.uniform(-1.5, 1.5, (len(seed_index), 2))
seeds = refine_corners(image, clicks)

candidates = refine_corners(image, detect_corners(image))      # refined candidates
print(f"refined candidates: {np.isfinite(candidates[:, 0]).sum()} of {len(candidates)} "
      f"converged (the others are not saddles: NaN)")

M0 = ck.estimate_projection_matrix(cube.points[seed_index], seeds)
first = match_nearest(project_with_matrix(M0, cube.points), candidates)
print("first round, from the 8 seeds:", first.summary())
print(f"largest prediction error of the seed matrix: "
      f"{np.hypot(*(project_with_matrix(M0, cube.points) - truth).T).max():.3f} px")

# %%
fig, ax = plt.subplots(figsize=(6.5, 6.5))
ax.imshow(image, cmap="gray", vmin=0, vmax=255)
pred = first.predicted
for (x, y), r in zip(pred, first.radius, strict=True):
    ax.add_patch(plt.Circle((x, y), r, fill=False, ec="c", lw=1))
ax.plot(*candidates.T, "x", color="orange", ms=5, label="refined candidates")
ax.plot(*clicks.T, "s", mfc="none", mec="m", ms=9, mew=1.5, label="hand-picked clicks")
ax.plot(*pred.T, ".", color="c", ms=4, label="predicted by the seed matrix (radius circles)")
ax.set(xlim=(100, 420), ylim=(420, 160), xlabel="x (px)", ylabel="y (px)",
       title="Seeds, predictions and matching radii")
ax.grid(False)
ax.legend(loc="lower left", fontsize=8)
plt.show()

# %% [markdown]
# ## Exercise 2 — match detections to control points (3 points)
#
# Write the matching rule yourself. You get the predicted positions of the control points,
# the detections and one radius (in px). Return the pairs as an integer array with one row
# `(control point index, detection index)` per pair, in any order:
#
# - control point `i` is paired with detection `j` when `j` is the **only** detection within
#   `radius` of `predicted[i]` (distance `<= radius`);
# - but not if `j` is also the only detection of another control point: then leave both out.
#
# With no pairs, return an empty array of shape `(0, 2)`.

# %% nbgrader={"grade": false, "grade_id": "nb09_match_solution", "locked": false, "schema_version": 3, "solution": true}
def match_student(predicted, detections, radius):
    """Unambiguous nearest-neighbour pairs between predictions and detections.

    Parameters
    ----------
    predicted : (N, 2) ndarray
        Predicted image positions of the control points.
    detections : (K, 2) ndarray
        Detected corners.
    radius : float
        Matching radius in pixels.

    Returns
    -------
    (P, 2) ndarray of int
        One row (control point index, detection index) per pair.
    """
    ### BEGIN SOLUTION
    d = np.linalg.norm(predicted[:, None, :] - detections[None, :, :], axis=2)
    within = d <= radius
    single = [(i, int(np.flatnonzero(row)[0])) for i, row in enumerate(within) if row.sum() == 1]
    claims = np.bincount([j for _, j in single], minlength=len(detections))
    pairs = [(i, j) for i, j in single if claims[j] == 1]
    return np.array(pairs, dtype=int).reshape(-1, 2)
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb09_match_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb09.check_match(match_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb09.check_match(match_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## 5. Then automatically
#
# With the first matches in hand, `match_corners` estimates the projection matrix again from
# *all* matched pairs, predicts again, matches again, and stops when the set of pairs no longer
# changes. Here the first round already matched every corner; the second confirms it. To see
# the reporting at work, we also hide one corner from the detector and put a spurious detection
# next to another.

# %%
matches = match_corners(candidates, cube.points, seed_index, seeds)
print("all candidates:  ", matches.summary(), f"({matches.iterations} rounds)")

spoiled = candidates.copy()
spoiled[np.nanargmin(np.hypot(*(candidates - truth[5]).T))] = np.nan  # corner 5 not found
spoiled = np.vstack([spoiled, truth[22] + [1.2, -0.8]])               # a second point near 22
report = match_corners(spoiled, cube.points, seed_index, seeds)
print("spoiled:         ", report.summary())
print("missing control points:", report.missing.tolist())
print("ambiguous (control point, its candidates):", list(report.ambiguous))

# %% [markdown]
# The matched pairs go straight into the projection matrix method of notebook 05. This is the
# complete chain, from an image to the camera, with nothing taken from eq. (1). Look at the
# errors: the focal lengths are right to a few hundredths of a pixel, but the image centre is
# off by more than a pixel and $T_x$ by several mm — with corners good to 0.02 px. The centre
# and the translation trade off against each other *sideways*: moving $o_x$ and shifting the
# camera along its own X axis ($T_x$) slide the image of a distant cube the same way, and
# $o_y$ with $T_y$ likewise; of all ten parameters they are the least well determined by 32
# points on two faces.

# %%
calib = ck.calibrate_projection(*matches.pairs(cube.points, candidates))
print(ck.comparison_table(camera, {"from pixels": calib}, digits=3))
print(f"\nfx error {100 * (calib.camera.fx / camera.fx - 1):+.3f} %, "
      f"fy error {100 * (calib.camera.fy / camera.fy - 1):+.3f} %")

# %% [markdown]
# ## 6. Edge lines and vanishing points
#
# The orthocenter method (§2.5, notebook 04) needs lines, not points: the images of the board's
# edges, three families of parallel 3D lines. The projection matrix predicts them; the image
# tells us where they really are. `fit_edge_lines` walks along each predicted segment, looks
# across it for the peak of the image gradient (with the log-parabola of section 2), drops
# samples near junctions where the gradient is not across the line, and fits a straight line
# through the edge points by total least squares — the SVD of the centred points (§2.2).

# %%
lines, vps, vps_true = [], [], []
for family in cube.segments:
    predicted = project_with_matrix(M0, family.reshape(-1, 3)).reshape(-1, 2, 2)
    fitted = fit_edge_lines(image, predicted)
    true_segments = ck.image_segments(camera, family)
    d = true_segments[:, 1] - true_segments[:, 0]
    normal = np.column_stack([-d[:, 1], d[:, 0]]) / np.linalg.norm(d, axis=1, keepdims=True)
    off = np.abs(np.einsum("kij,kj->ki", fitted - true_segments[:, :1], normal)).max()
    lines.append(fitted)
    vps.append(ck.vanishing_point(fitted))
    vps_true.append(ck.vanishing_point(true_segments))
    print(f"{len(family):2d} segments: fitted lines within {off:.3f} px of the true ones; "
          f"vanishing point off by {np.hypot(*(vps[-1] - vps_true[-1])):.2f} px")

alpha = calib.camera.aspect_ratio
centre = ck.image_center_from_vanishing_points(*vps, aspect_ratio=alpha)
print(f"image centre by the orthocenter (alpha = {alpha:.4f}): ({centre[0]:.2f}, "
      f"{centre[1]:.2f}); truth ({camera.ox:.0f}, {camera.oy:.0f})")
print(f"the projection matrix method on the same corners:    ({calib.camera.ox:.2f}, "
      f"{calib.camera.oy:.2f})")

# %%
fig, ax = plt.subplots(figsize=(6.5, 6.5))
ax.imshow(image, cmap="gray", vmin=0, vmax=255)
for fitted, colour in zip(lines, [ck.plotting.COLORS[c] for c in "xyz"], strict=True):
    ck.plotting.draw_segments(ax, fitted, color=colour, lw=1.2)
ax.set(xlim=(90, 430), ylim=(480, 130), xlabel="x (px)", ylabel="y (px)",
       title="Fitted edge lines (X, Y and Z families)")
ax.grid(False)
plt.show()

# %% [markdown]
# The vanishing points lie 1000-2200 px from the image centre, so a line that is off by a few
# hundredths of a pixel moves its vanishing point by up to a pixel. The orthocenter (with the
# aspect ratio from the calibration above) still puts the image centre within a quarter of a
# pixel of (256, 256), closer than the projection matrix method on the same corners. Read
# this with care: it is one noise-free render, in which the edge lines are fitted to a few
# hundredths of a pixel. It is not evidence for the chapter's divide-and-conquer argument
# (§4) in general: under the chapter's noise, notebook 06 found the vanishing-point centre no
# better than the projection matrix method's (about 20-30 px either way), and on the real
# building of notebook 08 the orthocenter landed 27-78 px from the projection method's
# centre. The lines win only when they are measured much more precisely than the corners, as
# long, sharp, straight edges in a clean image can be.
#
# ## 7. From corner error to calibration error (§1.1)
#
# The chapter's rule is qualitative: sub-pixel localisation is needed for an accurate
# calibration. Now we can put numbers on the whole chain. **Predict first:** if the corners
# are off by 0.1 px RMS, by how many per cent will $f_x$ be off? And does it matter whether
# that error comes from blur, from image noise, or from plain Gaussian noise of the same size? For several levels of blur and noise
# we degrade the clean render, refine the corners (starting from the truth rounded to the
# nearest pixel, as a click would be), and calibrate on them. `corner_error_experiment` does one
# such run; it is a pure function, so the same arguments always give the same numbers.
#
# To see whether it is the *size* of the corner error that matters, we also repeat notebook
# 06's experiment: exact corners plus Gaussian noise of a chosen standard deviation.

# %%
settings = [(0.0, 0.0), (0.5, 1.0), (1.0, 2.0), (1.5, 5.0), (2.0, 10.0), (2.5, 20.0)]
rows = []
print(f"{'blur px':>8}{'noise':>7}{'corner RMS px':>15}{'|fx err| %':>12}{'|fy err| %':>12}")
for blur, noise in settings:
    runs = [corner_error_experiment(image, camera, cube.points, blur, noise, seed=s)
            for s in range(4)]
    corner = np.sqrt(np.mean([r.rms**2 for r in runs]))
    fx = np.sqrt(np.mean([r.focal_errors["fx"] ** 2 for r in runs])) * 100
    fy = np.sqrt(np.mean([r.focal_errors["fy"] ** 2 for r in runs])) * 100
    rows.append((corner, fx, fy))
    print(f"{blur:>8.1f}{noise:>7.0f}{corner:>15.3f}{fx:>12.3f}{fy:>12.3f}")
rows = np.array(rows)

# %%
rng = np.random.default_rng(2024)
sigmas = np.array([0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0])
mc = []
for s in sigmas:
    errs = []
    for _ in range(40):
        noisy_pts = truth + rng.normal(0, s, truth.shape)
        errs.append(ck.calibrate_projection(cube.points, noisy_pts).camera.fx / camera.fx - 1)
    mc.append(np.sqrt(np.mean(np.square(errs))) * 100)
mc = np.array(mc)
per_px = np.median(mc / (sigmas * np.sqrt(2)))
print(f"Gaussian noise on the corners: RMS fx error = {per_px:.2f} % per pixel of corner RMS")
print(f"  0.5 px of noise per axis (the chapter's §5.2 c value): {mc[sigmas == 0.5][0]:.2f} %")

# %%
fig, ax = plt.subplots(figsize=(7, 4.5))
ax.loglog(sigmas * np.sqrt(2), mc, "o-", label="Gaussian noise on exact corners (Monte Carlo)")
ax.loglog(rows[:, 0], rows[:, 1], "s", ms=8, label="rendered, blurred, noisy, refined")
for (blur, noise), (c, f, _) in zip(settings, rows, strict=True):
    ax.annotate(f"{blur:g}/{noise:g}", (c, f), textcoords="offset points", xytext=(6, -10),
                fontsize=8)
ax.set(xlabel="corner RMS error (px)", ylabel="RMS error of fx (%)",
       title="From localisation error to focal-length error")
ax.legend(loc="upper left")
plt.show()

# %% [markdown]
# Once noise dominates, the rendered corners fall on the line of plain Gaussian noise (labels:
# blur/noise): what matters for $f_x$ is the RMS size of the corner error, and the relation is
# linear — about 0.4 % of $f_x$ per 0.1 px of corner RMS for this camera and cube. At the clean
# end they fall *below* the line: the last hundredth of a pixel left by the renderer and the
# fit is not independent noise, and much of it does not change $f_x$. Half a pixel of noise
# on each axis, the chapter's test value (§5.2 c), costs almost 3 %; the saddle fit on a decent
# image (two hundredths of a pixel) costs less than 0.1 %. This is §1.1's rule in numbers: to
# calibrate $f_x$ to 0.1 %, locate the corners to about 0.025 px.
#
# ## 8. Try it: blur, noise and the corner error
#
# The widget below re-runs `corner_error_experiment` for the blur and noise you choose (a new
# noise sample with each seed) and shows the corners with their error vectors, magnified 300
# times. **Predict first:** which hurts the corners more, a blur of 2.5 px with no noise, or
# noise of 20 grey levels on a sharp image? Check it with the sliders. First the same figure once, at blur 1.5 px and noise 5.

# %%
corner_figure = ck.plotting.LiveFigure(1, 2, figsize=(10, 4.4))   # axes drawn once


def show_corner_error(blur=1.5, noise=5.0, seed=0):
    run = corner_error_experiment(image, camera, cube.points, blur, noise, seed=seed)
    ck.plotting.plot_corner_errors(run, live=corner_figure)
    corner_figure.show()


show_corner_error()

# %% tags=["nbval-ignore-output"]
_ = ck.widgets.interact(show_corner_error,
                     blur=widgets.FloatSlider(value=1.5, min=0.0, max=3.0, step=0.1,
                                              description="blur px", continuous_update=False),
                     noise=widgets.FloatSlider(value=5.0, min=0.0, max=30.0, step=0.5,
                                               description="noise", continuous_update=False),
                     seed=widgets.IntSlider(value=0, min=0, max=20, description="seed",
                                            continuous_update=False))

# %% [markdown]
# Things to try: set the blur to 0 and raise the noise — the errors grow in proportion to it;
# keep the noise at 0 and raise the blur — the errors do not grow at all (a blurred saddle is
# still point-symmetric, and a smoother image is interpolated more exactly); then combine a
# strong blur with strong noise: blur flattens the saddle, so the same noise moves it further.
#
# ## Summary
#
# - A rendered image with exact ground truth turns "sub-pixel accuracy" into a number.
#   Anti-aliasing by supersampling gives the edge pixels the grey that encodes where the edge is.
# - Chessboard corners are saddles of the smoothed image: $\det H < 0$. The saddle response
#   finds all of them to half a pixel, plus T and L junctions that answer at most 0.53 times
#   as strongly.
# - An iterated quadratic fit on a window centred on the estimate locates a chessboard corner to
#   about 0.02 px — several times better than `cv2.cornerSubPix` — with or without a pixel of
#   blur and two grey levels of noise. On an L corner it has no saddle to find: use the
#   gradient method there.
# - Eight hand-picked corners give a first projection matrix; its predictions and an
#   unambiguous nearest-neighbour rule match everything else, and whatever cannot be matched is
#   reported. The chain, image to camera, recovers $f_x$ and $f_y$ to about 0.01 %; the image
#   centre is the weak parameter, and the orthocenter of the fitted edge lines finds it better.
# - Edge lines fitted by total least squares lie within a few hundredths of a pixel of the
#   truth and give the vanishing points of §2.5.
# - The focal-length error grows linearly with the corner RMS: about 4 % of $f_x$ per pixel
#   here, so 0.025 px of corner error buys 0.1 % of $f_x$.
#
# ### Self-check
#
# 1. Three samples of a peak are 4, 10, 8. Which side of the middle sample is the vertex, and how
#    far?
#    <details><summary>Answer</summary>Towards the larger neighbour, 8: $\delta = (4 - 8)/(2(4 - 20 +
#    8)) = 0.25$ px.</details>
# 2. Why may a control point with two detections inside its radius not simply take the nearer one?
#    <details><summary>Answer</summary>One of the two is clutter or another corner, and nothing says
#    which: the nearer one is right only by luck, and a wrong pair spoils the calibration more than a
#    missing one. Leave it out and report it; the same for a detection that two control points
#    claim.</details>
# 3. Blur alone does not move the refined corners, noise does, and blur with noise moves them more
#    than noise alone. Why?
#    <details><summary>Answer</summary>A blurred saddle stays point-symmetric, so its centre does not
#    move; blur flattens it, so the same noise shifts the fitted saddle point further.</details>
# 4. To calibrate $f_x$ to 0.1 % with this camera and cube, how well must the corners be located?
#    <details><summary>Answer</summary>About 0.025 px: the $f_x$ error grows by about 4 % per pixel
#    of corner RMS.</details>
#
# ### Common mistakes (what the feedback of the exercises names)
#
# - Moving towards the smaller neighbour (a flipped sign) or dropping the factor 2 of the
#   parabola's vertex; a position counted from the first sample instead of an offset.
# - Dividing by zero for three equal samples: no curvature, return 0.
# - Plain nearest neighbours: pairing an ambiguous control point, or two control points with
#   the one detection they share.
# - Pairs written as (detection, control point), or pairs beyond the radius.
#
# **What comes next.** The localisation noise we measured here is the input of the error
# studies: feed `corner_error_experiment` to the comparison of the direct and the projection
# matrix methods (notebook 06), or give the corners to the non-linear refinement that removes
# the bias of the linear methods.
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §1.1 (locating the control points to sub-pixel accuracy) and §2.5 (lines and vanishing points).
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
# - L. Lucchese and S. K. Mitra, "Using saddle points for subpixel feature detection in camera
#   calibration targets", *APCCAS* 2002 (the quadratic saddle fit).
#
# **Further research (leaves the chapter).** Chessboard saddle points are not the only target:
# circle grids and fiducial markers (ArUco, AprilTag, ChArUco) trade accuracy for robustness.
# Read about the perspective bias of circle centres (Heikkilä's 1997 paper and Mallon and
# Whelan, "Which pattern? Biasing aspects of planar calibration patterns", 2007), render a
# grid of circles on the cube with the same camera, and measure how far the centroid of each
# ellipse lies from the projected centre. At what tilt does it exceed the 0.02 px of the
# saddle fit?
