"""The package layout's rules, checked on the source: sizes, private names, dependency order.

The rules are the architecture's (README, Layout): small modules with one concept each,
functions that fit on a screen, a public ``__init__`` per subpackage over private modules, and
dependencies that point one way down the data flow.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60
#: pingpong's subpackages and top-level modules, lowest first: each may import only earlier ones.
LAYERS = ("exceptions", "_outputs", "_interrupts", "_validation", "_resources", "_scenario_file",
          "_names", "_immutable", "_compilation", "ball", "perception", "robot", "strike",
          "learning", "scenario", "viz", "evaluation", "rally", "_cli_common", "_cli_sweep",
          "_cli_rally", "_cli_place", "_cli_args", "cli", "robocup")


def _sources() -> list[Path]:
    return sorted(p for d in ("pingpong", "sadmp") for p in (ROOT / d).rglob("*.py"))


def _imports(tree: ast.Module) -> list[ast.ImportFrom | ast.Import]:
    return [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom | ast.Import)]


def _layer(path: Path) -> str:
    return path.relative_to(ROOT / "pingpong").parts[0].removesuffix(".py")


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_module_is_small(path: Path) -> None:
    """Every module has at most MAX_MODULE_LINES lines."""
    n = len(path.read_text().splitlines())
    assert n <= MAX_MODULE_LINES, f"{path.name}: {n} lines"


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_function_bodies_fit_on_a_screen(path: Path) -> None:
    """No function body is longer than MAX_FUNCTION_LINES lines, its docstring excluded."""
    tree = ast.parse(path.read_text())
    long = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                body = body[1:]
            if body:
                n = body[-1].end_lineno - body[0].lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{node.name} ({n} lines)")
    assert not long, f"{path.name}: {long}"


@pytest.mark.parametrize("path", _sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_private_names_across_modules(path: Path) -> None:
    """No module imports a private name (``_x``) or another subpackage's private module.

    A module may import its own subpackage's private modules (``from . import _table``).

    pingpong's own top-level private modules (``pingpong._validation``) are the package's
    shared internals: every pingpong module may use them, nothing outside pingpong may.
    """
    tree = ast.parse(path.read_text())
    package = path.relative_to(ROOT).parts[:2]
    bad = []
    for node in _imports(tree):
        if isinstance(node, ast.ImportFrom):
            sibling = node.level == 1 and not node.module  # ``from . import _module``
            bad += [a.name for a in node.names if a.name.startswith("_")
                    and not (sibling and (path.parent / f"{a.name}.py").is_file())]
            module = node.module or ""
            if node.level == 0 and any(p.startswith("_") for p in module.split(".")[2:]):
                bad.append(module)
            parts = module.split(".")
            shared = len(parts) == 2 and package[0] == "pingpong"
            if node.level == 0 and parts[0] == "pingpong" and "._" in module and not shared:
                if tuple(parts[:2]) != package:
                    bad.append(module)
    assert not bad, f"{path.name} imports private names {bad}"


@pytest.mark.parametrize("path", sorted((ROOT / "pingpong").rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_dependencies_point_down_the_data_flow(path: Path) -> None:
    """A pingpong module imports only pingpong packages of lower layers (LAYERS order)."""
    if path.name == "__init__.py" and path.parent.name == "pingpong":
        return
    mine = _layer(path)
    assert mine in LAYERS, f"{mine} is not in LAYERS: add it at its place in the data flow"
    rank = LAYERS.index(mine)
    upward = []
    for node in _imports(ast.parse(path.read_text())):
        names = ([node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                 else [a.name for a in node.names] if isinstance(node, ast.Import) else [])
        for name in names:
            parts = (name or "").split(".")
            if parts[0] == "pingpong" and len(parts) > 1 and parts[1] != mine:
                if LAYERS.index(parts[1]) > rank:
                    upward.append(name)
    assert not upward, f"{path.relative_to(ROOT)} ({mine}) imports higher layers {upward}"


@pytest.mark.parametrize("path", sorted((ROOT / "sadmp").rglob("*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_sadmp_needs_neither_drake_nor_pingpong(path: Path) -> None:
    """sadmp is a library of numpy, scipy and scikit-learn: no pydrake, no pingpong."""
    roots = set()
    for node in _imports(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level == 0:
            roots.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
    assert not roots & {"pydrake", "pingpong"}


def test_every_subpackage_has_a_public_init_with_all() -> None:
    """Each pingpong subpackage's __init__ declares __all__ and every name in it exists."""
    import importlib

    for init in sorted((ROOT / "pingpong").glob("*/__init__.py")):
        name = f"pingpong.{init.parent.name}"
        module = importlib.import_module(name)
        assert hasattr(module, "__all__"), name
        missing = [n for n in module.__all__ if not hasattr(module, n)]
        assert not missing, f"{name}.__all__ names missing attributes {missing}"
