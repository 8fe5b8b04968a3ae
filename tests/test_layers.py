"""The package's layers, which its folders show: the chapter's methods (``calibkit/chapter``),
what goes beyond the chapter (``calibkit/beyond``), the course tooling (``calibkit/tooling``).
Imports flow one way, from the chapter to the tooling, and no calibkit module imports itself
back through others; no import machinery: the modules of ``beyond`` and ``tooling`` are plain
attributes of the package, and the chapter's old attributes warn with their removal version.

Module-level imports only (read with ast): an import inside a function runs when the function
is called, after every module has loaded, and cannot make a cycle at import time.
"""

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import calibkit

PACKAGE = Path(calibkit.__file__).parent

#: The folders in layer order; the package's own __init__ and __main__ come last.
LAYERS = ("chapter", "beyond", "tooling")


def module_name(path):
    """calibkit/chapter/direct.py -> chapter.direct, calibkit/tooling/exercises/__init__.py ->
    tooling.exercises, calibkit/__init__.py -> __init__."""
    rel = path.relative_to(PACKAGE).with_suffix("")
    parts = rel.parts[:-1] if rel.parts[-1] == "__init__" and len(rel.parts) > 1 else rel.parts
    return ".".join(parts)


def layer(name):
    """The rank of a module's layer: its folder's place in LAYERS (top-level modules last)."""
    top = name.split(".")[0]
    return LAYERS.index(top) if top in LAYERS else len(LAYERS)


def imports(path):
    """The calibkit modules that ``path`` imports at module level (relative or absolute)."""
    tree = ast.parse(path.read_text())
    package = list(path.relative_to(PACKAGE).parts[:-1])      # the folder it lives in
    out = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package[:len(package) - (node.level - 1)]
            if node.module:
                out.add(".".join(base + [node.module]))
            else:                                            # from . import x, y
                out.update(".".join(base + [alias.name]) for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("calibkit."):
            out.add(node.module[len("calibkit."):])
        elif isinstance(node, ast.Import):
            out.update(alias.name[len("calibkit."):] for alias in node.names
                       if alias.name.startswith("calibkit."))
    return out


def graph():
    return {module_name(p): imports(p) for p in PACKAGE.rglob("*.py")}


def test_every_module_lives_in_a_layer_folder():
    loose = sorted(m for m in graph() if layer(m) == len(LAYERS)
                   and m not in ("__init__", "__main__", "course"))  # the commands
    assert not loose, f"modules outside chapter/, beyond/, tooling/: {loose}"


def test_imports_use_the_new_paths():
    old = [(m, dep) for m, deps in graph().items() for dep in deps
           if dep.split(".")[0] in {*calibkit._MODULES, *calibkit._OLD_CHAPTER_MODULES}]
    assert not old, f"imports of old module paths inside calibkit: {old}"


def test_imports_flow_from_the_chapter_to_the_tooling():
    wrong = [(m, dep) for m, deps in graph().items() for dep in deps
             if dep.split(".")[0] in LAYERS and layer(dep) > layer(m)]
    assert not wrong, f"imports against the layer order (module, imported): {wrong}"


def test_no_import_cycles():
    g = graph()
    state = {}

    def visit(node, path):
        state[node] = "open"
        for dep in g.get(node, ()):
            if state.get(dep) == "open":
                raise AssertionError(f"import cycle: {' -> '.join(path + [node, dep])}")
            if dep not in state:
                visit(dep, path + [node])
        state[node] = "done"

    for node in g:
        if node not in state:
            visit(node, [])


def test_the_methods_and_experiments_do_not_import_matplotlib():
    for path in [*(PACKAGE / "chapter").glob("*.py"), *(PACKAGE / "beyond").glob("*.py")]:
        tree = ast.parse(path.read_text())
        names = [a.name for n in tree.body if isinstance(n, ast.Import) for a in n.names]
        names += [n.module or "" for n in tree.body if isinstance(n, ast.ImportFrom)]
        assert not any(n.startswith("matplotlib") for n in names), path.name


def test_the_package_holds_no_import_machinery():
    source = (PACKAGE / "__init__.py").read_text()
    assert "importlib.abc" not in source and "meta_path" not in source


@pytest.mark.parametrize("name", sorted(calibkit._MODULES))
def test_a_module_of_beyond_or_tooling_is_an_attribute(name):
    new = f"calibkit.{calibkit._MODULES[name]}.{name}"
    assert getattr(calibkit, name) is importlib.import_module(new)


def test_the_grading_cells_path_is_a_plain_attribute():
    import calibkit as ck

    nb02 = importlib.import_module("calibkit.tooling.exercises.nb02")
    assert ck.exercises.nb02 is nb02 and ck.exercises is ck.tooling.exercises
    assert callable(ck.refine)                 # the function, not the module


@pytest.mark.parametrize("name", calibkit._OLD_CHAPTER_MODULES)
def test_an_old_chapter_attribute_warns_with_its_removal_version(name):
    with pytest.warns(DeprecationWarning, match=rf"calibkit\.{name} is calibkit\.chapter\.{name} "
                      rf"and the old name goes in calibkit {calibkit._REMOVED_IN}"):
        module = getattr(calibkit, name)
    assert module is importlib.import_module(f"calibkit.chapter.{name}")


def test_an_old_import_path_is_gone_with_a_plain_error():
    old = "calibkit" + ".direct"               # kept whole by tools that rewrite old paths
    with pytest.raises(ModuleNotFoundError, match=f"No module named '{old}'"):
        importlib.import_module(old)
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        calibkit.nonsense  # noqa: B018


def test_the_course_command_runs_in_a_fresh_interpreter():
    out = subprocess.run([sys.executable, "-m", "calibkit.course", "--help"],
                         capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert "release" in out.stdout and "grade" in out.stdout
