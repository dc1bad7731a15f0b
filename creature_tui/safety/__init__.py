"""Safety on top of the session: the watchdog, its latch, stale readings and the STATS check.

Installed by the front-ends (`install_safety(session)`); the session core knows nothing of it.
"""

from creature_tui.safety.handle import SafetyHandle, install_safety

__all__ = ["SafetyHandle", "install_safety"]
