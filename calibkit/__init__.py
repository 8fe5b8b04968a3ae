"""calibkit: camera calibration from a 3D target, following Zhu's chapter "Camera Calibration".

The direct parameter method (§2) and the projection matrix method (§3), the SVD tools they use
(§2.2), vanishing points and the orthocenter theorem (§2.5), and the chapter's virtual cube and
camera (§5.2).  See :mod:`calibkit.chapter.camera` for the conventions.

One data set or a stack
-----------------------
The chapter's methods take one data set or a stack of them with leading batch axes, as
``numpy.linalg`` does: world points ``(..., N, 3)``, image points ``(..., N, 2)``, projection
matrices ``(..., 3, 4)``, solution vectors ``(..., 8)``.  The library's one rule for stacks:
**one data set raises** where a step fails (bad geometry, a mirror image, a result that is not
a camera), with the error that names the cause; **in a stack, the items that would raise come
back as NaN** (every number of their result) and the others are computed as usual, so
``numpy.isfinite(result.camera.fx)`` (or ``result.camera.ok``) tells which items succeeded,
and ``result.info["failure"]`` why the others failed: an array of strings of the stack's shape
holding, per item, the message its single data set raises ("" where it succeeded).
Bad input (wrong shapes, non-finite values, too few points) raises in both cases.  The Monte
Carlo studies and the widgets call these same functions on thousands of trials at once.

Layers
------
The folders are the layers, and imports flow one way (checked by ``tests/test_layers.py``):
``calibkit.chapter``, the chapter's methods (``errors``, ``camera``, ``target``, ``result``,
``svd``, ``projection``, ``direct``, ``vanishing``); ``calibkit.beyond``, what goes beyond the
chapter (``refine``, ``uncertainty``, ``render``, ``features``, ``planar``, ``chessboard``,
``photos``, ``datasets``, ``experiments``, ``studies``); ``calibkit.tooling``, the course
tooling (``plotting``, the only module that draws, ``widgets``, ``exercises``, ``course``,
``grading``, ``sandbox``).  Import a module by its folder (``calibkit.chapter.direct``,
``calibkit.tooling.exercises.nb02``); the modules of ``beyond`` and ``tooling`` are also
attributes of the package (``ck.plotting``, ``ck.exercises.nb02``), loaded on first use.

>>> import calibkit as ck
>>> cam, cube = ck.chapter_camera(), ck.calibration_cube()
>>> result = ck.calibrate_projection(cube.points, cam.project(cube.points))
>>> round(result.camera.fx, 3) == round(cam.fx, 3)
True
"""

import importlib
import warnings

from .beyond.chessboard import board_points, chessboard_pattern, find_chessboard
from .beyond.features import (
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
from .beyond.planar import PlanarCalibration, calibrate_planar
from .beyond.refine import refine, refine_batch
from .beyond.render import degrade, render_target, visible_faces
from .beyond.uncertainty import (
    ParameterCovariance,
    covariance,
    cramer_rao_bound,
    efficiency_study,
    standard_errors,
    uncertainty_table,
)
from .chapter.camera import (
    Camera,
    angles_from_rotation,
    chapter_camera,
    look_at,
    rotation_from_angles,
)
from .chapter.direct import (
    calibrate_direct,
    direct_system,
    rows_up_to_sign,
    scale_and_aspect_ratio,
    sign_of_scale,
    solve_tz_fx,
    third_row,
)
from .chapter.errors import (
    CalibrationError,
    DegenerateConfigurationError,
    MirrorImageError,
    SkewWarning,
)
from .chapter.projection import (
    calibrate_projection,
    decompose_projection_matrix,
    estimate_projection_matrix,
    normalizing_transform,
    projection_condition_numbers,
    projection_system,
)
from .chapter.result import Calibration, Cameras, comparison_table, parameter_errors
from .chapter.svd import (
    condition_number,
    nearest_orthogonal,
    numerical_rank,
    pseudo_inverse,
    solve_homogeneous,
    solve_least_squares,
)
from .chapter.target import Target, calibration_cube
from .chapter.vanishing import (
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
    "Calibration", "CalibrationError", "Camera", "Cameras", "CenterRefinement",
    "ParameterCovariance", "PlanarCalibration", "calibrate_planar",
    "board_points", "chessboard_pattern", "find_chessboard",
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

# -- modules as attributes ------------------------------------------------------------------
# ``ck.plotting``, ``ck.widgets``, ``ck.exercises``, ``ck.studies`` ... name the modules of
# ``beyond/`` and ``tooling/`` and load on first use (the tooling pulls in matplotlib, ipywidgets
# and nbclient; ``ck.refine`` is the function, its module calibkit.beyond.refine); the locked
# grading cells of released notebooks call ``ck.exercises.nbNN``.
# The chapter's modules were once reached the same way (``ck.direct``); that still works for
# one more version, with a warning, and their functions are all at the top level anyway.
# ``calibkit/course.py`` is the command ``python -m calibkit.course`` (calibkit.tooling.course).

_MODULES = {
    **{m: "beyond" for m in ("uncertainty", "render", "features", "datasets",
                             "experiments", "studies", "planar", "chessboard", "photos")},
    **{m: "tooling" for m in ("plotting", "widgets", "grading", "sandbox", "exercises")},
}
_OLD_CHAPTER_MODULES = ("errors", "camera", "target", "result", "svd", "projection", "direct",
                        "vanishing")
_REMOVED_IN = "0.3"


def __getattr__(name):
    if name in ("chapter", "beyond", "tooling"):
        return importlib.import_module(f"{__name__}.{name}")
    if name in _MODULES:
        return importlib.import_module(f"{__name__}.{_MODULES[name]}.{name}")
    if name in _OLD_CHAPTER_MODULES:
        warnings.warn(
            f"calibkit.{name} is calibkit.chapter.{name} and the old name goes in calibkit "
            f"{_REMOVED_IN}: import calibkit.chapter.{name}, or use the function from calibkit "
            "itself (ck.calibrate_direct, ...)", DeprecationWarning, stacklevel=2)
        return importlib.import_module(f"{__name__}.chapter.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
