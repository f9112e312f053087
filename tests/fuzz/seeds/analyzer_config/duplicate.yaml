dbc: ../dbc/vehicle.dbc
vehicle: {gear_ratios: [4.696], final_drive: 3.55, tire_rolling_radius_m: 0.4}
channels:
  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed, signal: X}
detector:
  pedal_on_pct: 5
  pedal_on_pct: 7
