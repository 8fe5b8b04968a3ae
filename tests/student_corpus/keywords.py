"""For each mistake of the development quarter (measure.split): a phrase the first failure
message must contain, chosen after reading the corpus author's one-line description of the
mistake and checking that the phrase names it.  The held-out answers have none (only their
scores are asserted)."""

KEYWORDS = {
    # nb00
    "pp_plus_f": "you used OpenCV's x = +f X/Z",
    "pp_swap_fx_fy": "f_x and f_y are swapped",
    "pp_T_subtracted": "you computed R (P_w - T)",
    "ra_degrees": "you treated the angles as degrees",
    "ar_no_gimbal": "atan2(0, 0) tells you nothing",
    "ar_atan2_swapped": "the arguments of arctan2 are swapped",
    "ar_beta_sign": "beta has the wrong sign",
    "ar_transposed_input": "your angles rebuild R^T",
    "cp_one_margin": "you subtracted it once",
    "cp_one_face": "inner corners on each of the two faces",
    # nb01
    "ls_normal_eq": "the normal equations A^T A x = A^T b square it",
    "ls_residual": "you returned the residual",
    "ls_no_transpose_U": "you used V^T where V belongs",
    "pl_column": "x is the last *column* of V^T",
    "pl_unit_normal": "you scaled (a, b, c) to unit length",
    "pl_U_instead": "the *largest* singular value",
    "rr_VUt": "R is transposed",
    "rr_no_svd": "you returned the stacked rows as they are",
    "rr_UDVt": "you returned the stacked rows as they are",   # U D V^T is the input itself
    # nb02
    "ds_not_centered": "you used the pixel coordinates (x_im, y_im)",
    "ds_swapped_xy": "x and y are swapped",
    # nb03
    "sc_inverted_alpha": "α is upside down",
    "sg_smallest_point": "the first point's vote alone",
    "sg_same_sign": "the opposite rule (asking for the same sign of X and x')",
    "sg_y_coordinate": "a vote with y' = y_im - o_y in place of x'",
    "sg_forgot_Tx": "a vote that leaves T_x out",
    "sg_returns_bool": "returned a bool",
    "tf_no_center": "you used the pixel coordinate x_im",
    "tf_column_R": "you used the columns of R",
    "tf_abs_fx": "with |f_x| taken afterwards",
    # nb04
    "vp_full_normalised": "you scaled the whole 3-vector l_k to unit length",
    "vp_homogeneous": "you returned the homogeneous vector",
    "vp_column": "the last *column* of V^T",
    "vp_two_lines": "that is where the first two lines meet",
    "vp_mean_pairwise": "the mean of the pairwise intersections",
    "vp_first_row": "the *largest* singular value",
    "oc_transposed": "the 2 x 2 matrix is transposed",
    "oc_sign_rhs": "the right-hand side has the wrong sign",
    "ce_scale_both": "you ignored the aspect ratio",     # scaling both cancels: the same point
    "rf_fy_over_fx": "α is upside down",
    "rf_fixed_3": "rounds, and it has not settled",
    "rf_loose_tol": "rounds, and it has not settled",
    # nb05
    "ps_blocks": "your rows are in block order",
    "ps_swapped_image": "the last four columns of the x rows use y",
    "de_no_sign": "the sign of s is flipped",
    "de_no_step7": "step 7 makes R orthogonal",
    "ws_neg_f_is_2": "but it is 2 (step 2, the sign of s)",
    # nb06
    "es_wrong_order": "the right three numbers in the wrong order",
    # nb07
    "rs_euler": "you read w as Euler angles",
    "rs_first_order": "the first-order approximation",
    "jr_world_cross": "the rotation entries use the world point P_w",
    "jr_T_before_w": "the T entries come before the w entries",
    "re_last_index": "that is the correlation with the last parameter",
    "re_no_cov": "you left out the covariance term",
    # nb08
    "ts_f_not_squared": "one power of f is missing in both",
    "ts_divided": "you divided by the powers of f",
    "pd_only_M": "only M was brought to the standard form",
    # nb09
    "ma_strict": "compare with <=, not <",
    "ma_exclusive_any": "so detection",
    # nb10
    "ho_plus": "the x x' and y y' terms of the rows have the wrong sign",
    "ho_inverse": "board and image are swapped",
    "is_not_doubled": "each mixed term has only one of its two products",
    "is_plus": "the second row is v11 + v22",
    "ib_transposed": "you returned K transposed",
    "ib_not_normalised": "right up to scale, but K[2, 2]",
}
