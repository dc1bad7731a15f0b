# High contrast for projectors at workshops: pure black, bright primaries, no subtle greys.
name: creature-contrast
dark: true
primary: "#00FFFF"
secondary: "#FFFF00"
accent: "#FFFF00"
warning: "#FFFF00"
error: "#FF0000"
success: "#00FF00"
foreground: "#FFFFFF"
background: "#000000"
surface: "#000000"
panel: "#000000"
luminosity_spread: 0.0
text_alpha: 1.0
variables:
  estop-background: "#FF0000"
  estop-foreground: "#FFFFFF"
  stale-foreground: "#AAAAAA"
  border: "#FFFFFF"
