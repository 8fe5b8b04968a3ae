"""A bubblewrap sandbox for the kernel of one graded notebook (Linux, ``bwrap`` installed).

The kernel runs as uid/gid 65534 in its own user, PID, network, IPC, UTS and mount namespaces
(``--unshare-all``), with no capabilities (``--cap-drop ALL``), in a new terminal session
(``--new-session``), and is killed with everything it started when the grader ends it or dies
(``--die-with-parent``; the PID namespace ends when its first process does).  The user
namespace maps uid 65534 inside to the grader's own uid outside (root's, when grading as
root): what protects the grader's files is that the sandbox sees only the folders below, all
read-only but two.  It sees:

- read-only: the system's ``/usr``, ``/bin``, ``/lib*``, ``/etc/ld.so.cache``, ``/etc/fonts``,
  the Python installation (``sys.base_prefix``) and the virtual environment (``sys.prefix``),
  and of every other folder on ``sys.path`` only its Python packages (so a repository on the
  path shows its ``calibkit/`` package, never its ``notebooks/`` with the solutions), the real
  data folder (``CALIBKIT_DATA``) if there is one;
- hidden inside those: the modules that hold the exercises' cases
  (``calibkit/tooling/exercises/nbNN.py`` and their compiled copies), replaced by empty files;
- read-write: a private ``/tmp``, a tmpfs of a fixed size (``tmp_bytes``, bubblewrap's
  ``--size``) that also holds the kernel's work folder, ``/tmp/work`` (the copy of the notebook
  and the course's data files are bound into it read-only: a file written there counts against
  the same size), and the host folder of its connection file and IPC sockets (which the grader
  must reach, so it cannot be a tmpfs of the sandbox; ``RLIMIT_FSIZE`` bounds each file);
- an empty environment but ``PATH``, ``HOME`` (= ``/tmp``), ``PYTHONPATH``, ``MPLBACKEND``,
  ``CALIBKIT_DATA``, ``LANG``.

No network: the kernel talks to the grader over IPC (Unix-socket) transport, through the
bind-mounted socket folder.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path

__all__ = ["available", "command"]

UID = GID = 65534
SYSTEM = ("/usr", "/bin", "/sbin", "/lib", "/lib32", "/lib64", "/etc/ld.so.cache",
          "/etc/alternatives", "/etc/fonts", "/etc/localtime")
KEPT_ENV = ("MPLBACKEND", "LANG", "LC_ALL")


def available() -> str | None:
    """``None`` when bubblewrap works here, else why not (not installed, or it fails)."""
    bwrap = shutil.which("bwrap")
    if bwrap is None:
        return "bubblewrap (bwrap) is not installed"
    probe = [bwrap, *_isolation(), *_system(), "--size", str(2**20), "--tmpfs", "/tmp",
             "--", "/bin/true"]
    try:
        done = subprocess.run(probe, capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as error:
        return f"bwrap does not run: {error}"
    if done.returncode != 0:
        return f"bwrap cannot create namespaces here: {done.stderr.strip()[:200]}"
    return None


def _isolation() -> list[str]:
    return ["--unshare-all", "--die-with-parent", "--new-session", "--uid", str(UID),
            "--gid", str(GID), "--cap-drop", "ALL", "--clearenv"]


def _system() -> list[str]:
    args = []
    for path in SYSTEM:
        args += ["--ro-bind-try", path, path]
    return [*args, "--proc", "/proc", "--dev", "/dev"]


WORK = "/tmp/work"  # the kernel's working folder inside the sandbox


def python_paths(package_dirs: Iterable[Path] = ()) -> tuple[list[Path], list[Path]]:
    """``(folders to bind whole, folders for PYTHONPATH)``: the Python installation, and for
    every other ``sys.path`` folder its packages and modules (see :func:`command`)."""
    prefixes = {Path(p).resolve() for p in {sys.base_prefix, sys.prefix, sys.exec_prefix}}
    whole: set[Path] = set(prefixes)
    path: list[Path] = []
    entries = [Path(p).resolve() for p in sys.path if p and Path(p).is_dir()]
    entries += [Path(d).resolve().parent for d in package_dirs]
    for entry in entries:
        if any(entry == p or p in entry.parents for p in prefixes):
            continue
        if entry not in path:
            path.append(entry)
    return sorted(whole), path


def command(
    kernel: list[str],
    *,
    workdir: Path,
    rundir: Path,
    hidden: Iterable[Path] = (),
    packages: Iterable[Path] = (),
    data: Path | None = None,
    tmp_bytes: int = 512 * 2**20,
) -> list[str]:
    """The ``bwrap`` command line that runs ``kernel`` in the sandbox described above.

    Parameters
    ----------
    kernel : list of str
        The kernel's command (``python -m ipykernel_launcher -f CONNECTION``).
    workdir, rundir : Path
        The notebook's work folder, whose files are bound read-only into the kernel's working
        folder :data:`WORK`, and the folder of the connection file and sockets (writable).
    hidden : iterable of Path
        Module files to show empty (the exercises' cases).
    packages : iterable of Path
        Package folders that must be importable (``calibkit``), found wherever they are.
    data : Path, optional
        The real data folder, bound read-only and given as ``CALIBKIT_DATA``.
    tmp_bytes : int, optional
        Size of the sandbox's ``/tmp``, work folder included.
    """
    bwrap = shutil.which("bwrap") or "bwrap"
    whole, search = python_paths(packages)
    args = [bwrap, *_isolation(), *_system(), "--size", str(int(tmp_bytes)), "--tmpfs", "/tmp"]
    for folder in whole:
        args += ["--ro-bind", str(folder), str(folder)]
    for entry in search:
        for item in sorted(entry.iterdir()):
            if _importable(item):
                args += ["--ro-bind", str(item), str(item)]
    empty = Path(rundir).parent / "empty.py"  # an empty module: importing it finds nothing
    empty.write_bytes(b"")
    for module in (Path(h).resolve() for h in hidden):
        args += ["--ro-bind", str(empty), str(module)]
        cache = module.parent / "__pycache__"
        if cache.is_dir():
            for compiled in sorted(cache.glob(f"{module.stem}.*.pyc")):
                args += ["--ro-bind", "/dev/null", str(compiled)]
    env = {name: os.environ[name] for name in KEPT_ENV if name in os.environ}
    if data is not None and Path(data).is_dir():
        args += ["--ro-bind", str(Path(data).resolve()), str(Path(data).resolve())]
        env["CALIBKIT_DATA"] = str(Path(data).resolve())
    args += ["--dir", WORK]
    for item in sorted(Path(workdir).iterdir()):
        if item.is_file() and not item.is_symlink():
            args += ["--ro-bind", str(item), f"{WORK}/{item.name}"]
    args += ["--bind", str(rundir), str(rundir)]
    env.update(
        PATH=os.pathsep.join([str(Path(sys.executable).parent), "/usr/bin", "/bin"]),
        HOME="/tmp",
        PYTHONPATH=os.pathsep.join(map(str, search)),
        PYTHONDONTWRITEBYTECODE="1",
        JPY_PARENT_PID="1",  # ipykernel: no parent to poll (its parent is the sandbox's init)
    )
    for name, value in env.items():
        args += ["--setenv", name, value]
    return [*args, "--chdir", WORK, "--", *kernel]


def _importable(item: Path) -> bool:
    """A package folder, not a symlink (never followed out of the folder).

    Loose modules are left out: a repository on the path may hold any script beside its
    package; a module that must be importable belongs in a package or the environment.
    """
    if item.is_symlink() or item.name.startswith("."):
        return False
    return item.is_dir() and (item / "__init__.py").is_file()
