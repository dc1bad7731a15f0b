"""creature-tui: a terminal console for animatronic creatures."""

__version__ = "0.1.0"
