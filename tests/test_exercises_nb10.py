"""Tests of the exercise checks of notebook 10 (calibkit.tooling.exercises.nb10)."""

import numpy as np
from grading import both, not_attempted, run

import calibkit as ck
from calibkit.chapter.projection import normalizing_transform
from calibkit.tooling.exercises import nb10

# ------------------------------------------------------------------------------ homography


def _apply(T, p):
    q = np.column_stack([p, np.ones(len(p))]) @ T.T
    return q[:, :2] / q[:, 2:]


def dlt_rows(board, image):
    rows = []
    for (X, Y), (x, y) in zip(board, image, strict=True):
        rows.append([X, Y, 1, 0, 0, 0, -x * X, -x * Y, -x])
        rows.append([0, 0, 0, X, Y, 1, -y * X, -y * Y, -y])
    return np.array(rows)


def homography_right(board, image):
    Tb, Ti = normalizing_transform(board), normalizing_transform(image)
    h = np.linalg.svd(dlt_rows(_apply(Tb, board), _apply(Ti, image)))[2][-1]
    return np.linalg.solve(Ti, h.reshape(3, 3) @ Tb)


def homography_scaled_list(board, image):
    return (-7.0 * homography_right(board, image)).tolist()


def homography_transposed(board, image):
    return homography_right(board, image).T


def homography_largest_singular_vector(board, image):
    return np.linalg.svd(dlt_rows(board, image))[2][0].reshape(3, 3)


def homography_calls_calibkit(board, image):
    return ck.planar.estimate_homography(board, image)


def test_homography_right_answers_full_points(capsys):
    for student in (homography_right, homography_scaled_list):
        visible, hidden, out = both(nb10.check_homography, student, capsys)
        assert (visible, hidden) == (3.0, 3.0), out


def test_homography_transposed_is_named(capsys):
    score, out = run(nb10.check_homography, homography_transposed, capsys)
    assert score == 0.0
    assert "you returned H transposed; h holds H's rows, one after the other" in out


def test_homography_wrong_vector_fails_with_the_image_error(capsys):
    score, out = run(nb10.check_homography, homography_largest_singular_vector, capsys)
    assert score == 0.0
    assert out.count("H: h belongs to the *largest* singular value") == 4


def test_homography_calling_calibkit_earns_nothing(capsys):
    score, out = run(nb10.check_homography, homography_calls_calibkit, capsys)
    assert score == 0.0 and "calibkit's own" in out


def test_homography_not_attempted(capsys):
    assert run(nb10.check_homography, not_attempted, capsys)[0] == 0.0


# ------------------------------------------------------------------------------ V b = 0


def v(H, i, j):
    hi, hj = H[:, i], H[:, j]
    return np.array([hi[0] * hj[0], hi[0] * hj[1] + hi[1] * hj[0], hi[1] * hj[1],
                     hi[2] * hj[0] + hi[0] * hj[2], hi[2] * hj[1] + hi[1] * hj[2],
                     hi[2] * hj[2]])


def system_right(homographies):
    return np.array([row for H in homographies
                     for row in (v(H, 0, 1), v(H, 0, 0) - v(H, 1, 1))])


def system_stacked_and_flipped(homographies):
    """All v12 rows first, then v22 - v11: the same equations."""
    return np.vstack([[v(H, 0, 1) for H in homographies],
                      [v(H, 1, 1) - v(H, 0, 0) for H in homographies]])


def system_v12_twice(homographies):
    return np.array([row for H in homographies for row in (v(H, 0, 1), v(H, 0, 1))])


def system_other_order_of_b(homographies):
    return system_right(homographies)[:, [0, 1, 3, 2, 4, 5]]


def system_no_factor_two(homographies):
    V = system_right(homographies)
    V[:, [1, 3, 4]] /= 2
    return V


def test_v_right_answers_full_points(capsys):
    for student in (system_right, system_stacked_and_flipped):
        visible, hidden, out = both(nb10.check_intrinsic_system, student, capsys)
        assert (visible, hidden) == (3.0, 3.0), out


def test_v_mistakes_are_named(capsys):
    for student, message in (
            (system_v12_twice, "every view's two rows are both v12: the second is v11 - v22"),
            (system_other_order_of_b, "columns 3 and 4 are swapped: b is ordered (B11, B12, "
                                      "B22, B13, B23, B33)"),
            (system_no_factor_two, "the mixed terms (columns 2, 4, 5) are half what they "
                                   "should be")):
        score, out = run(nb10.check_intrinsic_system, student, capsys)
        assert score == 0.0 and message in out, out


def test_v_calling_calibkit_earns_nothing(capsys):
    score, out = run(nb10.check_intrinsic_system, ck.planar.intrinsic_system, capsys)
    assert score == 0.0 and "calibkit's own" in out


# ------------------------------------------------------------------------------ K from b


def k_right(b):
    b = np.asarray(b, dtype=float)
    if b[0] < 0:
        b = -b
    B11, B12, B22, B13, B23, B33 = b
    v0 = (B12 * B13 - B11 * B23) / (B11 * B22 - B12**2)
    lam = B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
    alpha = np.sqrt(lam / B11)
    beta = np.sqrt(lam * B11 / (B11 * B22 - B12**2))
    gamma = -B12 * alpha**2 * beta / lam
    u0 = gamma * v0 / beta - B13 * alpha**2 / lam
    return np.array([[alpha, gamma, u0], [0, beta, v0], [0, 0, 1]])


def k_by_cholesky(b):
    """Another right algorithm: B = K^-T K^-1, so K^-1 is B's Cholesky factor (scaled)."""
    b = np.asarray(b, dtype=float)
    B = np.array([[b[0], b[1], b[3]], [b[1], b[2], b[4]], [b[3], b[4], b[5]]])
    if B[0, 0] < 0:
        B = -B
    L = np.linalg.cholesky(B)            # B = L L^T, L^T = c K^-1
    K = np.linalg.inv(L.T)
    return K / K[2, 2]


def k_sign_not_fixed(b):
    """Right too: in Zhang's formulas lambda and B11 change sign together."""
    B11, B12, B22, B13, B23, B33 = b
    v0 = (B12 * B13 - B11 * B23) / (B11 * B22 - B12**2)
    lam = B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
    alpha = np.sqrt(lam / B11)
    beta = np.sqrt(lam * B11 / (B11 * B22 - B12**2))
    gamma = -B12 * alpha**2 * beta / lam
    u0 = gamma * v0 / beta - B13 * alpha**2 / lam
    return np.array([[alpha, gamma, u0], [0, beta, v0], [0, 0, 1]])


def k_without_skew_in_u0(b):
    K = k_right(b)
    K[0, 2] -= K[0, 1] * K[1, 2] / K[1, 1]
    return K


def k_inverse(b):
    return np.linalg.inv(k_right(b))


def test_k_right_answers_full_points(capsys):
    for student in (k_right, k_by_cholesky, k_sign_not_fixed):
        visible, hidden, out = both(nb10.check_intrinsics_from_b, student, capsys)
        assert (visible, hidden) == (2.0, 2.0), out


def test_k_mistakes_are_named(capsys):
    for student, message in (
            (k_without_skew_in_u0, "u0 misses the skew term γ v0 / β"),
            (k_inverse, "you returned K^-1; invert it")):
        score, out = run(nb10.check_intrinsics_from_b, student, capsys)
        assert score < 2.0 and message in out, out


def test_k_calling_calibkit_earns_nothing(capsys):
    score, out = run(nb10.check_intrinsics_from_b, ck.planar.intrinsics_from_b, capsys)
    assert score == 0.0 and "calibkit's own" in out


def test_views_homographies_are_exact():
    K = np.array([[800.0, 0, 320], [0, 790, 240], [0, 0, 1]])
    H = nb10.views_homographies(K, [(0.3, 0, 0), (0, 0.3, 0), (0.2, 0.2, 0.4)])
    K_est, _ = ck.planar.closed_form_intrinsics(H, (640, 480))
    np.testing.assert_allclose(K_est, K, rtol=1e-9, atol=1e-9)


# -- issue 23: each slip its own message, computed from the case ------------------------------


def k_zhang_misprint(b):
    """u0 = γ v0 / α - B13 α² / λ: the misprint reprinted from Zhang's paper."""
    b = np.asarray(b, dtype=float)
    b = -b if b[0] < 0 else b
    B11, B12, B22, B13, B23, B33 = b
    v0 = (B12 * B13 - B11 * B23) / (B11 * B22 - B12**2)
    lam = B33 - (B13**2 + v0 * (B12 * B13 - B11 * B23)) / B11
    alpha = np.sqrt(lam / B11)
    beta = np.sqrt(lam * B11 / (B11 * B22 - B12**2))
    gamma = -B12 * alpha**2 * beta / lam
    u0 = gamma * v0 / alpha - B13 * alpha**2 / lam
    return np.array([[alpha, gamma, u0], [0, beta, v0], [0, 0, 1]])


def k_gamma_sign(b):
    K = k_right(b)
    B = np.asarray(b, float) * (1 if b[0] > 0 else -1)
    K[0, 1] = -K[0, 1]
    K[0, 2] = K[0, 1] * K[1, 2] / K[1, 1] - B[3] * K[0, 0] ** 2 / (
        B[5] - (B[3] ** 2 + K[1, 2] * (B[1] * B[3] - B[0] * B[4])) / B[0])
    return K


def test_zhang_misprint_is_named_not_a_number_off(capsys):
    from grading import assert_caught

    out = assert_caught(nb10.check_intrinsics_from_b, k_zhang_misprint, capsys, 2,
                        "the misprint reprinted from Zhang's paper")
    assert "expected" not in out


def test_the_sign_of_the_skew_is_named(capsys):
    from grading import assert_caught

    assert_caught(nb10.check_intrinsics_from_b, k_gamma_sign, capsys, 2,
                  "the skew γ has the wrong sign")


def system_rows_of_H(homographies):
    return system_right(np.swapaxes(np.asarray(homographies), -1, -2))


def system_plus(homographies):
    H = np.asarray(homographies)
    return np.vstack([np.vstack([v(h, 0, 1), v(h, 0, 0) + v(h, 1, 1)]) for h in H])


def test_v_slips_are_named_not_a_generic_span_message(capsys):
    from grading import assert_caught

    for student, keyword in ((system_rows_of_H, "Zhang's h_i are the *columns* of H"),
                             (system_plus, "the second row is v11 + v22")):
        out = assert_caught(nb10.check_intrinsic_system, student, capsys, 3, keyword)
        assert "none of Zhang's rows" not in out


def test_an_unknown_v_mistake_is_told_which_row(capsys):
    def one_row_off(homographies):
        V = system_right(homographies)
        V[1, 0] += 1e-3 * np.abs(V[1]).max()
        return V

    score, out = run(nb10.check_intrinsic_system, one_row_off, capsys)
    assert score < 3 and "1 of the" in out and "row 1 (view 0)" in out


def homography_normalisation_not_undone(board, image):
    Tb, Ti = normalizing_transform(board), normalizing_transform(image)
    return np.linalg.svd(dlt_rows(_apply(Tb, board), _apply(Ti, image)))[2][-1].reshape(3, 3)


def homography_swapped(board, image):
    return homography_right(image, board)


def test_homography_slips_are_named(capsys):
    from grading import assert_caught

    for student, keyword in ((homography_normalisation_not_undone, "undo the normalisation"),
                             (homography_swapped, "board and image are swapped"),
                             (homography_largest_singular_vector, "*largest* singular value")):
        out = assert_caught(nb10.check_homography, student, capsys, 3, keyword)
        assert "wrong direction" not in out
