"""Exercise checks for the course notebooks.

The grading core (:class:`Case`, :func:`grade` and the ``check_*`` helpers) lives in
:mod:`calibkit.tooling.exercises._core`. Each notebook has its own module of checks, ``nb00`` ...
``nb06``,
imported on first use (``ck.exercises.nb02.check_direct_system``), so that a notebook's module that
does not exist yet, or fails to import, does not break the others.
"""

import importlib
import re
from types import ModuleType

from ._core import (
    Case,
    ReferenceCalled,
    check_array,
    check_scalar,
    check_up_to_scale,
    grade,
)

__all__ = ["Case", "ReferenceCalled", "grade", "check_array", "check_scalar", "check_up_to_scale"]


def __getattr__(name: str) -> ModuleType:
    """Import the notebook module ``calibkit.tooling.exercises.nbNN`` on first access."""
    if re.fullmatch(r"nb\d\d", name):
        try:
            return importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as error:
            if error.name != f"{__name__}.{name}":
                raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
