"""repo2docker (what Binder and many JupyterHubs build from) installs exactly environment.txt.

``jupyter-repo2docker --no-build --debug .`` prints the Dockerfile it would build, without
Docker. The test reads it: the repository's ``binder/`` folder decides the build (Python 3.11,
``pip install -r binder/requirements.txt`` after the repository is copied in, so that
``-e .`` finds the package), and that file names ``environment.txt`` and nothing else.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def repo2docker():
    beside = Path(sys.executable).with_name("jupyter-repo2docker")
    found = beside if beside.is_file() else shutil.which("jupyter-repo2docker")
    if found is None:
        pytest.skip("jupyter-repo2docker is not installed (pip install -r environment.txt): "
                    "the Binder configuration is not checked")
    return str(found)


def test_binder_requirements_are_environment_txt():
    lines = [line.strip() for line in (ROOT / "binder/requirements.txt").read_text().splitlines()
             if line.strip() and not line.lstrip().startswith("#")]
    assert lines == ["-r ../environment.txt"]
    assert (ROOT / "binder/runtime.txt").read_text().strip() == "python-3.11"


def test_repo2docker_installs_environment_txt():
    done = subprocess.run([repo2docker(), "--no-build", "--debug", "."], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    dockerfile = done.stdout + done.stderr
    assert "python=3.11" in dockerfile
    install = re.findall(r"^RUN .*pip install .*$", dockerfile, re.M)
    assert install == ['RUN ${KERNEL_PYTHON_PREFIX}/bin/pip install --no-cache-dir '
                       '-r "binder/requirements.txt"'], install
    # the install runs after the whole repository is copied in (environment.txt has -e .)
    assert dockerfile.index("COPY --chown=0:0 src/ ${REPO_DIR}/") < dockerfile.index(install[0])
