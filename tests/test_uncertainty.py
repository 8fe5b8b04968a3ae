"""Tests of calibkit.beyond.uncertainty: covariance, standard errors, the Cramér-Rao bound, and a
seeded
Monte Carlo check of the bound on the chapter cube."""

import dataclasses
import importlib
import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import calibkit as ck
from calibkit import uncertainty as un

rf = importlib.import_module("calibkit.beyond.refine")


@pytest.fixture(scope="module")
def cube():
    return ck.calibration_cube().points


@pytest.fixture(scope="module")
def truth():
    return ck.chapter_camera()


@pytest.fixture(scope="module")
def fitted(cube, truth):
    rng = np.random.default_rng(21)
    image = truth.project(cube) + rng.normal(0, 0.5, (len(cube), 2))
    return rf.refine(ck.calibrate_projection(cube, image), cube, image), image


# ------------------------------------------------------------------------------ covariance


def test_covariance_is_sigma_hat_squared_times_inverse_normal_matrix(cube, fitted):
    res, image = fitted
    cov = un.covariance(res, cube, image)
    J = res.info["jacobian"]
    dof = 2 * len(cube) - 10
    sigma2 = np.sum(res.residuals**2) / dof
    np.testing.assert_allclose(cov.matrix, sigma2 * np.linalg.inv(J.T @ J), rtol=1e-6)
    assert cov.dof == dof == 54
    assert cov.sigma == pytest.approx(np.sqrt(sigma2))
    assert cov.names == rf.parameter_names(0)
    assert cov.kind == "estimate"
    np.testing.assert_allclose(cov.matrix, cov.matrix.T)
    assert np.all(np.linalg.eigvalsh(cov.matrix) > 0)
    np.testing.assert_allclose(np.diag(cov.correlation()), 1.0)
    assert un.standard_errors(res, cube, image) == cov.as_dict()


def test_radial_defaults_to_the_calibrations(cube, truth):
    cam = ck.chapter_camera(distance=2500).replace(k1=-0.4)
    image = cam.project(cube) + np.random.default_rng(2).normal(0, 0.2, (len(cube), 2))
    res = rf.refine(ck.calibrate_projection(cube, image), cube, image, radial=1)
    cov = un.covariance(res, cube, image)
    assert cov.names[-1] == "k1" and cov.dof == 64 - 11
    assert un.covariance(res, cube, image, radial=0).names[-1] == "Tz"


def test_noise_estimate_is_unbiased(cube, truth):
    rng = np.random.default_rng(4)
    exact = truth.project(cube)
    images = exact + rng.normal(0, 0.5, (400,) + exact.shape)
    out = rf.refine_batch(None, cube, images)
    sigma2 = out["rms"] ** 2 * len(cube) / (2 * len(cube) - 10)
    # E[sigma_hat^2] = sigma^2; 400 trials of 54 dof: relative std 0.01
    assert np.mean(sigma2) == pytest.approx(0.25, rel=0.04)


def test_table_reports_three_sigma_in_chapter_parameters(cube, fitted):
    res, image = fitted
    cov = un.covariance(res, cube, image)
    text = un.uncertainty_table(res, cube, image)
    assert text == cov.table()
    lines = text.splitlines()
    assert "+/- 3 sigma" in lines[0]
    labels = [line.split()[0] for line in lines[2:-1]]
    assert labels == ["fx", "fy", "fx/fy", "ox", "oy", "rot.", "rot.", "rot.", "Tx", "Ty", "Tz"]
    fx_row = lines[2].split()
    assert float(fx_row[2]) == pytest.approx(res.camera.fx, abs=1e-4)
    assert float(fx_row[4]) == pytest.approx(3 * cov.as_dict()["fx"], abs=1e-4)
    assert re.search(r"noise sigma = \d\.\d{4} px per coordinate \(estimated from the residuals, "
                     r"54 degrees of freedom\)", lines[-1])


def test_chapter_parameters_propagate_to_angles_and_aspect_ratio(cube, fitted):
    res, image = fitted
    cov = un.covariance(res, cube, image)
    names, values, C = cov.chapter_parameters()
    assert names[:3] == ("fx", "fy", "aspect_ratio")
    np.testing.assert_allclose(values[4:7] if False else values[5:8],
                               res.camera.angles(degrees=True))
    # aspect ratio: var(fx/fy) by the delta rule
    fx, fy = res.camera.fx, res.camera.fy
    g = np.array([1 / fy, -fx / fy**2])
    assert C[2, 2] == pytest.approx(g @ cov.matrix[:2, :2] @ g, rel=1e-9)
    # angles: sample small turns w ~ N(0, Sigma_w) and compare the spread of the angles
    rng = np.random.default_rng(8)
    w = rng.multivariate_normal(np.zeros(3), cov.matrix[4:7, 4:7], 20000)
    R = Rotation.from_rotvec(w).as_matrix() @ res.camera.R
    angles = np.degrees(Rotation.from_matrix(R).as_euler("xyz"))
    sample = np.cov(angles.T)
    np.testing.assert_allclose(np.sqrt(np.diag(sample)), np.sqrt(np.diag(C[5:8, 5:8])),
                               rtol=0.03)


# ----------------------------------------------------------------------------- the bound


def test_bound_scales_with_sigma_squared_and_knowledge_helps(cube, truth):
    b1 = un.cramer_rao_bound(truth, cube, 1.0)
    b2 = un.cramer_rao_bound(truth, cube, 0.5)
    np.testing.assert_allclose(b2.matrix, 0.25 * b1.matrix)
    assert b1.kind == "bound" and b1.dof is None
    known = un.cramer_rao_bound(truth, cube, 1.0, fixed=("ox", "oy"))
    assert known.names == ("fx", "fy", "w1", "w2", "w3", "Tx", "Ty", "Tz")
    full = b1.as_dict()
    for name, se in known.as_dict().items():
        assert se <= full[name] * (1 + 1e-12)
    assert "held fixed (known): ox, oy" in known.table()


def test_bound_equals_covariance_at_the_truth(cube, truth):
    J = rf.reprojection_jacobian(truth, cube)
    np.testing.assert_allclose(un.cramer_rao_bound(truth, cube, 0.3).matrix,
                               0.09 * np.linalg.inv(J.T @ J), rtol=1e-8)


def test_bound_bad_input(cube, truth):
    with pytest.raises(ValueError, match="sigma must be a positive noise level in pixels; got "
                                         "0.0"):
        un.cramer_rao_bound(truth, cube, 0.0)
    with pytest.raises(TypeError, match="camera must be a Camera; got dict"):
        un.cramer_rao_bound({}, cube, 1.0)
    with pytest.raises(ValueError, match=re.escape("fixed names parameters that are not "
                                                   "estimated: ['k1']")):
        un.cramer_rao_bound(truth, cube, 1.0, fixed=("k1",))
    with pytest.raises(ValueError, match=re.escape("world must have shape (N, 3) world points")):
        un.cramer_rao_bound(truth, cube[:, :2], 1.0)
    with pytest.raises(ValueError, match="radial must be 0, 1 or 2"):
        un.cramer_rao_bound(truth, cube, 1.0, radial=5)
    with pytest.raises(ValueError, match="the Jacobian is rank-deficient"):
        un.cramer_rao_bound(truth, cube[:16], 1.0)      # one plane: not all ten determined


def test_covariance_bad_input(cube, truth):
    image = truth.project(cube)
    with pytest.raises(ValueError, match=re.escape("5 points give 2N = 10 coordinates for 10 "
                                                   "parameters: no degrees of freedom left")):
        un.covariance(truth, cube[[0, 1, 2, 20, 30]], image[[0, 1, 2, 20, 30]])
    with pytest.raises(TypeError, match="calibration must be a Calibration or a Camera"):
        un.covariance("camera", cube, image)
    with pytest.raises(ValueError, match="same number of points"):
        un.covariance(truth, cube, image[:-1])


def test_parameter_deviations_use_the_rotation_vector_of_R_est_R_true_T(truth):
    w = np.array([1e-3, -2e-3, 5e-4])
    est = truth.replace(fx=truth.fx + 2, R=rf._exp(w) @ truth.R, T=truth.T + [1, 2, 3])
    d = un.parameter_deviations([est, truth], truth)
    np.testing.assert_allclose(d[0], [2, 0, 0, 0, *w, 1, 2, 3], atol=1e-12)
    np.testing.assert_allclose(d[1], 0, atol=1e-12)
    assert un.parameter_deviations([est], truth, radial=2).shape == (1, 12)


# ---------------------------------------------------------------- Monte Carlo (seeded)


@pytest.fixture(scope="module")
def study(cube, truth):
    return un.efficiency_study(truth, cube, sigma=0.5, trials=10000, seed=7, linear_trials=1000)


def test_predicted_standard_errors_match_the_observed_spread(study):
    ratios = study.predicted_over_observed()
    assert study.converged == 10000
    for name, ratio in ratios.items():
        assert 0.9 <= ratio <= 1.1, f"{name}: predicted / observed = {ratio:.3f}"


@pytest.fixture(scope="module")
def long_run(cube, truth, study):
    """60 000 trials: the study fixture's 10 000 (seed 7) and five more runs (seeds 101-105)."""
    return [study] + [un.efficiency_study(truth, cube, sigma=0.5, trials=10000, seed=seed,
                                          linear_trials=0) for seed in range(101, 106)]


def _pooled(studies, attribute):
    """CRB / MSE over equal runs pooled: the harmonic mean of the runs' efficiencies."""
    runs = [getattr(s, attribute) for s in studies]
    return {n: float(1 / np.mean([1 / r[n] for r in runs])) for n in runs[0]}


def test_refined_estimate_reaches_the_bound_in_the_chapters_ten_parameters(long_run):
    # The bar, efficiency >= 0.95 at 0.5 px, for the ten parameters of the chapter
    # (section 3: fx, fy, ox, oy, the angles alpha, beta, gamma, Tx, Ty, Tz), the ones the
    # course's +/- 3 sigma table reports.  Measured: ox 0.953, Tx 0.952 (+/- 0.0014 each; an
    # independent 140 000 trials gave 0.952 and 0.951), the angles 0.964-0.975, the rest
    # 0.964-0.992.  A narrow pass: the lowest two are the centre and Tx, which no choice of
    # rotation coordinates touches.
    eff = _pooled(long_run, "chapter_efficiency_cv")
    assert tuple(eff) == un.CHAPTER_PARAMETERS
    assert min(eff.values()) >= 0.95, eff
    assert sorted(eff, key=eff.get)[:2] in (["Tx", "ox"], ["ox", "Tx"])
    assert min(eff["alpha"], eff["beta"], eff["gamma"]) >= 0.96


def test_the_roll_falls_short_of_the_bound_in_the_rotation_vector_chart(long_run):
    # In w, the rotation vector of R_est R_true^T that the refinement and the bound work in,
    # the roll w3 reaches only 0.927 (+/- 0.0024): its bound is 20-25 times tighter than the
    # tilts', so second-order terms of the chart show in it (the next test).  The other
    # parameters are the same numbers in both charts.
    eff = _pooled(long_run, "refined_efficiency_cv")
    chapter = _pooled(long_run, "chapter_efficiency_cv")
    assert 0.91 < eff["w3"] < 0.94, eff["w3"]
    assert min(v for n, v in eff.items() if n != "w3") >= 0.95, eff
    for name in ("fx", "fy", "ox", "oy", "Tx", "Ty", "Tz"):
        assert chapter[name] == pytest.approx(eff[name], abs=1e-12)


def test_the_chapter_angles_bound_is_the_bound_in_those_angles(truth, cube):
    # independent of the w Jacobian: differentiate the projection in the angles themselves
    p0 = np.r_[truth.fx, truth.fy, truth.ox, truth.oy, ck.angles_from_rotation(truth.R),
               truth.T]

    def image(p):
        cam = truth.replace(fx=p[0], fy=p[1], ox=p[2], oy=p[3],
                            R=ck.rotation_from_angles(*p[4:7]), T=p[7:])
        return cam.project(cube).ravel()

    steps = np.r_[1e-3 * np.ones(4), 1e-7 * np.ones(3), 1e-3 * np.ones(3)]
    J = np.column_stack([(image(p0 + h * e) - image(p0 - h * e)) / (2 * h)
                         for h, e in zip(steps, np.eye(10), strict=True)])
    direct = 0.25 * np.linalg.inv(J.T @ J)
    T = np.eye(10)
    T[4:7, 4:7] = un._angle_jacobian(truth.R)
    carried = T @ un.cramer_rao_bound(truth, cube, 0.5).matrix @ T.T
    np.testing.assert_allclose(np.sqrt(np.diag(carried)), np.sqrt(np.diag(direct)), rtol=1e-5)


def test_refined_spread_std_is_within_5_percent_of_the_bound_std(study):
    # the "spread within 5 % of the bound" read as standard deviations about the mean,
    # in the refinement's own chart w: met by all ten, w3 the widest
    spread = study.spread_over_bound()
    assert max(spread.values()) <= 1.05, spread
    assert spread["w3"] == max(spread.values())


def test_variance_efficiency_is_the_spread_about_the_mean(study):
    d = study.deviations["refined"]
    crb = np.diag(study.bound.matrix)
    plain = crb / np.var(d, axis=0)
    for i, name in enumerate(study.names):
        cv = study.refined_variance_efficiency_cv[name]
        assert cv >= study.refined_efficiency_cv[name]          # var <= MSE
        assert abs(cv - plain[i]) < 0.05, (name, cv, plain[i])  # plain: sampling error ~0.015
        assert study.spread_over_bound()[name] == pytest.approx(cv ** -0.5)
    # the bias is no part of w3's shortfall: its square is below 1 % of the CRB
    assert study.refined_variance_efficiency_cv["w3"] - study.refined_efficiency_cv["w3"] < 0.01
    table = study.spread_table()
    assert "CRB / var" in table and "image-space efficiency" in table
    assert len(table.splitlines()) == 3 + 10 + 4
    assert "in the chapter's parameters" in table and "gamma 0.9" in table
    at_lock = dataclasses.replace(study, chapter_efficiency_cv=None)
    assert len(at_lock.spread_table().splitlines()) == 3 + 10 + 2


def test_no_chapter_efficiency_at_gimbal_lock(truth):
    # beta = 90 deg: the angles alpha, gamma are not differentiable there
    locked = truth.replace(R=ck.rotation_from_angles(20.0, 90.0, 0.0, degrees=True))
    assert un._chapter_efficiency(locked, None, None, None, None) is None


def test_image_space_efficiency_is_near_one(study, cube, truth):
    # chart-free: the refined camera's predicted image points against the bound, p sigma^2
    assert 0.97 <= study.image_efficiency_cv <= 1.01, study.image_efficiency_cv


def test_roll_efficiency_depends_on_the_rotation_coordinates_at_half_a_pixel(study, cube, truth):
    # Coordinates that agree with the rotation vector w to first order at the truth have the
    # same bound, but differ at second order: R_est R_true^T = Rx(a) Ry(b) Rz(c) gives
    # c = w3 - w1 w2 / 2 + ..., and Rz(c) Ry(b) Rx(a) gives c = w3 + w1 w2 / 2 + ...  With the
    # tilts' bounds 20-25 times wider than the roll's, that moves the roll's efficiency.
    rng = np.random.default_rng(7)                       # the noise of the study fixture
    exact = truth.project(cube)
    noise = rng.normal(0.0, 0.5, (10000,) + exact.shape).reshape(10000, -1)
    J = rf.reprojection_jacobian(truth, cube)
    linear = noise @ np.linalg.solve(J.T @ J, J.T).T
    w = study.deviations["refined"][:, 4:7]
    turn = Rotation.from_rotvec(w)
    c_xyz = turn.as_euler("XYZ")[:, 2]
    c_zyx = turn.as_euler("ZYX")[:, 0]
    np.testing.assert_allclose(c_xyz, w[:, 2] - w[:, 0] * w[:, 1] / 2, atol=2e-5)
    crb = study.bound.matrix[6, 6]

    def eff(e):
        return crb / (crb + np.mean(e**2 - linear[:, 6] ** 2))

    assert eff(w[:, 2]) == pytest.approx(study.refined_efficiency_cv["w3"], abs=1e-12)
    assert eff(c_xyz) > 0.97 > 0.95 > eff(w[:, 2]) > 0.9 > 0.85 > eff(c_zyx)
    # the left and the right rotation vector differ by a fixed rotation of the axes, exactly
    right = Rotation.from_matrix(truth.R.T @ turn.as_matrix() @ truth.R).as_rotvec()
    np.testing.assert_allclose(right, w @ truth.R, atol=1e-14)


def test_control_variate_agrees_with_the_plain_estimate(study):
    plain, cv = study.efficiencies["refined"], study.refined_efficiency_cv
    for name in plain:        # plain: sampling error about 0.015 at 10 000 trials
        assert abs(plain[name] - cv[name]) < 0.05, (name, plain[name], cv[name])
    assert min(cv.values()) > 0.9


def test_refined_estimate_reaches_the_bound_when_the_noise_is_small(cube, truth):
    small = un.efficiency_study(truth, cube, sigma=0.1, trials=10000, seed=3, linear_trials=0)
    eff = small.refined_efficiency_cv
    assert min(eff.values()) >= 0.95, eff
    assert max(eff.values()) <= 1.05, eff
    assert "direct (true centre)" not in small.efficiencies


def test_linear_methods_fall_short_of_the_bound(study):
    eff = study.efficiencies
    assert set(eff) == {"refined", "direct (true centre)", "projection", "projection (raw)"}
    assert set(eff["direct (true centre)"]) == set(rf.parameter_names(0)) - {"ox", "oy"}
    refined_min = min(eff["refined"].values())
    for method in ("direct (true centre)", "projection", "projection (raw)"):
        assert min(eff[method].values()) < 0.5 < refined_min, (method, eff[method])
    # Hartley normalisation helps, parameter by parameter
    assert np.mean([eff["projection"][n] - eff["projection (raw)"][n]
                    for n in eff["projection"]]) > 0
    table = study.table()
    assert "efficiency CRB / MSE" in table and "known" in table


def test_study_bad_input(cube, truth):
    with pytest.raises(ValueError, match="linear_trials must be between 0 and trials = 10"):
        un.efficiency_study(truth, cube, trials=10, linear_trials=11)
    with pytest.raises(ValueError, match="trials must be at least 2; got 1"):
        un.efficiency_study(truth, cube, trials=1)
