"""Recording sessions to JSON Lines, replaying them as session events, exporting CSV."""

from creature_tui.record.control import RecordingControl
from creature_tui.record.export import export_csv
from creature_tui.record.recorder import Recorder, open_recorder
from creature_tui.record.replay import ReplaySession

__all__ = ["Recorder", "RecordingControl", "ReplaySession", "export_csv", "open_recorder"]
