dbc: &d ../dbc/vehicle.dbc
vehicle: &v {gear_ratios: [4.696, *d], final_drive: 3.55, tire_rolling_radius_m: 0.4, self: *v}
channels: [
  tiss_rpm: {message: TCM_ShaftSpeeds
