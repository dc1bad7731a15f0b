"""Render the console in demo mode (seeded simulator, 120x40) to docs/console.svg for the README."""

from __future__ import annotations

import asyncio
import sys
import tempfile
import time
from pathlib import Path

from creature_tui.config import demo_creature_path, load_creature
from creature_tui.safety.handle import install_safety
from creature_tui.session import Session, SessionOptions
from creature_tui.ui.app import CreatureApp
from creature_tui.ui.slider import MotorSlider

OUT = Path(__file__).resolve().parent.parent / "docs" / "console.svg"


async def main(out: Path) -> None:
    creature = load_creature(demo_creature_path())
    port = "sim://?board-version=4&seed=1&stats-period=1"
    session = Session(creature, {"A": port}, SessionOptions())
    watchdog = install_safety(session)
    session.start()
    with tempfile.TemporaryDirectory() as settings:
        app = CreatureApp(
            session, creature=creature, watchdog=watchdog, settings_dir=Path(settings)
        )
        async with app.run_test(headless=True, size=(120, 40)) as pilot:
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline and not session.telemetry.snapshot("A").board:
                await asyncio.sleep(0.1)
            await pilot.press("a")  # arm
            await asyncio.sleep(0.3)
            app.query(MotorSlider).first().focus()
            for _ in range(4):  # open the jaw a little, so a slider shows motion
                await pilot.press("pageup")
            await asyncio.sleep(1.0)
            for _ in range(3):  # and back a little: the row's graph shows the moves
                await pilot.press("pagedown")
                await asyncio.sleep(1.0)
            await asyncio.sleep(6.0)  # some seconds of telemetry for the graphs
            app.refresh_now()
            await pilot.pause()
            app.save_screenshot(out.name, str(out.parent))
    session.stop()


if __name__ == "__main__":
    asyncio.run(main(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT))
    print(f"wrote {OUT if len(sys.argv) < 2 else sys.argv[1]}")
