"""Shared pytest fixtures, and the Hypothesis profile for fresh-seed runs."""

import pytest
from hypothesis import settings

# Every run draws new examples (Hypothesis' default random seed).  Locally a failure found once
# is replayed from the example database in .hypothesis/; ``--hypothesis-profile=ci`` runs
# without that database, as a fresh clone does, and prints the blob that reproduces a failure
# (``@reproduce_failure``), since a random seed does not come back by itself.
settings.register_profile("ci", database=None, print_blob=True)


@pytest.fixture(scope="session")
def data_dir():
    """The real-data directory (``CALIBKIT_DATA`` or ``../shared/data``); skip when absent.

    The data are third-party and never copied into the repository, so tests that need them skip
    with the reason ``"real data not found at <path> ...; set CALIBKIT_DATA=..."``.
    """
    from calibkit.beyond.datasets import data_directory

    try:
        return data_directory()
    except FileNotFoundError as exc:
        pytest.skip(str(exc))
