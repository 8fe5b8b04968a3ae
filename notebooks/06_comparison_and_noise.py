# %% [markdown]
# # 06 — The two methods side by side, and what noise does to them
#
# We now have two ways to calibrate a camera from a 3D target: the direct parameter method
# (§2, notebooks 02-04) and the projection matrix method (§3, notebook 05). On perfect data
# they must agree (§4). Real data are not perfect: the target is built to some tolerance and
# the image points are found to some fraction of a pixel. The chapter's project (§5.2 c.iii)
# asks what 0.1 mm of 3D error and 0.5 px of image error do to the result. This notebook
# answers that question with thousands of simulated calibrations, and turns the chapter's
# guidelines (§4.1) into a checklist.
#
# **You will learn to**
#
# - state what each method assumes, and compare them on exact data (§4);
# - run a Monte Carlo study, and read a parameter's error as a **bias** and a **spread**;
# - see how the error grows with the noise and shrinks with the number of control points;
# - weigh the target's 3D tolerance against the image localisation error;
# - write a Monte Carlo experiment yourself (exercise 1) and compare the methods in words
#   (exercise 2).
#
# **You need** notebooks 03-04 (the direct method, vanishing points and the refinement of the
# image centre) and 05 (the projection matrix method).

# %% [markdown]
# > **Notation in this notebook**, and where the course uses a symbol for something else
# >
# > | symbol | here | elsewhere in the course |
# > |---|---|---|
# > | (a), (b), (c) | direct method with the true centre, with the centre from vanishing points, projection matrix (section 1) | |
# > | $\sigma_{2D}$, $\sigma_{3D}$ | the image noise per coordinate (px) and the 3D noise per coordinate (mm) | 07: $\sigma$ also the noise estimated from the residuals |
# > | $K$ | the number of Monte Carlo trials | 05, 10: the intrinsic matrix |
# > | $e_k$, $\bar e$ | the error (estimate minus truth) of trial $k$, and its mean: the **bias** | |
# > | spread, RMSE | $\sqrt{\mathrm{mean}(e_k - \bar e)^2}$ and $\sqrt{\mathrm{mean}\, e_k^2}$ | |
# > | $x'_i$ | pixels measured from the centre, $x_{im} - o_x$ (eq. 26-28) | 05: $x_i$ raw pixels |
# > | $Z_i$ | the depth of control point $i$ in the camera frame, $R_3 \cdot P_i + T_z$ | 00: $Z$ of one point |
# > | $\alpha$ | the aspect ratio $f_x/f_y$; tables print the rotation angles as "rot. angle a, b, c" | 10: Zhang's $f_x$ |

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
segments = [ck.image_segments(camera, s) for s in cube.segments]   # the three line families
print(camera)
print(f"{len(world)} control points; {sum(len(s) for s in segments)} image segments in three "
      f"families for the vanishing points")

# %% [markdown]
# ## 1. Three ways to calibrate, and what each assumes (§4)
#
# The direct method needs the image centre before it starts, so "the direct method" is really
# two methods, depending on where the centre comes from:
#
# | | (a) direct, true centre | (b) direct, centre from vanishing points | (c) projection matrix |
# |---|---|---|---|
# | image centre | **given** (an idealisation) | orthocenter of three vanishing points, refined with the estimated α (§2.6.2) | estimated with everything else |
# | aspect ratio | estimated (eq. 24) | a first guess (here 1), then estimated | estimated |
# | extra data | — | three families of parallel lines, mutually orthogonal, none parallel to the image (finite vanishing points) | — |
# | points needed | 7, not coplanar | 7, not coplanar | 6, not coplanar |
# | linear systems | N x 8, then N x 2 | the same, repeated until the centre settles | 2N x 12 |
# | model | 10 parameters | 10 parameters | 11 (the general $M$ has a skew), cut to 10 by step 7 |
#
# (Notebook 10 ends with the same comparison for every method of the course, Zhang's included:
# unknowns, minimal data and the configurations in which each has no unique answer.)
#
# Every method assumes a lens without distortion. Method (a) is the chapter's algorithm as
# stated in §2.6.1: it *assumes* a known centre. It is a fair baseline only if you have the
# centre from somewhere else; on a real camera you rarely do, and a wrong centre biases
# everything (notebook 03). Method (b) is what the chapter proposes to get the centre. Method
# (c) assumes least and estimates most.
#
# First, exact data. All three must recover the camera (§4, "results should be exactly the
# same if everything is accurate").

# %%
vanishing = [ck.vanishing_point(s) for s in segments]
exact = {                                                # short names keep the table narrow
    "(a)": ck.calibrate_direct(world, image, camera.center),
    "(b)": ck.refine_center_and_aspect_ratio(world, image, vanishing).calibration,
    "(c)": ck.calibrate_projection(world, image),
}
print(ck.comparison_table(camera, exact, digits=3))

# %% [markdown]
# All errors are zero to the printed precision. Now the chapter's noise: 0.1 mm on every 3D
# coordinate, 0.5 px on every image coordinate (and on the end points of the line segments
# that give the vanishing points). One noisy data set, all three methods:

# %%
rng = np.random.default_rng(6)
world_noisy, image_noisy = ex.add_noise(world, image, 0.1, 0.5, rng)
segments_noisy = ex.add_segment_noise(segments, 0.5, rng)
vanishing_noisy = [ck.vanishing_point(s) for s in segments_noisy]
one_draw = {
    "(a)": ck.calibrate_direct(world_noisy, image_noisy, camera.center),
    "(b)": ck.refine_center_and_aspect_ratio(world_noisy, image_noisy,
                                             vanishing_noisy).calibration,
    "(c)": ck.calibrate_projection(world_noisy, image_noisy),
}
print(ck.comparison_table(camera, one_draw, digits=2))

# %% [markdown]
# Which method won? In this draw the projection matrix method has the best $T_z$ but misses
# the centre's $o_y$ by 52 pixels; the refined direct method has the best $f_x$; and method
# (a) looks good on the centre only because it was handed the right answer. Another seed would
# tell another story. A single draw of the noise is an anecdote; to compare methods we need
# the *distribution* of each error.

# %% [markdown]
# ## 2. A Monte Carlo study
#
# The recipe is short: repeat the experiment many times with independent noise, and collect
# the results.
#
# 1. Draw the noise: each 3D coordinate gets a Gaussian error of 0.1 mm, each image coordinate
#    one of 0.5 px (`ex.add_noise`).
# 2. Calibrate the noisy data with each method.
# 3. Record every parameter's error, estimate minus truth.
#
# From the $K$ errors $e_1, \dots, e_K$ of one parameter we read three numbers: the **bias**
# $\bar e = \frac1K \sum e_k$ (does the method err on one side?), the **spread**
# $\sigma = \sqrt{\frac1K \sum (e_k - \bar e)^2}$ (how far does one calibration scatter?) and
# the **RMS error** $\sqrt{\frac1K \sum e_k^2}$, which combines them:
# $\mathrm{RMSE}^2 = \bar e^2 + \sigma^2$.
#
# Section 2.1 writes such a loop out. For the big studies we let `ex.monte_carlo` do it: it
# runs the same steps of each method on a whole stack of noisy data sets at once (numpy's SVD
# and solvers accept arrays of matrices), and gives the same cameras as calling
# `ck.calibrate_direct`, `ck.refine_center_and_aspect_ratio` and `ck.calibrate_projection`
# trial by trial. `ex.cube_study` runs all three methods with the same noise.
#
# **Predict first.** Over 2000 draws, which method will have the smallest spread in $f_x$,
# and will any of them err on one side (a bias clearly away from zero)? Which will have the
# best rotation?

# %%
studies = ex.cube_study(pixel_noise=0.5, world_noise=0.1, trials=2000, seed=0)
print(ex.summary_table(studies, stats=("bias", "spread")))

# %% [markdown]
# (For `R`, the "error" is the angle of the rotation that takes the estimate to the truth,
# always positive, so its bias is simply its mean size.)

# %%
fig, axes = plt.subplots(2, 3, figsize=(11, 7))
ex.plot_error_histograms(axes, studies, parameters=("fx", "fy", "ox", "oy", "Tz", "R"),
                         legend="short")
for ax in axes.flat:                       # head room: the legend sits above the peaks
    ax.set_ylim(0, 1.6 * ax.get_ylim()[1])
    ax.legend(fontsize=8, loc="upper left")
fig.legend(handles=[plt.Rectangle((0, 0), 1, 1, color=ex.method_color(name), alpha=0.5)
                    for name in studies], labels=list(studies), loc="outside lower center",
           ncol=3, fontsize=10)
fig.suptitle("2000 calibrations with 0.1 mm 3D and 0.5 px image noise: the error of each "
             "parameter")
plt.show()

# %% [markdown]
# What the study says:
#
# - **Focal lengths and distance.** The projection matrix method is unbiased: its $f_x$ error
#   is centred on zero with a spread of about 30 px (3 %). The direct method is biased
#   *low*, by about 40 px in $f_x$ and 180 mm in $T_z$, with a spread that is larger too
#   (38 px). Section 2.1 takes that bias apart.
# - **Image centre.** The vanishing points pin the centre down to about 20-25 px here, no
#   better than the projection matrix method does. Method (a) has no error in the centre at
#   all — by construction.
# - **Rotation.** Method (a) has the best rotation (0.4° on average): knowing the centre is
#   worth a lot. Without that gift, (b) and (c) both miss by about 1.6°.
# - **Failures.** A few trials of (b) fail: the first centre, from the guess α = 1 instead of
#   0.75, is about 300 px off, and with noise the direct method at that centre sometimes puts
#   a point behind the camera; `ck.refine_center_and_aspect_ratio` then raises.
#
# ### 2.1 Where the direct method's bias comes from: a Monte Carlo loop by hand
#
# The last step of the direct method, eq. (28), solves for $T_z$ and $f_x$ from one row per
# point, $x'_i\,T_z + (R_1 \cdot P_i + T_x)\, f_x = -x'_i\,(R_3 \cdot P_i)$, with $R$ and
# $T_x$ from the earlier steps. Two things in it are noisy: the image coordinate $x'_i$ and
# the $R$, $T_x$ estimated from the same data. Which one makes $f_x$ too small? An experiment
# can tell them apart: solve eq. (28) in four ways on the same noisy data sets,
#
# 1. with the **true** $R$ and $T_x$ but the noisy $x'$ (and noisy 3D points);
# 2. with the noisy data's $R$ and $T_x$ but the **exact** $x'$ and 3D points;
# 3. the full direct method, everything noisy;
# 4. as 1, but with the normal equations corrected for the noise (below).
#
# The loop below is a whole Monte Carlo study: draw, calibrate, record, and average at the
# end.

# %%
def eq28(world, image, R, Tx, sigma=0.0):
    """T_z, f_x from eq. (28) by its normal equations, optionally corrected for noise sigma."""
    x = image[:, 0] - camera.ox                       # x' (the true centre is known here)
    A = np.column_stack([x, world @ R[0] + Tx])
    b = -x * (world @ R[2])
    AtA, Atb = A.T @ A, A.T @ b
    AtA[0, 0] -= len(x) * sigma**2                    # the noise's share of sum(x'^2)
    Atb[0] += sigma**2 * np.sum(world @ R[2])         # ... and of -sum(x'^2 R_3.P)
    return np.linalg.solve(AtA, Atb)


trials = 1000
rng = np.random.default_rng(28)
found = np.empty((4, trials, 2))                      # (variant, trial, (T_z, f_x))
for k in range(trials):
    world_k, image_k = ex.add_noise(world, image, 0.1, 0.5, rng)
    direct_k = ck.calibrate_direct(world_k, image_k, camera.center).camera
    found[0, k] = eq28(world_k, image_k, camera.R, camera.T[0])
    found[1, k] = eq28(world, image, direct_k.R, direct_k.T[0])
    found[2, k] = direct_k.T[2], direct_k.fx
    found[3, k] = eq28(world_k, image_k, camera.R, camera.T[0], sigma=0.5)

variants = ["1. true R, T_x; noisy x'", "2. noisy R, T_x; exact x'", "3. the full method",
            "4. as 1, noise-corrected"]
ratio_true = camera.fx / camera.T[2]
print(f"{'eq. (28) solved with':<28}{'f_x bias':>10}{'T_z bias':>10}{'f_x/T_z bias':>14}")
for name, (tz, fx) in zip(variants, found.transpose(0, 2, 1), strict=True):
    print(f"{name:<28}{np.mean(fx) - camera.fx:>7.1f} px{np.mean(tz) - camera.T[2]:>7.0f} mm"
          f"{100 * (np.mean(fx / tz) / ratio_true - 1):>12.2f} %")

# %% [markdown]
# Read the table row by row.
#
# - **The noisy $x'$ alone** (row 1) already gives about -28 px, two thirds of the full bias,
#   although $R$ and $T_x$ are exact. The reason is where $x'$ sits: it multiplies the
#   unknown $T_z$. Least squares minimises the algebraic residual of eq. (28), and with noise
#   $n_i$ in $x'_i$ that residual gains $n_i\,(T_z + R_3 \cdot P_i) = n_i Z_i$, the noise
#   times the point's *depth*, whose expected square summed over the points is
#   $\sigma^2 \sum_i Z_i^2$. The fit pays for depth, so it pulls $T_z$ down (the correction in
#   `eq28` above removes exactly this term, both its $T_z^2$ and its $T_z\,R_3 \cdot P_i$ part).
#   The data pin down the *ratio* $f_x/T_z$ (it sets the size of the cube's image: its bias
#   is a tenth of a per cent), so $f_x$ comes down with $T_z$.
# - **Errors in $R$ and $T_x$ alone** (row 2), with exact $x'$, give about -18 px more.
# - **Together** (row 3) they make the -40 px of the study above.
# - **Remove the noise's share** from the normal equations, $\sum x_i'^2$ overestimates
#   $\sum x_i^2$ by $N\sigma^2$ on average, and the bias of row 1 drops from about -28 to
#   about +3 px (row 4): that term was the cause. (The correction needs $\sigma$, and it does
#   not touch the part that comes from $R$ and $T_x$.)
#
# **What this means for §4.** The chapter suggests that the direct method, with its smaller
# systems (N x 8, then N x 2, after the centre), may be more robust than one 2N x 12 system.
# For the chapter's own setup the evidence says otherwise: splitting the problem hands the
# errors of the early steps ($R$, $T_x$) to the last one, whose noisy coefficient biases $f_x$
# and $T_z$ by several per cent, while the projection matrix method is unbiased and has the
# smaller spread. Small systems are not by themselves robust ones; only a study like this one
# can tell.
#
# Relative errors of several per cent in $f_x$ and $T_z$ from half a pixel of noise may look
# alarming. They have a simple cause: the cube is 1 m across and 4.4 m away, so moving the
# camera back while zooming in changes the image very little. The two errors move together:

# %%
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for name in ("direct (true centre)", "projection"):
    e = studies[name].errors()
    ax.plot(e["Tz"], e["fx"], ".", ms=2, alpha=0.4, color=ex.method_color(name), label=name)
ax.set_xlabel("error of $T_z$ (mm)")
ax.set_ylabel("error of $f_x$ (px)")
ax.set_title("Focal length and distance err together")
ax.legend(markerscale=5)
plt.show()
for name in ("direct (true centre)", "projection"):
    r = studies[name]
    e = r.errors()
    ratio = r.fx / r.T[:, 2]
    truth = camera.fx / camera.T[2]
    spread_ratio, spread_fx = np.std(ratio) / truth, np.std(r.fx) / camera.fx
    print(f"{name:<22} correlation {np.corrcoef(e['fx'], e['Tz'])[0, 1]:.4f}; "
          f"f_x/T_z known to {100 * spread_ratio:.2f} %, f_x alone to {100 * spread_fx:.1f} % "
          f"({spread_fx / spread_ratio:.0f} x worse)")

# %% [markdown]
# The ratio $f_x/T_z$, which sets the size of the cube's image, is known to a few tenths of a
# per cent: over 20 times better than $f_x$ alone for the direct method with the true
# centre, 7 times better for the projection matrix method (which also has to find the
# centre). Only the perspective differences
# across the cube's depth separate the two, and those are small from 4.4 m. A closer camera
# or a deeper target would separate them better.

# %% [markdown]
# ## 3. Error against the noise level
#
# How do the errors scale with the image noise? Each point of the figure is a study of 500
# trials (the 3D noise stays at 0.1 mm).
#
# **Predict first.** Double the noise: what happens to the projection method's RMSE of $f_x$,
# and to the direct method's bias?

# %%
levels = [0.1, 0.2, 0.5, 1.0, 2.0]
methods = {"direct (true centre)": ("direct", None),
           "direct (refined centre)": ("direct", "refine"),
           "projection": ("projection", None)}
noise_sweeps = {name: ex.error_vs_noise(camera, cube, levels, "pixel", m, trials=500, seed=1,
                                        center=c)
                for name, (m, c) in methods.items()}
fig, axes = plt.subplots(1, 3, figsize=(11, 4.0))
ex.plot_sweep(axes[0], noise_sweeps, "fx", logx=True, title="RMSE of $f_x$")
ex.plot_sweep(axes[1], {k: v for k, v in noise_sweeps.items() if "true" not in k}, "ox",
              logx=True, title="RMSE of $o_x$")
ex.plot_sweep(axes[2], noise_sweeps, "fx", show="bias", logx=True, title="|bias| of $f_x$")
plt.show()
print("failed trials of (b) at each level:", noise_sweeps["direct (refined centre)"].failed)
bias = np.abs(noise_sweeps["direct (true centre)"].bias["fx"])
print("image noise (px):              ", levels)
print("|bias| of f_x, (a) (px):       ", np.round(bias, 1))
print("growth from one level to the next:", np.round(bias[1:] / bias[:-1], 1))

# %% [markdown]
# On log-log axes a straight line of slope 1 means "error proportional to noise". The
# projection matrix method follows it closely: twice the noise, twice the error; 0.1 px would
# give about 6 px in $f_x$. Its bias stays negligible. The direct method's bias grows about
# with the *square* of the noise up to 0.5 px (slope 2 in the right panel): harmless at
# 0.1 px, dominant from 0.5 px on. Beyond that it grows more slowly, as the printed ratios
# show: doubling the noise from 0.5 to 1 px multiplies it by 3.5 rather than 4, and less again
# from 1 to 2 px. Method (b) also fails more and more
# often (the counts above): with 2 px of noise the refinement breaks down in one trial out of
# seven.

# %% [markdown]
# ## 4. Error against the number of control points
#
# More control points average the noise down. To keep the rest of the experiment fixed we
# keep the cube and refine its chessboards: $k$ squares per side give $2(k-1)^2$ inner corners
# on the two faces, spread over the same part of the image.
#
# **Predict first.** From 8 to 162 points, by what factor should an average of independent
# errors improve? Will the direct method's bias shrink as well, or only its spread?

# %%
point_sweeps = {name: ex.error_vs_points(camera, (3, 4, 5, 6, 8, 10), m, trials=500, seed=2,
                                         center=c)
                for name, (m, c) in methods.items()}
fig, axes = plt.subplots(1, 2, figsize=(10, 4.0))
ex.plot_sweep(axes[0], point_sweeps, "fx", logx=True, title="RMSE of $f_x$")
ex.plot_sweep(axes[1], {k: v for k, v in point_sweeps.items() if "true" not in k}, "ox",
              logx=True, title="RMSE of $o_x$")
n = point_sweeps["projection"].x
guide = point_sweeps["projection"].rmse["fx"][2] * np.sqrt(n[2] / n)
axes[0].plot(n, guide, "k:", label=r"$\propto 1/\sqrt{N}$")
axes[0].legend()
plt.show()
print("number of points:           ", n.astype(int))
print("failed trials of (b), of 500:", point_sweeps["direct (refined centre)"].failed)
for name, sweep in point_sweeps.items():
    first, last = sweep.rmse["fx"][0], sweep.rmse["fx"][-1]
    print(f"RMSE of f_x, {name:<24} {first:5.0f} px at 8 points, {last:4.0f} px at 162: "
          f"{first / last:.1f} x better")

# %% [markdown]
# The projection matrix method improves like $1/\sqrt N$, the rate of an average of $N$
# independent errors: 162 points instead of 32 cut its $f_x$ error from about 30 to 11 px.
# The direct method improves just as much: from 8 to 162 points both gain a factor of about
# 7.6 in $f_x$ (the last lines above), because its bias shrinks with more points too; it
# stays more than twice as large as the projection method's error throughout. Its centre
# from the vanishing points hardly improves with more control points (from about 32 to 21 px
# between 8 and 162 points): it depends mostly on the line segments, not on the corners. And
# with only 8 points method (b) fails in about 40 % of the trials: a cautionary tale for the
# chapter's minimum of 7.

# %% [markdown]
# ## 5. 3D tolerance against 2D localisation error
#
# The chapter's rule of thumb (§1.1): build the target one or two orders of magnitude more
# accurately than the accuracy you want. How do the two error sources compare? The grid
# below is the RMSE of $f_x$ (projection matrix method, 300 trials per cell) for 3D errors up
# to 8 mm and image errors up to 2 px.
#
# **Predict first.** With the chapter's 0.1 mm and 0.5 px, how much of the $f_x$ error comes
# from the 0.1 mm? (Hint: how many millimetres of the cube does one pixel cover at 4 m?)

# %%
world_levels = np.array([0.0, 0.5, 1.0, 2.0, 4.0, 8.0])
pixel_levels = np.array([0.05, 0.25, 0.5, 1.0, 1.5, 2.0])
grid = ex.tolerance_grid(camera, world, world_levels, pixel_levels, "fx", "projection",
                         trials=300, seed=3)
mm_per_px = camera.T[2] / camera.fx                     # a pixel, seen at the cube's distance
fig, ax = plt.subplots(figsize=(7, 5))
ex.plot_tolerance_grid(ax, grid, world_levels, pixel_levels, parameter="fx")
ax.plot(pixel_levels, mm_per_px * pixel_levels, "w--", lw=1.5)
ax.text(0.1, 7.3, f"dashed: 3D error = {mm_per_px:.1f} mm/px x image error", color="white",
        fontsize=9)
plt.show()
print(f"one pixel at {camera.T[2] / 1000:.1f} m covers {mm_per_px:.1f} mm of the cube")
print(f"RMSE of f_x: 0.1 mm and 0.5 px -> {ex.monte_carlo(camera, world, 'projection', 0.5, 0.1, 2000, 4).rmse['fx']:.1f} px; "
      f"0 mm and 0.5 px -> {ex.monte_carlo(camera, world, 'projection', 0.5, 0.0, 2000, 4).rmse['fx']:.1f} px")

# %% [markdown]
# The contours are roughly ellipses: the two sources add like independent errors,
# $\mathrm{RMSE}^2 \approx (a\,\sigma_{2D})^2 + (b\,\sigma_{3D})^2$. Along the dashed line they
# contribute equally, and that line is where a 3D error equals the image error times the size
# of a pixel on the cube, $Z/f_x \approx 4.3$ mm. So at this distance the chapter's 0.1 mm of
# tolerance is worth only 0.02 px — negligible next to 0.5 px of localisation error, as the
# two printed numbers confirm. The rule of thumb in numbers: the 3D tolerance matters once it
# approaches $\sigma_{2D} \cdot Z/f$; keep it well below that.

# %% [markdown]
# ## 6. Try it: noise and point count
#
# The histogram of $f_x$, live: it shows at once the direct method's bias and the projection
# method's narrower spread (section 2 has the other parameters). Each move of a slider runs
# fresh Monte Carlo studies of 500 trials per method (`ex.cube_study`). Method (b) is not in
# it: it repeats the direct method until the centre settles, too slow to follow a slider;
# sections 3 and 4 show how it fares with noise and with the number of points.
#
# **Predict, then run.** Before you touch the sliders, write down what you expect:
#
# 1. The image noise goes from 0.5 to 1 px. By what factor does the projection method's spread
#    grow, and the direct method's bias?
# 2. With no image noise at all, how much 3D noise gives histograms as wide as 0.5 px does?
# 3. From 5 squares per side (32 points) down to 3 (8 points): which method suffers more?
#
# <details><summary>What the widget shows</summary>
#
# 1. The spread doubles (errors proportional to the noise, section 3); the bias grows by
#    about 3.5, a little less than the square of the noise would give (section 3's ratios).
# 2. About 2 mm: one pixel covers some 4 mm of the cube at this distance (section 5).
# 3. Both spreads roughly triple, and the direct method's bias grows several times: few
#    points hurt the direct method more.
# </details>
#
# First the figure for the chapter's values, for readers without a running kernel:

# %%
study_figure = ck.plotting.LiveFigure(figsize=(8.0, 4.4))   # axes drawn again only on a new range


study_trials = 500                                         # per method and per move


def show_study(pixel_noise=0.5, world_noise=0.1, squares=5):
    trials = study_trials
    found = ex.cube_study(pixel_noise, world_noise, squares, trials=trials, seed=0,
                          methods=["direct (true centre)", "projection"])
    n_points = 2 * (squares - 1) ** 2
    failed = sum(r.n_failed for r in found.values())
    ex.plot_study_figure(found, ("fx",), width=8.0, live=study_figure,
                         title=f"{n_points} control points, {world_noise:g} mm 3D noise, "
                               f"{pixel_noise:g} px image noise, {trials} trials per method"
                               + (f" ({failed} failed)" if failed else ""))
    study_figure.show()


show_study()

# %% tags=["nbval-ignore-output"]
study_widget = ck.widgets.interact(
    show_study,
    pixel_noise=widgets.FloatSlider(value=0.5, min=0.0, max=3.0, step=0.1,
                                    description="image (px)", continuous_update=False),
    world_noise=widgets.FloatSlider(value=0.1, min=0.0, max=5.0, step=0.1,
                                    description="3D (mm)", continuous_update=False),
    squares=widgets.IntSlider(value=5, min=3, max=10, description="squares/side",
                              style={"description_width": "initial"},
                              continuous_update=False))

# %% [markdown]
# Things to try: set the image noise to 0 and raise the 3D noise until the histograms look
# like those at 0.5 px (about 2 mm, section 5). Go to 3 squares per side (8 points) and watch
# both spreads triple (the projection method's from about 30 to 85 px) and the direct
# method's bias grow several times. Raise the image noise to 2 px and watch the direct method's $f_x$
# slide away from zero while the projection method's stays centred.

# %% [markdown]
# ## 7. Exercise 1 (3 points): the statistics of a Monte Carlo study
#
# Section 2.1 drew the noise and solved eq. (28) trial by trial; `ex.monte_carlo` does whole
# studies at once. Now do the other half of a study yourself, for the projection matrix
# method: you receive $K$ data sets that were already made noisy, `worlds[k]` and `images[k]`,
# the true camera, and the name of one parameter. How well does the method estimate that
# parameter on such data? Answer with the three numbers of section 2, computed from these $K$
# data sets alone.
#
# Conventions (the grader holds you to them): an error is estimate minus truth, in the unit
# `ck.parameter_errors` uses for that parameter (pixels, mm, degrees for the angles and for
# `"R"`, the angle of the rotation between estimate and truth); the spread divides by $K$, as
# section 2 does; return the tuple `(bias, spread, rmse)`, in that order, as floats. Neither
# `ex.monte_carlo` nor `ex.cube_study` counts: the point is to see what they do inside.

# %% nbgrader={"grade": false, "grade_id": "nb06_monte_carlo_solution", "locked": false, "schema_version": 3, "solution": true}
def error_statistics_student(camera, worlds, images, parameter):
    """Bias, spread and RMS error of one parameter of the projection matrix method.

    Parameters
    ----------
    camera : ck.Camera
        The true camera.
    worlds : (K, N, 3) array
        K noisy copies of the control points (mm).
    images : (K, N, 2) array
        Their K noisy images (px).
    parameter : str
        A key of ck.parameter_errors: "fx", "fy", "ox", "oy", "aspect_ratio", "alpha",
        "beta", "gamma" (degrees), "Tx", "Ty", "Tz" (mm) or "R" (degrees).

    Returns
    -------
    (bias, spread, rmse) : three floats, in the parameter's unit
    """
    ### BEGIN SOLUTION
    e = np.array([ck.parameter_errors(ck.calibrate_projection(w, i), camera)[parameter]
                  for w, i in zip(worlds, images, strict=True)])
    return float(e.mean()), float(e.std()), float(np.sqrt(np.mean(e**2)))
    ### END SOLUTION


# %% nbgrader={"grade": true, "grade_id": "nb06_monte_carlo_check", "locked": true, "points": 3, "schema_version": 3, "solution": false}
ck.exercises.nb06.check_rms_error(error_statistics_student)
### BEGIN HIDDEN TESTS
ck.exercises.nb06.check_rms_error(error_statistics_student, hidden=True)
### END HIDDEN TESTS

# %% [markdown]
# The library's batched study gives the same kind of numbers for 200 trials of its own;
# $\mathrm{RMSE}^2 = \mathrm{bias}^2 + \mathrm{spread}^2$ holds for every parameter:

# %%
study = ex.monte_carlo(camera, world, "projection", 0.5, 0.1, trials=200, seed=1)
for name in ("fx", "beta"):
    b, sd, rmse = study.bias[name], study.spread[name], study.rmse[name]
    print(f"{name:<5} bias {b:+7.3f}, spread {sd:6.3f}, RMSE {rmse:6.3f} {ex.UNITS[name]}; "
          f"RMSE^2 = bias^2 + spread^2: {np.isclose(rmse**2, b**2 + sd**2)}")

# %% [markdown]
# ## 8. Exercise 2 (written, 3 points): compare the methods
#
# In a short paragraph or a list, compare the direct parameter method (with the centre from
# vanishing points) and the projection matrix method for the chapter's setup: what each
# assumes, which parameters each estimates better under 0.1 mm / 0.5 px of noise and why,
# and which you would use to calibrate a real camera with this cube. Use numbers from the
# studies above.

# %% [markdown] nbgrader={"grade": true, "grade_id": "nb06_written_comparison", "locked": false, "points": 3, "schema_version": 3, "solution": true}
# **Model answer.**
#
# *Assumptions.* Both assume a pinhole camera without lens distortion and a non-coplanar
# target. The direct method needs the image centre first; from vanishing points that requires
# three families of mutually orthogonal parallel lines with finite vanishing points, and an
# initial aspect ratio, which it then refines by alternating with the calibration (§2.6.2).
# The projection matrix method needs only six or more point pairs; it estimates all ten
# parameters at once (from an eleven-parameter $M$ that allows skew) and needs a sign rule
# that holds for any pose (the determinant).
#
# *Accuracy at 0.1 mm / 0.5 px.* The projection matrix method is unbiased in $f_x$, $f_y$
# and $T_z$ (biases of 0.2 px and about 2 mm against spreads of about 30 px and 140 mm),
# while the direct method's are biased low by about 40 px and 180 mm: in its last step,
# eq. (28), the noisy $x'$ multiplies the unknown $T_z$, the algebraic cost then penalises
# depth and pulls $T_z$ down, and $f_x$ follows because the data fix $f_x/T_z$ (errors of
# $R$, $T_x$ from the earlier steps add to it). Its RMS error in $f_x$ is therefore almost
# twice as large (about 56 against 30 px), and the gap widens with the noise (the bias grows
# with its square). The
# centre is found to 20-30 px by either route. The rotation is similar for both (about 1.6°)
# unless the true centre is handed to the direct method, which then gets 0.4°: the centre,
# not the method, limits the rotation. The ratio $f_x/T_z$ is well determined by both; $f_x$
# and $T_z$ separately are not, because the target is small and far away. More points help
# both methods by about the same factor.
#
# *Robustness.* The refinement of the direct method fails in some trials (the first centre,
# from α = 1, is about 300 px off), often with few points or more noise; the projection method
# did not fail in any of these studies. So §4's suggestion that the direct method's smaller
# systems may be more robust is not borne out here.
#
# *Choice.* For this cube: the projection matrix method, with Hartley normalisation and the
# determinant sign rule, perhaps followed by a non-linear refinement of the reprojection error
# (notebook 07). The direct method is worth its extra assumptions only when the image centre is
# known independently.

# %% [markdown]
# ## 9. The chapter's guidelines as a checklist (§4.1)
#
# The chapter ends its comparison with advice for calibrating in practice. Here it is as a
# checklist, with where this course did each step — and what the studies above add.
#
# - [x] **Pick a well-known technique, or a few.** The direct parameter method (notebooks
#   02-04) and the projection matrix method (05); compare them (this notebook).
# - [x] **Design and build a target with known 3D points.** The cube with 16 + 16 corners
#   (notebook 00). Make its tolerance small next to (localisation error) x (distance / focal
#   length): about 4 mm per pixel here, so 0.1 mm is plenty (section 5).
# - [x] **Know which parameters you need.** If a projection matrix is all you need (to
#   project points, or for stereo), the decomposition can be skipped (§4).
# - [x] **Run the algorithms on ideal simulated data:** a virtual camera with known
#   parameters, images generated from the 3D data, then calibration (notebooks 00-05 and
#   section 1 here). Every method must return the truth to rounding error.
# - [x] **Add noise to the simulated data to test robustness** — not once, but as a Monte Carlo
#   study with bias and spread (sections 2-6).
# - [ ] **Run the algorithms on real images of the target.** Notebook 08 calibrates from
#   published real data, and notebook 09 finds the control points in the pixels.
# - [ ] **If the results are poor:** check the distribution of the control points (more points
#   spread over a deeper target separate $f$ from $T_z$, sections 2 and 4), check the 3D and 2D accuracy
#   (section 5), check the robustness of the algorithm (the direct method's bias, the
#   refinement's failures), and if need be develop your own.

# %% [markdown]
# ## Summary
#
# - On exact data the three approaches agree with the truth; they differ in what they assume:
#   a known centre (a), orthogonal line families and an initial aspect ratio (b), nothing
#   beyond six non-coplanar points (c).
# - A Monte Carlo study turns "the error" into a distribution: bias, spread, and RMSE² = bias²
#   + spread². `ex.monte_carlo` runs thousands of trials at once.
# - At the chapter's 0.1 mm / 0.5 px the projection matrix method is unbiased, with about 3 %
#   spread in $f_x$ and $T_z$; the direct method is biased low, more so as the noise grows.
#   Focal length and distance err together; their ratio is known far better than either.
# - Errors grow in proportion to the image noise and fall like $1/\sqrt N$ with the number of
#   points (for the projection method).
# - A 3D tolerance counts like an image error of tolerance / (distance / focal length) pixels:
#   here 0.1 mm is 0.02 px.
#
# ### Self-check
#
# 1. A study of 2000 trials gives an $f_x$ bias of -40 px and a spread of 38 px. What is the RMS
#    error, and which of the two would more trials make smaller?
#    <details><summary>Answer</summary>$\sqrt{40^2 + 38^2} \approx 55$ px. More trials make neither
#    smaller: they only pin down the bias and the spread more precisely. More *control points* shrink
#    both (section 4: the direct method's error falls by 7.6 times from 8 to 162 points, bias
#    included), and so does less noise; only a better estimator (or the noise correction of section
#    2.1) removes the bias at a given noise and number of points.</details>
# 2. Why does noise in $x'$ make the direct method's $T_z$ too *small*, and not just noisier?
#    <details><summary>Answer</summary>In eq. (28) $x'_i$ multiplies the unknown $T_z$, so the
#    algebraic residual of each point contains its noise times its depth, $n_i Z_i$, with expected
#    square $\sigma^2 \sum_i Z_i^2$; least squares lowers that term by lowering $T_z$, and $f_x$
#    follows because the image fixes $f_x/T_z$.</details>
# 3. The ratio $f_x/T_z$ is known to 0.2-0.4 %, $f_x$ alone only to 3-4 %. What about the target
#    and the pose causes that, and what would you change?
#    <details><summary>Answer</summary>The cube is 1 m deep and 4.4 m away: a longer lens further
#    away gives almost the same image. A closer camera, a deeper target or a wider lens separates the
#    two.</details>
# 4. Your target's corners are accurate to 1 mm and the camera is 4 m away with $f_x \approx 930$
#    px. Is the 3D tolerance or 0.5 px of localisation error the larger problem?
#    <details><summary>Answer</summary>One pixel covers $Z/f_x \approx 4.3$ mm at the cube, so 1 mm
#    is worth about 0.23 px: smaller than 0.5 px, but no longer negligible (they add like independent
#    errors).</details>
#
# ### Common mistakes (what the feedback of exercise 1 names)
#
# - The spread with $1/(K-1)$ (`ddof=1`) where the text defines it with $1/K$.
# - The size of the bias, or truth minus estimate: the bias is the signed mean of estimate
#   minus truth.
# - The spread, the mean absolute error or the mean square reported as the RMS error.
# - Converting angle errors to degrees again: `ck.parameter_errors` gives degrees.
# - Calibrating one data set K times, or with the direct method.
# - Reading a single noisy draw as the answer: one draw is an anecdote (section 1).
#
# **What comes next.** Both methods stop at the solution of a linear system, which is not the
# same as the camera that best explains the pixels. Notebook 07 refines the linear result by
# minimising the reprojection error, adds lens distortion, and asks how precise the result can
# be at best; notebooks 08 and 09 then turn to real data.
#
# ## References
#
# - The chapter, *Camera calibration* (`../shared/chapter/camera-calibration-chapter.txt`): §4 (the comparison and §4.1's guidelines) and §5.2 c.iii.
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
# **Further research (leaves the chapter).** Zhang's paper (section 5.1) runs the same kind of
# study for his planar method: the error of $f_x$, $f_y$ and $u_0$ against the corner noise
# from 0.1 to 1.5 px, and against the number of views and the angle between board and image.
# Reproduce his two figures with `planar.views_homographies` and `ck.calibrate_planar`
# (notebook 10) and compare the planar method's error at 0.5 px with the cube's projection
# matrix method above: how many views of a board buy the accuracy of one photo of the cube?
