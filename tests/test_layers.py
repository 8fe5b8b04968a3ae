"""The package's layers: imports flow one way (the chapter's methods, then what goes beyond the
chapter, then the course tooling), and no calibkit module imports itself back through others.

Module-level imports only (read with ast): an import inside a function runs when the function
is called, after every module has loaded, and cannot make a cycle at import time.
"""

import ast
from pathlib import Path

import calibkit

PACKAGE = Path(calibkit.__file__).parent

#: Each module's layer; a module may import modules of its own layer or of earlier ones.
LAYERS = {
    "methods": ["errors", "_validate", "camera", "target", "result", "svd", "projection",
                "direct", "vanishing"],
    "beyond": ["refine", "uncertainty", "render", "features", "datasets", "experiments",
               "studies", "planar", "chessboard", "photos"],
    "tooling": ["plotting", "widgets", "exercises", "course", "grading", "sandbox",
                "__main__", "__init__"],
}
RANK = {m: i for i, mods in enumerate(LAYERS.values()) for m in mods}


def module_name(path):
    """calibkit/direct.py -> direct, calibkit/exercises/nb02.py -> exercises.nb02,
    calibkit/__init__.py -> __init__."""
    rel = path.relative_to(PACKAGE).with_suffix("")
    parts = rel.parts[:-1] if rel.parts[-1] == "__init__" and len(rel.parts) > 1 else rel.parts
    return ".".join(parts)


def top(name):
    """The module of the layer table a (sub)module belongs to: calibkit.exercises.nb02 ->
    exercises."""
    return name.split(".")[0]


def imports(path):
    """The calibkit modules that ``path`` imports at module level."""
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
    return {m for m in out if top(m) in RANK}


def graph():
    return {module_name(p): imports(p) for p in PACKAGE.rglob("*.py")}


def test_every_module_has_a_layer():
    missing = {top(m) for m in graph()} - set(RANK)
    assert not missing, f"modules without a layer in LAYERS: {sorted(missing)}"


def test_imports_flow_from_the_methods_to_the_tooling():
    wrong = [(m, dep) for m, deps in graph().items() for dep in deps
             if RANK[top(dep)] > RANK[top(m)]]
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


def test_the_methods_do_not_import_matplotlib():
    for name in LAYERS["methods"] + LAYERS["beyond"]:
        text = (PACKAGE / f"{name}.py").read_text()
        tree = ast.parse(text)
        top_level = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
        names = [a.name for n in top_level if isinstance(n, ast.Import) for a in n.names]
        names += [n.module or "" for n in top_level if isinstance(n, ast.ImportFrom)]
        assert not any(n.startswith("matplotlib") for n in names), name
