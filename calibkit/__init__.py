"""calibkit: camera calibration from a 3D target, following Zhu's chapter "Camera Calibration".

The direct parameter method (§2) and the projection matrix method (§3), the SVD tools they use
(§2.2), vanishing points and the orthocenter theorem (§2.5), and the chapter's virtual cube and
camera (§5.2).  See :mod:`calibkit.camera` for the conventions.

>>> import calibkit as ck
>>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
>>> result = ck.calibrate_projection(cube.points, cam.project(cube.points))
>>> round(result.camera.fx, 3) == round(cam.fx, 3)
True
"""

from .camera import Camera, angles_from_rotation, chapter_camera, look_at, rotation_from_angles
from .direct import (
    calibrate_direct,
    direct_system,
    rows_up_to_sign,
    scale_and_aspect_ratio,
    sign_of_scale,
    solve_tz_fx,
    third_row,
)
from .errors import CalibrationError, DegenerateConfigurationError, MirrorImageError, SkewWarning
from .features import (
    CornerExperiment,
    CornerMatches,
    corner_error_experiment,
    detect_corners,
    fit_edge_lines,
    locate_control_points,
    match_corners,
    match_nearest,
    parabola_peak,
    project_with_matrix,
    refine_corners,
    saddle_response,
)
from .projection import (
    calibrate_projection,
    decompose_projection_matrix,
    estimate_projection_matrix,
    normalizing_transform,
    projection_condition_numbers,
    projection_system,
)
from .refine import refine, refine_batch
from .render import degrade, render_target, visible_faces
from .result import Calibration, comparison_table, parameter_errors
from .svd import (
    condition_number,
    nearest_orthogonal,
    numerical_rank,
    pseudo_inverse,
    solve_homogeneous,
    solve_least_squares,
)
from .target import Target, calibration_cube
from .uncertainty import (
    ParameterCovariance,
    covariance,
    cramer_rao_bound,
    efficiency_study,
    standard_errors,
    uncertainty_table,
)
from .vanishing import (
    CenterRefinement,
    focal_length_from_vanishing_points,
    image_center_from_vanishing_points,
    image_segments,
    orthocenter,
    refine_center_and_aspect_ratio,
    vanishing_point,
)

__version__ = "0.1.0"

__all__ = [
    "Calibration", "CalibrationError", "Camera", "CenterRefinement", "ParameterCovariance",
    "covariance", "cramer_rao_bound", "efficiency_study", "refine", "refine_batch",
    "standard_errors", "uncertainty_table", "CornerExperiment", "CornerMatches",
    "corner_error_experiment", "detect_corners", "fit_edge_lines", "locate_control_points",
    "match_corners", "match_nearest", "parabola_peak", "project_with_matrix", "refine_corners",
    "saddle_response", "degrade", "render_target", "visible_faces",
    "DegenerateConfigurationError", "MirrorImageError", "SkewWarning", "Target",
    "angles_from_rotation", "calibrate_direct",
    "calibrate_projection", "calibration_cube", "chapter_camera", "comparison_table",
    "condition_number", "decompose_projection_matrix", "direct_system",
    "estimate_projection_matrix", "focal_length_from_vanishing_points",
    "image_center_from_vanishing_points", "image_segments", "look_at", "nearest_orthogonal",
    "normalizing_transform", "numerical_rank", "orthocenter", "parameter_errors",
    "projection_condition_numbers", "projection_system", "pseudo_inverse",
    "refine_center_and_aspect_ratio", "rotation_from_angles", "rows_up_to_sign",
    "scale_and_aspect_ratio", "sign_of_scale", "solve_homogeneous", "solve_least_squares",
    "solve_tz_fx", "third_row", "vanishing_point",
]

_SUBMODULES = {"course", "datasets", "exercises", "experiments", "plotting", "studies", "widgets"}


def __getattr__(name):
    # Submodules that pull in heavier dependencies (matplotlib, ipywidgets, nbclient) load on
    # first use: ``ck.plotting`` works without an explicit import.
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
