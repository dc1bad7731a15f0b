# A light theme for a bright room.
name: creature-light
dark: false
primary: "#0A66C2"
secondary: "#6E40C9"
accent: "#B35900"
warning: "#B35900"
error: "#C1121F"
success: "#1A7F37"
foreground: "#1F2328"
background: "#FFFFFF"
surface: "#F6F8FA"
panel: "#EAEEF2"
variables:
  estop-background: "#C1121F"
  estop-foreground: "#FFFFFF"
  stale-foreground: "#8C959F"
