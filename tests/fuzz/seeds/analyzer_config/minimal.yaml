dbc: ../dbc/vehicle.dbc
vehicle: {gear_ratios: [4.696, 2.985, 2.146], final_drive: 3.55, tire_rolling_radius_m: 0.4}
channels:
  tiss_rpm: {message: TCM_ShaftSpeeds, signal: TransInputSpeed}
  pedal_pct: {message: ECM_Pedal, signal: AccelPedalPosition, scale: 100}
  gear: {message: TCM_Status, signal: GearEngaged}
detector:
  pedal_on_pct: 5
  pedal_off_pct: 4
