"""The layering rules of docs/architecture.md, read from the source: calibcli/ imports nothing from
stages/ (only the command front ends in calibcli/commands/ call stages), no module is over 400
lines, and the run folder's file names are spelled in calibcli/run.py only."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from calibcli import run as run_layout

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "calibcli"
FRONT_ENDS = CORE / "commands"  # parse the command line, call a stage, print
MAX_LINES = 400


def modules(*folders: str) -> list[Path]:
    return sorted(p for f in folders for p in (ROOT / f).rglob("*.py"))


def imported(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, module) of every import in a module, the ones inside functions included."""
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.lineno, node.module))
    return out


def test_core_imports_nothing_from_stages():
    bad = []
    for path in modules("calibcli"):
        if FRONT_ENDS in path.parents:
            continue
        for line, name in imported(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if name == "stages" or name.startswith("stages."):
                bad.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert not bad, "calibcli/ outside commands/ must not import stages/ (move what it needs into calibcli/):\n" \
        + "\n".join(bad)


def test_import_check_sees_nested_imports():
    """The check above finds an import inside a function (where calib puts its lazy imports)."""
    tree = ast.parse("def f():\n    from stages.export_urdf import run_export\n    import stages.model\n")
    assert imported(tree) == [(2, "stages.export_urdf"), (3, "stages.model")]


@pytest.mark.parametrize("folder", ["calibcli", "stages", "schemas", "tests", "bench"])
def test_no_module_over_400_lines(folder):
    long = [f"{p.relative_to(ROOT)} ({n} lines)" for p in modules(folder)
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES]
    assert not long, f"split these along a seam (at most {MAX_LINES} lines a module): {', '.join(long)}"


def run_file_names() -> set[str]:
    """Every file name calibcli/run.py gives a run's files (with a dot: not set or folder names)."""
    names = {v for v in vars(run_layout).values() if isinstance(v, str) and "." in v and "{" not in v}
    names |= set(run_layout.EXPORTS.values()) | set(run_layout.SELECTIONS.values()) | set(run_layout.FIGURES)
    return names


def docstrings(tree: ast.AST) -> set[int]:
    """ids of the docstring nodes of a module, its classes and functions."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                out.add(id(first.value))
    return out


def test_run_file_names_are_spelled_in_run_py_only():
    """No code outside calibcli/run.py builds a run path from a spelled-out name: no string that is
    exactly one of run.py's file names, and no `path / "measurements"` or `path / "report"`
    (messages and help texts that mention a file inside a sentence are fine)."""
    names = run_file_names()
    folders = {run_layout.MEASUREMENTS, run_layout.REPORT}
    assert {"model.yaml", "selection-verification.csv", "calibrated.urdf"} <= names
    bad = []
    for path in modules("calibcli", "stages"):
        if path == CORE / "run.py":
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        skip = docstrings(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in skip \
                    and node.value in names:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} spells {node.value!r}")
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) \
                    and isinstance(node.right, ast.Constant) and node.right.value in folders:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} joins {node.right.value!r}")
    assert not bad, "take the run's file names from calibcli/run.py:\n" + "\n".join(bad)
