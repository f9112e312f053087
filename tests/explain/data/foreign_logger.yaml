# The analyzer file of a logger that is not the twin's (foreign_logger.dbc): how a user with
# another DBC binds their channels. Its sensors are the twin's own (the recordings are twin
# recordings re-encoded by tests/common/foreign_dbc.hpp), so the latencies declared are those
# sensors' true ones: edge-timed speeds on time, the strain bridge's 40 Hz first-order filter
# 1 / (2 pi 40 Hz) = 4.0 ms, the seat accelerometer's 100 Hz one 1.6 ms.
dbc: foreign_logger.dbc

vehicle:
  gear_ratios: [4.696, 2.985, 2.146, 1.769, 1.52, 1.275, 1, 0.854, 0.689, 0.636]
  final_drive: 3.55
  tire_rolling_radius_m: 0.4

channels:
  pedal_pct: {message: PCM_Pedal, signal: Pdl_Pos}
  engine_torque_nm: {message: PCM_Drive, signal: Eng_TqReq}
  engine_speed_rpm: {message: PCM_Drive, signal: Eng_N, latency_s: 0}
  tiss_rpm: {message: TCU_Speeds, signal: W_In, latency_s: 0}
  toss_rpm: {message: TCU_Speeds, signal: W_Out, latency_s: 0}
  diff_speed_rpm: {message: LOG_Driveline, signal: N_Axle, latency_s: 0}
  wheel_rl_rpm: {message: ESC_Wheels, signal: N_RL, latency_s: 0}
  wheel_rr_rpm: {message: ESC_Wheels, signal: N_RR, latency_s: 0}
  prop_torque_nm: {message: LOG_Driveline, signal: T_Prop, latency_s: 0.004}
  gear: {message: TCU_State, signal: Gear_Act}
  tcc_locked: {message: TCU_State, signal: Lockup_St}
  seat_accel_x_g: {message: LOG_Seat, signal: Acc_Seat, latency_s: 0.0016}
  vehicle_speed_kph: {message: ESC_Speed, signal: V_Veh}
  drive_mode: {message: TCU_State, signal: Mode_Sport}
