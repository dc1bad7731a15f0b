"""Puppeteering: live inputs that drive a running session through its public API (a game
controller, the capture of what the sliders do). Above the session, beside the console and
headless mode; `motion/` stays the pure animation model these produce and consume."""
