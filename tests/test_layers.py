"""Imports run one way down the layers (DESIGN.md): protocol -> transport -> session -> safety
-> ui / headless; the creature's description (config/, motion/) never imports a layer."""

from __future__ import annotations

import ast
from pathlib import Path

import creature_tui

PACKAGE = Path(creature_tui.__file__).parent
# What each package may import of ours (besides itself, errors and the package root).
ALLOWED = {
    "protocol": set(),
    "transport": {"protocol", "sim"},  # sim:// is one more pyserial URL
    "sim": {"protocol"},
    "config": {"protocol"},
    "motion": {"config"},
    "session": {"protocol", "transport", "config", "motion"},
    "safety": {"protocol", "session", "config"},
    "record": {"protocol", "session", "config", "motion"},
    "puppet": {"protocol", "session", "config", "motion"},
}


def _ours(path: Path) -> set[str]:
    """The creature_tui subpackages a module imports (runtime and TYPE_CHECKING alike)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        for name in names:
            parts = name.split(".")
            if parts[0] == "creature_tui" and len(parts) > 1:
                found.add(parts[1])
    return found


def test_imports_run_one_way() -> None:
    offenders = []
    for package, allowed in ALLOWED.items():
        for path in (PACKAGE / package).rglob("*.py"):
            name = str(path.relative_to(PACKAGE))
            wrong = _ours(path) - allowed - {package, "errors"}
            if wrong:
                offenders.append(f"{name} imports {sorted(wrong)}")
    assert offenders == []


def test_the_scan_sees_an_import() -> None:
    assert "protocol" in _ours(PACKAGE / "session" / "engine.py")
