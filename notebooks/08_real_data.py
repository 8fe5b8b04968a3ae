# %% [markdown]
# # 08 — Real data: a college, a two-plane target, and a known truth
#
# Everything so far came from a virtual cube and a virtual camera (§5.2). The chapter's
# guidelines (§4.1) end with the step that matters: run the algorithms on real data. This
# notebook does it on three data sets, each with something to check the result against:
#
# | data | what | reference |
# |---|---|---|
# | VGG *Merton College I* | a building, three photos, 474-626 points each | the published projection matrices |
# | Heikkilä's demo target | two perpendicular planes of circles, one image | the nominal lens and sensor |
# | Willson's Tsai test data | a synthetic three-plane target *with* radial distortion | the generator's true camera |
#
# **You will learn to**
#
# - run both linear methods and the refinement of notebook 07 on real correspondences, and
#   compare a projection matrix with a published one;
# - find the image centre from the vanishing points of real building edges (§2.5) and see how
#   well that works;
# - recognise lens distortion in the residuals of a real target and remove it;
# - compare two *different* distortion models (Tsai's and OpenCV's) sensibly.
#
# **You need** notebooks 03-05 (the linear methods), 04 (vanishing points) and 07
# (refinement and uncertainty).
#
# **The data** are third-party and not part of the repository. `calibkit.beyond.datasets` finds them
# in `../shared/data` beside the repository or where the `CALIBKIT_DATA` environment variable
# points; each folder's `SOURCE.txt` says where it comes from. Without them the notebook still
# runs from top to bottom: the next cell says where it looked, every cell that needs the data
# says that they are missing and does nothing else, and both exercises, which need no data,
# run and score as usual.

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | $P$ | a *published* 3 x 4 projection matrix (Merton College) | 05: the same object is called $M$; 00: $P$ is a point in camera coordinates |
# > | $M$ | our estimate of it, in the chapter's convention | |
# > | $k_1, k_2$ | OpenCV's radial distortion, on normalised coordinates $a = X/Z$ (notebook 07) | |
# > | $\kappa_1$, $X_d, Y_d$, $r_d$ | Tsai's radial distortion, on *distorted* sensor coordinates in mm (section 3) | |
# > | $s_x$ (Tsai) | Tsai's horizontal scale factor, not a pixel size | 00: $s_x, s_y$ the pixel size |
# > | $d'_x, d'_y$ | Tsai's effective pixel spacing (mm) | |
# > | $D$ | $\mathrm{diag}(-1, -1, 1)$: Tsai's frame and OpenCV's lack the chapter's minus signs | |
# > | RMS | per point, $\sqrt{\mathrm{mean}\,\|r_i\|^2}$ | 07: the noise $\sigma$ is per coordinate |

# %%
# %matplotlib inline
import matplotlib.image as mpimg
import matplotlib.pyplot as plt
import numpy as np
from scipy.spatial.transform import Rotation

import calibkit as ck
from calibkit import datasets as ds
from calibkit.beyond.refine import refine
from calibkit.beyond.uncertainty import covariance, parameter_deviations, uncertainty_table
from calibkit.chapter.camera import D

ck.plotting.use_style()
np.set_printoptions(precision=4, suppress=True)

try:
    data_dir = ds.data_directory()
    print("data directory found; this notebook reads vgg-merton-college-1, heikkila-cademo "
          "and tsai-willson-v3.0b3")
except FileNotFoundError as error:       # the message says where it looked and what to set
    data_dir = None
    print(f"The real data are missing: {error}")
    print("The data sections below are skipped; the exercises need no data and still run.")

MISSING = "(the real data are missing: this cell needs them and does nothing)"


# %%
def distance(M, P):
    """The angle (radians) between M and P read as vectors of 12 numbers, blind to the scale
    and the sign of either: for two close matrices the same number as exercise 2's distance."""
    cosine = abs(np.vdot(M, P)) / (np.linalg.norm(M) * np.linalg.norm(P))
    return float(np.arccos(min(1.0, cosine)))


def rms(P, world, image):
    """Reprojection RMS (px) of a 3 x 4 matrix on the data."""
    x = np.column_stack([world, np.ones(len(world))]) @ P.T
    return float(np.sqrt(np.mean(np.sum((x[:, :2] / x[:, 2:] - image) ** 2, axis=1))))


# %% [markdown]
# ## 1. Merton College I
#
# Oxford's Visual Geometry Group reconstructed 717 points and 295 line segments of a college
# building from three photographs, and published a $3 \times 4$ projection matrix for each
# photo. The coordinates are in the reconstruction's own units (not metres), which changes
# nothing: the chapter's methods work in any units.

# %%
if data_dir is None:
    print(MISSING)
else:
    views = {v: ds.load_merton(v, data_dir) for v in (1, 2, 3)}
    for v, m in views.items():
        print(f"view {v}: {len(m.world)} 3D-2D pairs, photo {m.image_size[0]} x "
              f"{m.image_size[1]} px, {len(m.corners)} detected corners")

# %% [markdown]
# ### Both linear methods and the refinement, view by view
#
# The projection matrix method needs nothing but the pairs. The direct method needs the image
# centre: we give it the projection method's centre, and, to see why that matters, the
# centre of the frame, $((1024-1)/2, (768-1)/2)$. Then we refine (pinhole, and with $k_1$).
# The last column compares our matrix with the published one whatever the scale and sign of
# either: the angle between the two as vectors of 12 numbers, in radians (for matrices this
# close it equals, to first order, the distance that exercise 2 asks you to build).
#
# **Predict first.** The frame centre of a 1024 x 768 photo is (511.5, 383.5). If the real
# principal point is some tens of pixels away, what will the direct method's RMS be with the
# frame centre: below 1 px, as notebook 03's virtual camera suggested, or well above? And will
# $k_1$ matter for these photos?

# %%
if data_dir is None:
    print(MISSING)
else:
    merton = {}
    print(f"{'view':<5}{'method':<28}{'fx':>9}{'fy':>9}{'ox':>8}{'oy':>8}{'k1':>8}"
          f"{'RMS px':>9}{'|M - P|':>10}")
    for v, m in views.items():
        published = ck.decompose_projection_matrix(m.P)
        projection = ck.calibrate_projection(m.world, m.image)
        frame_centre = (np.array(m.image_size) - 1) / 2
        results = {
            "projection matrix": projection,
            "direct, projection's centre": ck.calibrate_direct(m.world, m.image,
                                                               projection.camera.center),
            "direct, frame centre": ck.calibrate_direct(m.world, m.image, frame_centre),
            "refined (pinhole)": refine(projection, m.world, m.image),
            "refined with k1": refine(projection, m.world, m.image, radial=1),
        }
        merton[v] = results
        print(f"{v:<5}{'published P':<28}{published.fx:>9.2f}{published.fy:>9.2f}"
              f"{published.ox:>8.2f}{published.oy:>8.2f}{'':>8}{rms(m.P, m.world, m.image):>9.4f}"
              f"{'':>10}")
        for name, res in results.items():
            c = res.camera
            dist = distance(c.projection_matrix(), m.P)
            print(f"{'':<5}{name:<28}{c.fx:>9.2f}{c.fy:>9.2f}{c.ox:>8.2f}{c.oy:>8.2f}"
                  f"{c.k1:>8.4f}{res.rms:>9.4f}{dist:>10.1e}")

# %% [markdown]
# What the table says:
#
# - **The projection matrix method reproduces the published matrices** to about $10^{-5}$
#   (relative), and its RMS, 0.15-0.19 px, is within 0.0003 px of theirs. The published
#   matrices have no skew, and our decomposition gives their $f_x, f_y, o_x, o_y$ to a few
#   tenths of a pixel.
# - **The refined pinhole camera** has the smallest RMS of the pinhole fits, equal to the
#   published one to the fourth decimal: the published matrices are (almost) the
#   maximum-likelihood cameras of these points. $k_1$ comes out tiny ($|k_1| \le 0.0011$) and
#   lowers the RMS by at most 0.0005 px: these photos have been corrected for distortion, or
#   the lens has little.
# - **The direct method is as good as the centre it is given.** With the projection method's
#   centre it matches the others; with the frame centre, 65-85 px off the real one, its RMS
#   is 5-8 px and $f_x$ is off by 45-135 px. The principal point of a real camera is *not*
#   the middle of the frame.
#
# Here are the three photos with the measured corners (orange circles) and the refined
# camera's predictions (cyan crosses). At this scale they coincide. (The photos are drawn at a
# reduced resolution, `dpi=75`, to keep the notebook small.) One detail of the drawing: the
# published corners sit one pixel up and left of the features they mark (corner $(x, y)$ is
# photo pixel $(x + 1, y + 1)$), so we draw each photo
# shifted by that pixel, `extent=m.image_extent`, and use the data as published.

# %%
if data_dir is None:
    print(MISSING)
else:
    photos = {v: mpimg.imread(m.image_path) for v, m in views.items()}
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.5), dpi=75)   # photos are heavy: low dpi
    for ax, (v, m) in zip(axes, views.items(), strict=True):
        predicted = merton[v]["refined (pinhole)"].camera.project(m.world)
        ax.imshow(photos[v], extent=m.image_extent)
        ax.plot(*m.image.T, "o", ms=3, mfc="none", color=ck.plotting.COLORS["points"],
                label="measured corners")
        ax.plot(*predicted.T, "+", ms=3, color="cyan", label="refined prediction")
        ax.set_title(f"view {v}: RMS {merton[v]['refined (pinhole)'].rms:.2f} px")
        ax.set_xlabel("$x_{im}$ (px)")
        ax.set_ylabel("$y_{im}$ (px)")
        ax.grid(False)
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=2,
               fontsize=9)
    plt.show()

# %% [markdown]
# Zoomed into a window of 120 x 90 px of view 1, with each residual (measured minus
# predicted) drawn 20 times longer:

# %%
if data_dir is None:
    print(MISSING)
else:
    m, res = views[1], merton[1]["refined (pinhole)"]
    predicted = res.camera.project(m.world)
    x0, x1, y0, y1 = 560, 680, 300, 390
    inside = (m.image[:, 0] > x0) & (m.image[:, 0] < x1) & (m.image[:, 1] > y0) & (m.image[:, 1] < y1)
    fig, ax = plt.subplots(figsize=(7, 5.2))
    ax.imshow(photos[1], extent=m.image_extent)
    ax.plot(*m.image[inside].T, "o", ms=9, mfc="none", mew=1.5, color=ck.plotting.COLORS["points"],
            label="measured corners")
    ax.plot(*predicted[inside].T, "+", ms=9, mew=1.5, color="cyan", label="refined prediction")
    ax.quiver(*predicted[inside].T, *(res.residuals[inside].T), angles="xy", scale_units="xy",
              scale=1 / 20, color="yellow", width=0.005, label="residual x 20")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y1, y0)
    ax.set_xlabel("$x_{im}$ (px)")
    ax.set_ylabel("$y_{im}$ (px)")
    ax.set_title("view 1, zoom: residuals of a fifth of a pixel")
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)   # beside, not on, arrows
    ax.grid(False)
    plt.show()

# %% [markdown]
# ### The image centre from the building's vanishing points (§2.5)
#
# The building's edges run in three orthogonal directions: vertical, and along two walls.
# `merton_line_families` groups the matched line segments of a view by the direction of
# their 3D lines (104 vertical, 75 and 95 horizontal; 21 oblique ones are left out). Each
# family meets in a vanishing point, and by the orthocenter theorem (§2.5.2) the image centre
# is the orthocenter of the three. We use the aspect ratio of the projection method,
# $f_x/f_y \approx 1.01$.
#
# **Predict first.** One vanishing point, that of the vertical edges, lies some 13 000 to
# 16 000 px above the photos (you will see the numbers). From notebook 04's tilt study, how
# close to the projection method's centre do you expect the orthocenter to land: within a
# few pixels, or tens?

# %%
if data_dir is None:
    print(MISSING)
else:
    colors = [ck.plotting.COLORS["x"], ck.plotting.COLORS["y"], ck.plotting.COLORS["z"]]
    orthocenters = {}
    for v in views:
        families = ds.merton_line_families(v, data_dir)
        vps = [ck.vanishing_point(segments) for segments in families]
        proj = merton[v]["projection matrix"].camera
        centre = ck.image_center_from_vanishing_points(*vps, aspect_ratio=proj.aspect_ratio)
        orthocenters[v] = (families, vps, centre)
        print(f"view {v}: vanishing points " + ", ".join(f"({x:.0f}, {y:.0f})" for x, y in vps))
        print(f"        orthocenter ({centre[0]:.1f}, {centre[1]:.1f}) px, projection method's "
              f"centre ({proj.ox:.1f}, {proj.oy:.1f}) px: {np.linalg.norm(centre - proj.center):.0f}"
              f" px apart")

# %%
if data_dir is None:
    print(MISSING)
else:
    families, vps, centre = orthocenters[1]
    proj = merton[1]["projection matrix"].camera
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), width_ratios=[1.3, 1], dpi=75)
    axes[0].imshow(photos[1], extent=views[1].image_extent)
    for k, segments in enumerate(families):
        ck.plotting.draw_segments(axes[0], segments, color=colors[k], lw=1.2,
                                  label=f"family {k + 1} ({len(segments)} segments)")
    axes[0].plot(*centre, "x", ms=10, mew=2, color="yellow", label="orthocenter")
    axes[0].plot(proj.ox, proj.oy, "+", ms=12, mew=2, color="cyan",
                 label="projection method's centre")
    axes[0].set_title("view 1: the three families of building edges")
    axes[0].legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8)
    axes[0].grid(False)
    tri = np.array(vps + [vps[0]])
    axes[1].plot(*tri.T, "-", color="k", lw=1)
    for k, vp in enumerate(vps):
        axes[1].plot(*vp, "o", color=colors[k], ms=8, label=f"vanishing point {k + 1}")
    axes[1].plot([0, 1024, 1024, 0, 0], [0, 0, 768, 768, 0], color="gray", label="the photo")
    axes[1].plot(*centre, "x", ms=10, mew=2, color="orange", label="orthocenter")
    axes[1].set_ylim(2000, -15500)
    axes[1].set_xlim(-1500, 2500)
    axes[1].set_xlabel("$x_{im}$ (px)")
    axes[1].set_ylabel("$y_{im}$ (px)")
    axes[1].set_title("the triangle of vanishing points")
    axes[1].legend(loc="upper right", fontsize=8)
    plt.show()

# %% [markdown]
# The orthocenter lands 27-78 px from the projection method's centre, always close in $y$
# and off in $x$. The triangle explains it: the vertical vanishing point is some 14 000 px
# above the photo, because the camera looks almost horizontally, so the triangle is a thin
# sliver and its altitudes cross at a shallow angle. A small error in the direction of the
# vertical edges moves the orthocenter a long way sideways. This is the chapter's warning
# (§2.5.2) about vanishing points far away, met on real data; the projection method (or the
# refinement) finds the centre far more precisely here.

# %% [markdown]
# ## 2. Heikkilä's two-plane target
#
# Janne Heikkilä's calibration toolbox came with one image of a target made of two
# perpendicular planes covered in circles (491 control points). The camera is a 768 x 576
# CCD with a nominal 8.5 mm lens on a 6.2 x 4.65 mm sensor, so $f_x \approx f_y \approx 1052$
# px (eq. 2). No photograph is kept with the data; we plot in the image frame.
#
# **Predict first.** An 8.5 mm lens on a small CCD is a wide lens. Will the pinhole fits reach
# the corner noise (a tenth of a pixel or so), and if not, will refining the pinhole camera
# close the gap?

# %%
if data_dir is None:
    print(MISSING)
else:
    h = ds.load_heikkila(data_dir)
    projection = ck.calibrate_projection(h.world, h.image)
    nominal = h.nominal_center
    heikkila = {
        "projection matrix": projection,
        "direct, nominal centre": ck.calibrate_direct(h.world, h.image, nominal),
        "direct, projection's centre": ck.calibrate_direct(h.world, h.image,
                                                           projection.camera.center),
        "refined (pinhole)": refine(projection, h.world, h.image),
        "refined with k1": refine(projection, h.world, h.image, radial=1),
        "refined with k1, k2": refine(projection, h.world, h.image, radial=2),
    }
    print(f"nominal: fx = fy = {h.nominal_focal_px[0]:.1f} px, centre ({nominal[0]:.1f}, "
          f"{nominal[1]:.1f}) px")
    print(f"{'method':<30}{'fx':>9}{'fy':>9}{'ox':>8}{'oy':>8}{'k1':>9}{'k2':>9}{'RMS px':>9}")
    for name, res in heikkila.items():
        c = res.camera
        print(f"{name:<30}{c.fx:>9.2f}{c.fy:>9.2f}{c.ox:>8.2f}{c.oy:>8.2f}{c.k1:>9.4f}"
              f"{c.k2:>9.4f}{res.rms:>9.4f}")

# %% [markdown]
# The linear methods stall at 0.96 px or worse (the direct method more so with the nominal
# centre, 1.49 px), and the pinhole refinement hardly helps: the error is not in the
# parameters but in the *model*. Adding $k_1$ drops the RMS sevenfold, to 0.13 px; $k_2$
# nearly halves it again, to 0.073 px — the accuracy of good circle-centre detection. With
# distortion the focal length moves 66 px, to 1037 px, within 1.5 % of the nominal 1052 px,
# and $o_y$ moves by 30 px: a pinhole fit of a distorted image corrupts *every* parameter,
# not only the residuals.
#
# The residuals show why, drawn 100 times longer:

# %%
if data_dir is None:
    print(MISSING)
else:
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    for ax, name in zip(axes, ("refined (pinhole)", "refined with k1, k2"), strict=True):
        res = heikkila[name]
        ck.plotting.setup_image_axes(ax, res.camera, size=h.image_size,
                                     title=f"{name}: RMS {res.rms:.3f} px")
        ax.plot(*h.image.T, ".", ms=2, color=ck.plotting.COLORS["measured"], label="control points")
        ax.quiver(*h.image.T, *(-res.residuals.T), angles="xy", scale_units="xy", scale=0.01,
                  color=ck.plotting.COLORS["accent"], width=0.003, label="residual x 100")
    fig.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncol=2,
               fontsize=9)                        # below the panels, off the largest arrows
    plt.show()

# %% [markdown]
# Before: a smooth, radial field — points far from the centre are predicted too far out
# (barrel distortion, $k_1 < 0$), the pattern of notebook 07 at full scale. After: small and
# without structure. The uncertainty of the final camera, as a classic toolbox would print it:

# %%
if data_dir is None:
    print(MISSING)
else:
    print(uncertainty_table(heikkila["refined with k1, k2"], h.world, h.image, digits=4))

# %% [markdown]
# ## 3. Willson's data: recovering a known truth
#
# Reg Willson's implementation of Tsai's method ships synthetic test data: 300 points on three
# parallel planes (non-coplanar), projected by a known camera *with* radial distortion, plus
# about 0.1 px of noise. So here, unlike on real photos, we can check every parameter against
# the truth — provided we compare like with like.
#
# **Two distortion models.** Tsai's model works in millimetres on the sensor and maps the
# *distorted* point to the undistorted one, $X_u = X_d (1 + \kappa_1 r_d^2)$ with
# $r_d^2 = X_d^2 + Y_d^2$ in mm². OpenCV's (ours) maps *undistorted normalised*
# coordinates $a = X/Z$ to distorted ones, $a_d = a(1 + k_1 r^2 + k_2 r^4)$. To compare the
# two, one model must be turned into the other: exercise 1. Tsai's frame also lacks the chapter's minus signs: in the chapter's frame the truth has
# $R = D R_{Tsai}$, $T = D\, T_{Tsai}$, $D = \mathrm{diag}(-1, -1, 1)$, and
# $f_x = s_x f / d'_x$, $f_y = f / d'_y$.

# %% [markdown]
# ## Exercise 1 — Tsai's $\kappa_1$ in OpenCV's terms (2 points)
#
# Find OpenCV's $k_1, k_2$ that describe the same lens as Tsai's $\kappa_1$, to second order
# in $r^2$. Two steps, both yours to carry out on paper first: Tsai's relation goes from the
# distorted to the undistorted point, so it has to be inverted as a series in the undistorted
# radius; and Tsai measures radii in millimetres on the sensor, OpenCV in normalised units
# ($r_{mm} = f\, r$). Check your signs with a picture: a lens that Tsai calls barrel must be
# barrel in OpenCV's terms too.

# %% nbgrader={"grade": false, "grade_id": "nb08_tsai_solution", "locked": false, "schema_version": 3, "solution": true}
def tsai_to_opencv_student(kappa1, f):
    """OpenCV's (k1, k2) equivalent to Tsai's kappa1, to second order.

    Parameters
    ----------
    kappa1 : float
        Tsai's radial distortion (1/mm^2): X_u = X_d (1 + kappa1 r_d^2) on the sensor.
    f : float
        Focal length (mm).

    Returns
    -------
    k1, k2 : float
        For x_d = x_u (1 + k1 r^2 + k2 r^4) in normalised coordinates.
    """
    ### BEGIN SOLUTION
    return -kappa1 * f**2, 3 * kappa1**2 * f**4
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb08_tsai_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb08.check_tsai_to_opencv(tsai_to_opencv_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb08.check_tsai_to_opencv(tsai_to_opencv_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# The answer: $k_1 \approx -\kappa_1 f^2$ and $k_2 \approx 3\kappa_1^2 f^4$, from
# $X_d = X_u (1 - \kappa_1 r_u^2 + 3\kappa_1^2 r_u^4 - \dots)$. With $f = 70$ mm and
# $\kappa_1 = -6 \times 10^{-4}$ mm⁻², $k_1 \approx 2.94$ and $k_2 \approx 25.9$; the signs
# flip because one model distorts and the other undistorts. How good is the second-order
# conversion? Over the field of these data ($r \le 0.064$, 4.5 mm on the sensor) we compare
# Tsai's exact distortion with OpenCV's model, in pixels.

# %%
if data_dir is None:
    print(MISSING)
else:
    w = ds.load_willson(data_dir)
    t = w.truth
    k1_eq, k2_eq = ds.tsai_to_opencv(t.kappa1, t.f)
    r = np.linspace(0.0, 0.065, 200)                  # undistorted, normalised
    r_d = r * t.f
    for _ in range(100):                              # solve r_u = r_d (1 + kappa1 r_d^2) for r_d
        r_d = r * t.f / (1 + t.kappa1 * r_d**2)
    tsai_px = (r_d - r * t.f) / t.dpx                 # radial displacement, pixels
    one_term = r * k1_eq * r**2 * t.f / t.dpx
    two_terms = r * (k1_eq * r**2 + k2_eq * r**4) * t.f / t.dpx
    print(f"k1 = {k1_eq:.3f}, k2 = {k2_eq:.2f}")
    print(f"largest distortion in the field: {np.abs(tsai_px).max():.2f} px")
    print(f"largest model difference, k1 only: {np.abs(one_term - tsai_px).max():.3f} px; "
          f"k1 and k2: {np.abs(two_terms - tsai_px).max():.4f} px")

    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ax.plot(r, tsai_px, "k-", lw=2.5, label=r"Tsai, $\kappa_1 = -6\times10^{-4}$ mm$^{-2}$ (exact)")
    ax.plot(r, one_term, "--", label=f"OpenCV, $k_1 = {k1_eq:.2f}$")
    ax.plot(r, two_terms, ":", lw=2, label=f"OpenCV, $k_1 = {k1_eq:.2f}$, $k_2 = {k2_eq:.1f}$")
    ax.set_xlabel("distance from the optical axis, $r = \\sqrt{a^2 + b^2}$ (normalised)")
    ax.set_ylabel("radial displacement (px)")
    ax.set_title("the same lens in two distortion models")
    ax.legend()
    plt.show()

# %% [markdown]
# One OpenCV term misses Tsai's curve by 0.1 px at the edge — as much as the noise — and two
# terms by 0.005 px. So we refine with $k_1, k_2$ and compare with the truth converted to our
# frame and model, using the standard errors of notebook 07 as the yardstick.

# %%
if data_dir is None:
    print(MISSING)
else:
    start = ck.calibrate_projection(w.world, w.image)
    willson = {radial: refine(start, w.world, w.image, radial=radial) for radial in (0, 1, 2)}
    truth = ck.Camera(t.sx * t.f / t.dpx, t.f / t.dpy, t.Cx, t.Cy, D @ t.R, D @ t.T, k1_eq, k2_eq)
    best = willson[2]
    cov = covariance(best, w.world, w.image)
    z = parameter_deviations([best], truth, radial=2)[0] / cov.standard_errors
    print(f"RMS: pinhole {willson[0].rms:.4f} px, with k1 {willson[1].rms:.4f} px, "
          f"with k1, k2 {willson[2].rms:.4f} px; the truth itself: "
          f"{np.sqrt(np.mean(np.sum((t.project(w.world) - w.image) ** 2, axis=1))):.4f} px")
    print()
    print(f"{'parameter':<10}{'truth':>12}{'estimate':>12}{'std error':>11}{'z':>7}")
    values_true = [truth.fx, truth.fy, truth.ox, truth.oy, 0, 0, 0, *truth.T, truth.k1, truth.k2]
    values_est = [best.camera.fx, best.camera.fy, best.camera.ox, best.camera.oy, *z[4:7] * 0,
                  *best.camera.T, best.camera.k1, best.camera.k2]
    for i, name in enumerate(cov.names):
        if name.startswith("w"):
            print(f"{name:<10}{'(turn)':>12}{np.degrees(z[i] * cov.standard_errors[i]):>10.4f}d"
                  f"{np.degrees(cov.standard_errors[i]):>10.4f}d{z[i]:>7.2f}")
        else:
            print(f"{name:<10}{values_true[i]:>12.3f}{values_est[i]:>12.3f}"
                  f"{cov.standard_errors[i]:>11.3f}{z[i]:>7.2f}")

# %% [markdown]
# (For the rotation, the "estimate" column is the small turn from the true rotation to the
# estimate, in degrees.) Every parameter is within one standard error of the truth except the
# roll $w_3$, 2.5 standard errors (0.005°) off. That offset is in the data, not in our
# method: Willson's own fit with Tsai's exact model finds the same roll, $R_z = 2.0054°$
# against the true 2°. $k_1 = 2.937$ matches $-\kappa_1 f^2 = 2.94$; $k_2$ is poorly
# determined (its standard error is large: $r^4 \le 1.7 \times 10^{-5}$ in this field).
#
# Without distortion the fit is three times worse and the centre moves by 67 px to absorb the
# bending — the lesson of Heikkilä's target again. In Tsai's own units:

# %%
if data_dir is None:
    print(MISSING)
else:
    fitted = w.fitted
    rows = [("f (mm)", t.f, fitted.f, best.camera.fy * t.dpy, willson[0].camera.fy * t.dpy),
            ("sx = fx/fy", t.sx, fitted.sx, best.camera.aspect_ratio, willson[0].camera.aspect_ratio),
            ("Cx (px)", t.Cx, fitted.Cx, best.camera.ox, willson[0].camera.ox),
            ("Cy (px)", t.Cy, fitted.Cy, best.camera.oy, willson[0].camera.oy),
            ("kappa1 (1e-4/mm^2)", t.kappa1 * 1e4, fitted.kappa1 * 1e4,
             -best.camera.k1 / (best.camera.fy * t.dpy) ** 2 * 1e4, 0.0),
            ("Tz (mm)", t.T[2], fitted.T[2], best.camera.T[2], willson[0].camera.T[2])]
    print(f"{'':<20}{'truth':>10}{'Willson':>10}{'ours k1,k2':>12}{'ours pinhole':>14}")
    for name, *vals in rows:
        print(f"{name:<20}" + "".join(f"{v:>{wd}.4f}" for v, wd in zip(vals, (10, 10, 12, 14),
                                                                      strict=True)))
    angles = np.degrees(Rotation.from_matrix(D @ best.camera.R).as_euler("ZYX")[::-1])
    print(f"angles (Rx, Ry, Rz) deg: truth {np.round(t.angles_deg, 4) + 0.0}, Willson "
          f"{np.round(fitted.angles_deg, 4) + 0.0}, ours {np.round(angles, 4) + 0.0}")

# %% [markdown]
# (Our $\kappa_1$ here is the first-order conversion $-k_1/f^2$ back to Tsai's units.) Willson's
# fit and ours, each in its own distortion model, agree with each other and with the truth to
# within their uncertainties: $f$ to 0.1-0.2 %, the centre to half a pixel.

# %% [markdown]
# ## Exercise 2 — how far apart are two projection matrices? (2 points)
#
# The Merton table compared our $M$ with the published $P$ in its last column. Two projection
# matrices that differ only by a nonzero factor, positive or negative, are the same camera, so
# a useful distance must not see that factor, nor the sign. Write
# `projection_distance_student(M, P)`: bring each matrix to one standard form, unit Frobenius
# norm and the sign that notebook 05 showed to hold for every pose, and return the Frobenius
# norm of the difference. (Think about which sign rule: the world origin may lie behind the
# camera.)

# %% nbgrader={"grade": false, "grade_id": "nb08_unit_solution", "locked": false, "schema_version": 3, "solution": true}
def projection_distance_student(M, P):
    """Distance between two 3 x 4 projection matrices, blind to their scale and sign.

    Parameters
    ----------
    M, P : (3, 4) ndarray
        Nonzero multiples, of either sign, of projection matrices.

    Returns
    -------
    float
        || standard(M) - standard(P) ||_F, where standard(A) is A divided by its Frobenius
        norm and multiplied by the sign that makes its left 3 x 3 block's determinant positive.
    """
    ### BEGIN SOLUTION
    def standard(A):
        A = np.asarray(A, dtype=float)
        return np.sign(np.linalg.det(A[:, :3])) * A / np.linalg.norm(A)

    return float(np.linalg.norm(standard(M) - standard(P)))
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb08_unit_check", "locked": true, "points": 2, "schema_version": 3, "solution": false}
ck.exercises.nb08.check_projection_distance(projection_distance_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb08.check_projection_distance(projection_distance_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# ## Summary
#
# - On the Merton photographs the projection matrix method reproduces the published matrices
#   to $10^{-5}$ and the refinement reaches their reprojection error; the direct method is
#   as good as the centre it is given, and the frame's middle is 65-85 px from the real one.
# - The orthocenter of real vanishing points lands 27-78 px from the projection method's
#   centre: with one vanishing point 14 000 px away the triangle is too thin to pin $o_x$.
# - On Heikkilä's target a pinhole model stalls at 0.96 px whatever the method; $k_1, k_2$
#   bring it to 0.073 px and move the focal length and centre by tens of pixels. Look at the
#   residuals: a radial pattern means distortion.
# - Willson's truth is recovered within its standard errors once the two distortion models
#   are translated into each other ($k_1 \approx -\kappa_1 f^2$, $k_2 \approx 3\kappa_1^2
#   f^4$) and the frames are aligned ($D = \mathrm{diag}(-1, -1, 1)$).
#
# ### Self-check
#
# 1. The direct method, given the middle of the frame as its centre, fits the Merton photos with
#    an RMS of 5-8 px, the projection method with 0.2 px. What does that tell you about the camera,
#    and about the direct method?
#    <details><summary>Answer</summary>The principal point is 65-85 px from the middle of the frame;
#    the direct method is only as good as the centre it is given.</details>
# 2. A pinhole fit of a real target leaves residuals that grow with the distance from the image
#    centre and point along the radius. What is missing, and which parameters besides the residuals
#    does it corrupt?
#    <details><summary>Answer</summary>Radial distortion. Without it the focal length and the centre
#    move by tens of pixels to absorb the bending (Heikkilä: 66 px in $f$, 30 px in $o_y$).</details>
# 3. Why does an orthocenter from real building edges pin down $o_y$ well and $o_x$ badly in these
#    photos?
#    <details><summary>Answer</summary>The camera looks almost horizontally, so the vertical
#    vanishing point is some 14 000 px away and the triangle is a thin sliver: its altitudes cross at
#    a shallow angle, and a small error in a direction moves the orthocenter far sideways.</details>
# 4. Two published projection matrices differ by a factor of -3. Are they the same camera?
#    <details><summary>Answer</summary>Yes: $M$ and $cM$ project every point alike for any $c \ne 0$;
#    compare them after scaling both to unit norm with $\det M_{:,:3} > 0$.</details>
#
# ### Common mistakes (what the feedback of the exercises names)
#
# - The sign of $k_1$: Tsai's $\kappa_1$ undistorts, OpenCV's $k_1$ distorts.
# - Forgetting the units: Tsai's radius is in millimetres on the sensor, OpenCV's is
#   normalised, $r_{mm} = f\,r$.
# - Dropping the factor 3 of the second-order term, or the term itself.
# - Fixing the sign of a projection matrix by $m_{34} > 0$ (it fails when the world origin
#   is behind or beside the camera) or not at all; scaling by the last row instead of the
#   whole matrix.
#
# **What comes next.** Notebook 09 starts from the pixels themselves: finding the control
# points in an image.
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §4.1 ("run algorithms on the real data") and §2.5 for the vanishing points.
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
# - VGG, *Merton College I* multi-view data set, University of Oxford; J. Heikkilä's
#   calibration toolbox demo data (cademo); R. Willson's Tsai calibration code v3.0b3.
#
# **Further research (leaves the chapter).** The Merton College photos come with matched 3D lines
# and points from a reconstruction, not from a surveyed target. Read how the Visual Geometry
# Group computed those published matrices (the data set's page and Hartley and Zisserman,
# ch. 18-19 on auto-calibration), then take three photos of a building near you, pick a few
# dozen points whose 3D positions you can measure or look up (a floor plan, window spacing),
# and calibrate with the projection matrix method. How many points and how much 3D accuracy
# do you need to get $f_x$ to 1 %?
