"""pytest configuration: skip the real-data notebook when the data are absent.

``08_real_data.ipynb`` reads third-party data that are not part of the repository (see
``calibkit.datasets``).  When :func:`calibkit.datasets.data_directory` cannot find them, every
nbval item of that notebook is skipped with a reason that says where the data were looked for
and how to get them; the other notebooks run as usual.
"""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parent / "notebooks"

#: Notebooks that need the real data directory.
REAL_DATA_NOTEBOOKS = frozenset({"08_real_data.ipynb"})

HOW_TO_GET_THE_DATA = (
    "To run it, put the data directory (one folder per data set: vgg-merton-college-1, "
    "heikkila-cademo, tsai-willson-v3.0b3) at ../shared/data beside the repository, or set "
    "CALIBKIT_DATA=/path/to/data. The data are third-party: VGG 'Merton College I' "
    "(https://www.robots.ox.ac.uk/~vgg/data/data-mview.html), Heikkilä's cademo.mat (his "
    "calibration toolbox demo, also in copies of Bouguet's toolbox) and Willson's Tsai test "
    "data (release 3.0b3, vendored by MeshLab in src/external/TSAI30B3); each folder's "
    "SOURCE.txt lists the files.")


def _needs_data(item) -> bool:
    path = Path(str(getattr(item, "path", getattr(item, "fspath", ""))))
    return path.name in REAL_DATA_NOTEBOOKS and path.resolve().parent == NOTEBOOKS


def pytest_collection_modifyitems(config, items):
    """Skip the nbval cells of the real-data notebook when the data directory is missing."""
    wanted = [item for item in items if _needs_data(item)]
    if not wanted:
        return
    from calibkit.datasets import data_directory

    try:
        data_directory()
    except FileNotFoundError as error:
        skip = pytest.mark.skip(reason=f"08_real_data.ipynb needs the real data: {error}. "
                                       f"{HOW_TO_GET_THE_DATA}")
        for item in wanted:
            item.add_marker(skip)
