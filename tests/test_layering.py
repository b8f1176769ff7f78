"""The layering rule of docs/architecture.md: a module imports only modules of lower layers
(or, in the core, its own folder). Read from the sources, lazy imports included."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "python" / "twohands"
CORE = ROOT / "crates" / "twohands-core" / "src"

#: Lowest first. A module may import any module of a lower layer, none of its own or a higher one.
PYTHON_LAYERS = [
    {"_core", "_arrays", "cache", "poses"},
    {"robot"},
    {"scene", "robot_init"},
    {"collision"},
    {"reach"},
    {"task", "grasp", "plan", "trajectory"},
    {"planner"},
    {"plots"},
    {"sim"},
    {"render", "viz"},
    {"cli"},
]
CORE_LAYERS = [
    {"error", "vector", "parallel"},
    {"math"},
    {"model"},
    {"kinematics"},
    {"collision"},
    {"ik", "reach"},
    {"handover", "grasp", "planning", "trajectory"},
    {"plan"},
]


def layer_of(layers: list[set[str]], module: str) -> int:
    for index, names in enumerate(layers):
        if module in names:
            return index
    raise AssertionError(f"{module} is in no layer of docs/architecture.md")


def python_imports(path: Path, package: Path) -> set[str]:
    """The package's top-level modules that ``path`` imports (relative imports, lazy ones included)."""
    package_depth = len(path.relative_to(package).parts) - 1  # folders between the package root and the file
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            if node.level - 1 < package_depth:
                continue  # within its own subpackage
            if node.module:
                found.add(node.module.split(".")[0])
            else:
                found.update(alias.name for alias in node.names)
    return found


def python_wrong_arrows(package: Path) -> list[str]:
    wrong = []
    for path in sorted(package.rglob("*.py")):
        top = path.relative_to(package).parts[0].removesuffix(".py")
        if top == "__init__":
            continue
        for imported in sorted(python_imports(path, package)):
            if layer_of(PYTHON_LAYERS, imported) >= layer_of(PYTHON_LAYERS, top):
                wrong.append(f"{path.relative_to(package)} imports {imported}")
    return wrong


def test_python_modules_import_only_lower_layers() -> None:
    modules = {path.stem for path in PACKAGE.glob("*.py")} - {"__init__"} | {path.name for path in PACKAGE.iterdir() if (path / "__init__.py").exists()}
    for module in modules:
        layer_of(PYTHON_LAYERS, module)
    assert not python_wrong_arrows(PACKAGE)


def test_the_python_check_sees_wrong_arrows(tmp_path: Path) -> None:
    """A lazy upward import, and one from a subpackage, are found; imports within a subpackage are not arrows."""
    (tmp_path / "cli").mkdir()
    (tmp_path / "robot.py").write_text("def checker():\n    from .collision import CollisionChecker\n    return CollisionChecker\n")
    (tmp_path / "scene.py").write_text("from .robot import Robot\nfrom . import _core, reach\n")
    (tmp_path / "cli" / "__init__.py").write_text("from . import demo\n")
    (tmp_path / "cli" / "demo.py").write_text("from .common import console\nfrom ..reach import ReachabilityMap\n")
    (tmp_path / "plots" / "sub").mkdir(parents=True)
    (tmp_path / "plots" / "sub" / "x.py").write_text("from ...cli import app\n")
    assert python_wrong_arrows(tmp_path) == ["plots/sub/x.py imports cli", "robot.py imports collision", "scene.py imports reach"]


def core_wrong_arrows(source: Path) -> list[str]:
    uses = re.compile(r"\bcrate::([a-z_]+)")
    wrong = []
    for path in sorted(source.rglob("*.rs")):
        top = path.relative_to(source).parts[0].removesuffix(".rs")
        if top == "lib":
            continue
        for module in sorted(set(uses.findall(path.read_text())) - {top}):
            if layer_of(CORE_LAYERS, module) >= layer_of(CORE_LAYERS, top):
                wrong.append(f"{path.relative_to(source)} uses crate::{module}")
    return wrong


def test_core_modules_import_only_lower_layers() -> None:
    for path in CORE.iterdir():
        if path.name != "lib.rs":
            layer_of(CORE_LAYERS, path.name.removesuffix(".rs"))
    assert not core_wrong_arrows(CORE)


def test_the_core_check_sees_wrong_arrows(tmp_path: Path) -> None:
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "chain.rs").write_text("use crate::kinematics::ChainData;\nuse crate::model::Robot;\nuse crate::{Error, Result};\n")
    (tmp_path / "reach.rs").write_text("use crate::ik::IkSolver;\nuse crate::collision::CollisionChecker;\n")
    assert core_wrong_arrows(tmp_path) == ["model/chain.rs uses crate::kinematics", "reach.rs uses crate::ik"]


def test_the_viewer_imports_no_simulation() -> None:
    """`viz` sits above `sim` by layer, yet shows the plan file alone: it imports neither `sim` nor `render`."""
    imported = set().union(*(python_imports(path, PACKAGE) for path in (PACKAGE / "viz").rglob("*.py")))
    assert "plan" in imported and not imported & {"sim", "render"}
