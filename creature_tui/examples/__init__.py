"""Example creature files that ship inside the package (read them via creature_tui.config)."""
