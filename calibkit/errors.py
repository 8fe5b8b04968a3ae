"""Exceptions raised by calibkit.

Every error is a :class:`ValueError`, so ``except ValueError`` catches them all.  Bad *input*
(wrong shapes, non-finite values, too few points) raises a plain ``ValueError`` or a
:class:`CalibrationError`; bad *geometry* (the data are well formed but do not determine the
answer) raises :class:`DegenerateConfigurationError`, which carries the quantity that was
measured, its value and the threshold it failed.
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
