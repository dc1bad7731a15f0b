"""Only creature_tui/ui may import Textual: the other layers must run headless."""

from __future__ import annotations

import ast
from pathlib import Path

import creature_tui

PACKAGE = Path(creature_tui.__file__).parent


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_only_ui_imports_textual() -> None:
    offenders = [
        str(p.relative_to(PACKAGE))
        for p in PACKAGE.rglob("*.py")
        if "ui" not in p.relative_to(PACKAGE).parts[:1] and "textual" in _imports(p)
    ]
    assert offenders == []


def test_the_scan_sees_the_ui_importing_textual() -> None:
    # Guards the scan itself: were it blind, the test above would pass vacuously.
    assert "textual" in _imports(PACKAGE / "ui" / "app.py")
    assert len(list(PACKAGE.rglob("*.py"))) > 20


def test_run_console_does_not_load_textual_on_import() -> None:
    assert "textual" not in _imports(PACKAGE / "ui" / "__init__.py")
