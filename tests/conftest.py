"""Shared pytest fixtures."""

import pytest


@pytest.fixture(scope="session")
def data_dir():
    """The real-data directory (``CALIBKIT_DATA`` or ``../shared/data``); skip when absent.

    The data are third-party and never copied into the repository, so tests that need them skip
    with the reason ``"real data not found at <path> ...; set CALIBKIT_DATA=..."``.
    """
    from calibkit.datasets import data_directory

    try:
        return data_directory()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))
