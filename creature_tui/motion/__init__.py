"""Motion: poses and keyframe animations as 50 Hz targets, their files and playback.

`animation` and `files` know nothing of the session; `playback` (the engine's side) uses
its event types, so import it by name: `creature_tui.motion.playback`.
"""
