"""Console themes as YAML data files, and the small settings file that remembers the choice."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from textual.theme import Theme

import creature_tui
from creature_tui.config.load import _parse_yaml, _read_text
from creature_tui.errors import ConfigError

DEFAULT_THEME = "creature-dark"
# Short names for --theme (the CLI's help says "dark, light, high-contrast").
ALIASES = {"dark": "creature-dark", "light": "creature-light",
           "high-contrast": "creature-contrast", "contrast": "creature-contrast"}  # fmt: skip


def resolve_theme_name(name: str) -> str:
    """A theme's full name from a short one; other names pass unchanged."""
    return ALIASES.get(name.strip().lower(), name)


SETTINGS_FILE = "settings.json"


def themes_dirs() -> list[Path]:
    """Where theme files live: inside an installed wheel first, then a source checkout."""
    package = Path(creature_tui.__file__).resolve().parent
    return [d for d in (package / "_themes", package.parent / "themes") if d.is_dir()]


def load_theme_file(path: Path) -> Theme:
    """One YAML file as a Theme. Raises ValueError naming the file when it is not one."""
    try:
        # The creature file's parser: its depth and size bounds hold for any file we read.
        data: Any = _parse_yaml(_read_text(path, str(path)), str(path))
        if not isinstance(data, dict):
            raise ValueError("not a mapping")
        data.setdefault("name", path.stem)
        return Theme(**data)
    except ConfigError as err:
        raise ValueError(f"not a theme: {err}") from err
    except (TypeError, ValueError) as err:
        raise ValueError(f"{path}: not a theme: {err}") from err


def load_themes(dirs: list[Path] | None = None) -> dict[str, Theme]:
    """Every theme found, by name; the first directory wins on a name clash."""
    found: dict[str, Theme] = {}
    for folder in dirs if dirs is not None else themes_dirs():
        for path in sorted(folder.glob("*.yaml")):
            theme = load_theme_file(path)
            found.setdefault(theme.name, theme)
    return found


def default_settings_dir() -> Path:
    """`$XDG_CONFIG_HOME/creature-tui`, or `~/.config/creature-tui`."""
    base = os.environ.get("XDG_CONFIG_HOME") or str(Path.home() / ".config")
    return Path(base) / "creature-tui"


class Settings:
    """The console's remembered choices (today: the theme), as JSON in one small file."""

    def __init__(self, folder: Path | str | None = None) -> None:
        self.path = Path(folder or default_settings_dir()) / SETTINGS_FILE
        self.data: dict[str, Any] = self._read()

    def _read(self) -> dict[str, Any]:
        try:
            data = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):
            return {}  # no file yet, or a damaged one (even nested past json's limit): defaults
        return data if isinstance(data, dict) else {}

    @property
    def theme(self) -> str | None:
        value = self.data.get("theme")
        return value if isinstance(value, str) else None

    def save_theme(self, name: str) -> None:
        """Remember the theme; a settings folder that cannot be written is not fatal."""
        if self.data.get("theme") == name:
            return
        self.data["theme"] = name
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(json.dumps(self.data, indent=2) + "\n", encoding="utf-8")
        except OSError:
            pass
