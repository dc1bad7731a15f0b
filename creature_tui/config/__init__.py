"""Creature files: the motor model, the loader for our YAML and the reference JSON."""

from __future__ import annotations

from importlib.resources import as_file, files
from pathlib import Path

from creature_tui.config.load import format_of, load_creature, parse_creature
from creature_tui.config.model import (
    MODULES,
    Creature,
    DefaultPosition,
    Motor,
    MotorKind,
    Safety,
    Threshold,
)
from creature_tui.errors import ConfigError

DEMO_CREATURE = "demo-creature.yaml"


def example_path(name: str) -> Path:
    """The path of a bundled example creature file, e.g. "heron.yaml".

    Raises FileNotFoundError when there is no such example.
    """
    resource = files("creature_tui.examples").joinpath(name)
    if not resource.is_file():
        raise FileNotFoundError(f"no bundled example creature {name!r}")
    # The package is installed as plain files (editable or wheel), so this path
    # stays valid after the context closes; a zipped install would need extraction.
    with as_file(resource) as path:
        return Path(path)


def demo_creature_path() -> Path:
    """The creature `creature-tui --demo` drives (one version-4 board on module A)."""
    return example_path(DEMO_CREATURE)


__all__ = [
    "DEMO_CREATURE",
    "MODULES",
    "ConfigError",
    "Creature",
    "DefaultPosition",
    "Motor",
    "MotorKind",
    "Safety",
    "Threshold",
    "demo_creature_path",
    "example_path",
    "format_of",
    "load_creature",
    "parse_creature",
]
