"""pytest configuration: skip the real-data notebooks when the data are absent.

``08_real_data.ipynb`` and ``10_your_own_camera.ipynb`` read third-party data that are not part
of the repository (see ``calibkit.beyond.datasets``).  When
:func:`calibkit.beyond.datasets.data_directory`
cannot find them, every nbval item of those notebooks is skipped with a reason that says where
the data were looked for and how to get them; the other notebooks run as usual.
"""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parent / "notebooks"

# --doctest-modules (pyproject.toml) would import every .py file it collects: the notebooks'
# jupytext sources would run as modules, and the test files hold no examples.
collect_ignore_glob = ["notebooks/*.py"]


def pytest_ignore_collect(collection_path, config):
    """Doctests are calibkit's: no module of tests/ is imported for them."""
    if collection_path.suffix == ".py" and collection_path.parent.name == "tests":
        return None if collection_path.name.startswith("test_") else True
    return None

#: Notebooks that need the real data directory.
REAL_DATA_NOTEBOOKS = frozenset({"08_real_data.ipynb", "10_your_own_camera.ipynb"})

HOW_TO_GET_THE_DATA = (
    "To run it, put the data directory (one folder per data set: vgg-merton-college-1, "
    "heikkila-cademo, tsai-willson-v3.0b3, opencv-chessboard-left-right, zhang-msr) at "
    "../shared/data beside the repository, or set CALIBKIT_DATA=/path/to/data. The data are "
    "third-party: VGG 'Merton College I' "
    "(https://www.robots.ox.ac.uk/~vgg/data/data-mview.html), Heikkilä's cademo.mat (his "
    "calibration toolbox demo, also in copies of Bouguet's toolbox), Willson's Tsai test "
    "data (release 3.0b3, vendored by MeshLab in src/external/TSAI30B3), OpenCV's sample "
    "chessboard photographs (samples/data/left01.jpg ...) and Zhang's calibration data "
    "(MSR-TR-98-71); each folder's SOURCE.txt lists the files.")


def _needs_data(item) -> bool:
    path = Path(str(getattr(item, "path", getattr(item, "fspath", ""))))
    return path.name in REAL_DATA_NOTEBOOKS and path.resolve().parent == NOTEBOOKS


def pytest_collection_modifyitems(config, items):
    """Skip the nbval cells of the real-data notebook when the data directory is missing."""
    wanted = [item for item in items if _needs_data(item)]
    if not wanted:
        return
    from calibkit.beyond.datasets import data_directory

    try:
        data_directory()
    except FileNotFoundError as error:
        for item in wanted:
            name = Path(str(getattr(item, "path", getattr(item, "fspath", "")))).name
            item.add_marker(pytest.mark.skip(reason=f"{name} needs the real data: {error}. "
                                                    f"{HOW_TO_GET_THE_DATA}"))
