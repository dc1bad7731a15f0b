name: Bench
safety:
  motor_power_w: {warning: 40}
  board_temp_f: {hold_s: -1}
  dynamixel_tmp_f: {warning: 100}
  dynamixel_load_pct: {warning: 90, limit: 90, hold: 3}
motors:
  - {id: jaw, pin: 0, min: 1100, max: 1900}
