"""Exceptions raised by calibkit.

Every error is a :class:`ValueError`, so ``except ValueError`` catches them all.  Bad *input*
(wrong shapes, non-finite values, too few points) raises a plain ``ValueError`` or a
:class:`CalibrationError`; bad *geometry* (the data are well formed but do not determine the
answer) raises :class:`DegenerateConfigurationError`, which carries the quantity that was
measured, its value and the threshold it failed.  A mirror-image configuration (a left-handed
world frame, or flipped or swapped image axes) raises :class:`MirrorImageError`, a
:class:`CalibrationError` whose message names the fix.  :class:`SkewWarning` is the one warning:
an estimated M with skew that the chapter's camera model cannot hold.
"""

from __future__ import annotations


class CalibrationError(ValueError):
    """A calibration could not produce a physically valid camera."""


class DegenerateConfigurationError(CalibrationError):
    """The configuration of points or lines does not determine the answer.

    Parameters
    ----------
    message : str
        What is degenerate, in words.
    quantity : str, optional
        Name of the measured quantity, e.g. ``"sigma3/sigma1 of the centred world points"``.
    value : float, optional
        Its measured value.
    threshold : float, optional
        The threshold it had to exceed.
    """

    def __init__(self, message, quantity=None, value=None, threshold=None):
        super().__init__(message)
        self.quantity = quantity
        self.value = value
        self.threshold = threshold


#: What a mirror-image configuration means and what to do about it; every method's message for
#: it ends with this sentence.
MIRROR_IMAGE_FIX = ("the world frame is left-handed, or the image axes are flipped: negate one "
                    "world coordinate, or swap x and y")


class MirrorImageError(CalibrationError):
    """The data fit only a mirror image of a camera (a reflection, :math:`\\det R = -1`).

    A pinhole camera with a proper rotation maps a right-handed world frame onto the image frame
    (x right, y down in the chapter's model) with a fixed orientation.  A left-handed world frame
    (one coordinate negated), or image axes that are flipped (``y -> -y``) or swapped
    (``(x, y) -> (y, x)``), reverses that orientation: the only camera that fits then has
    :math:`\\det R = -1`, or all control points behind it.  The message says so and ends with
    :data:`MIRROR_IMAGE_FIX`.
    """


class SkewWarning(UserWarning):
    """The estimated M has skew that the chapter's zero-skew camera (eq. 31) cannot express.

    Issued by :func:`calibkit.calibrate_projection` when the camera read out of M reprojects
    much worse than M itself; :func:`calibkit.beyond.refine` then finds the best zero-skew camera.
    """
