"""Themes from the YAML files in themes/, --theme, the palette, and the remembered choice."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_ui_support import make_app, said, unstarted_session, until

from creature_tui.ui.themes import (
    DEFAULT_THEME,
    Settings,
    default_settings_dir,
    load_theme_file,
    load_themes,
    themes_dirs,
)

SHIPPED = {"creature-dark", "creature-light", "creature-contrast"}


def test_three_themes_ship_as_yaml_and_become_textual_themes() -> None:
    themes = load_themes()
    assert set(themes) >= SHIPPED
    assert themes["creature-light"].dark is False
    assert themes["creature-contrast"].background == "#000000"
    assert all("estop-background" in t.variables for t in themes.values())


def test_themes_load_from_a_checkout_and_from_an_installed_layout(tmp_path: Path) -> None:
    checkout = [d for d in themes_dirs() if d.name == "themes"]
    assert checkout, "themes/ next to the package"
    installed = tmp_path / "_themes"  # what the wheel's force-include produces
    installed.mkdir()
    for path in checkout[0].glob("*.yaml"):
        (installed / path.name).write_text(path.read_text())
    assert set(load_themes([installed])) == set(load_themes(checkout))


def test_a_broken_theme_file_names_itself(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("- just\n- a list\n")
    with pytest.raises(ValueError, match=r"bad\.yaml"):
        load_theme_file(bad)


def test_settings_dir_follows_xdg(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    assert default_settings_dir() == tmp_path / "creature-tui"
    monkeypatch.delenv("XDG_CONFIG_HOME")
    assert default_settings_dir() == Path.home() / ".config" / "creature-tui"


def test_settings_survive_a_damaged_file(tmp_path: Path) -> None:
    (tmp_path / "settings.json").write_text("{not json")
    settings = Settings(tmp_path)
    assert settings.theme is None
    settings.save_theme("creature-light")
    assert json.loads((tmp_path / "settings.json").read_text()) == {"theme": "creature-light"}


async def test_theme_flag_then_remembered_between_runs(tmp_path: Path) -> None:
    app = make_app(unstarted_session(), tmp_path, theme="creature-contrast")
    async with app.run_test(headless=True, size=(80, 24)) as pilot:
        assert app.theme == "creature-contrast"
        app.theme = "creature-light"  # what the palette's theme picker does
        await until(pilot, lambda: Settings(tmp_path / "settings").theme == "creature-light")
    again = make_app(unstarted_session(), tmp_path)
    async with again.run_test(headless=True, size=(80, 24)):
        assert again.theme == "creature-light"


async def test_unknown_theme_falls_back_with_a_notice(tmp_path: Path) -> None:
    app = make_app(unstarted_session(), tmp_path, theme="no-such-theme")
    async with app.run_test(headless=True, size=(80, 24)) as pilot:
        assert app.theme == DEFAULT_THEME
        await until(pilot, lambda: any("no-such-theme" in m for m in said(app)))


async def test_builtin_textual_theme_still_renders(tmp_path: Path) -> None:
    # Our TCSS uses variables Textual's own themes lack; the app supplies defaults.
    app = make_app(unstarted_session(), tmp_path, theme="textual-light")
    async with app.run_test(headless=True, size=(80, 24)):
        assert app.theme == "textual-light"
        assert "ESTOP" in app.export_screenshot()  # the whole screen, drawn in that theme


async def test_theme_short_names(tmp_path: Path) -> None:
    app = make_app(unstarted_session(), tmp_path, theme="high-contrast")
    async with app.run_test(headless=True, size=(80, 24)):
        assert app.theme == "creature-contrast"
