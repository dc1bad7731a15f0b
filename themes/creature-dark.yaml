# The default console theme: dark, for a desk. Keys are textual.theme.Theme's fields.
name: creature-dark
dark: true
primary: "#4EA8DE"
secondary: "#5E60CE"
accent: "#FFB000"
warning: "#FFB000"
error: "#FF3B30"
success: "#3FB950"
foreground: "#E6EDF3"
background: "#0D1117"
surface: "#161B22"
panel: "#1F2630"
variables:
  estop-background: "#C1121F"
  estop-foreground: "#FFFFFF"
  stale-foreground: "#7D8590"
