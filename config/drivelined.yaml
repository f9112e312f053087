# drivelined configuration. Paths are relative to this file; every key is checked at start
# (unknown keys and values out of range stop the daemon with exit code 2, naming file:line: key).
analyzer: analyzer.yaml          # how to read the vehicle: DBC, channel bindings, ratios, tunables

input:
  interface: can0                # SocketCAN interface read when not replaying (--replay LOG)
  ring_frames: 65536             # reader -> processing ring; a full ring drops frames, counted
  batch: 64                      # frames per recvmmsg call
  receive_buffer_bytes: 0        # SO_RCVBUF request; 0: kernel default

publish:
  interface: ""                  # where the ROM frames go (e.g. can0); empty: only --output-log
  dbc: ../dbc/drivelined_rom.dbc # what the frames look like (ids remappable below)
  period_s: 0.5                  # the ROM store is checked this often (data time)
  events: true                   # one drivability frame per detected event
  min_freq_hz: 1.0               # plausibility gates: nothing outside them is ever sent
  max_freq_hz: 15.0
  max_lash_deg: 45.0
  min_zeta: 0.0
  max_zeta: 1.0
  min_events: 3                  # events a figure needs
  max_std_rel: 0.3               # per-event std / figure
  max_ci95_rel: 0.1              # 95 % interval half-width / figure (where the analyzer gives one)
  require_converged: true        # only figures the analyzer calls converged
  step_rel: 0.01                 # resend a figure that moved more than this fraction
  refresh_s: 1.0                 # and at least this often (a listener that starts late waits no longer)
  max_frames_per_s: 20           # ROM frames in any 1 s window (a lash item is two frames)
  # ids: {DL_RomShuffleTi: 0x6E0}   # remap a frame id (one the vehicle DBC uses is refused)

state:
  path: drivelined.state         # relative: under $STATE_DIRECTORY (systemd), else beside this file
  period_s: 30                   # also written at shutdown; a power cut loses at most this much

log:
  level: info                    # trace | debug | info | warn | error
  health_period_s: 10            # frames/s, ring fill, drops, stale channels, CPU
  warnings_per_min: 12           # per kind; the rest are counted in the health line
  json_file: ""                  # JSON-lines copy of the log (rotating); empty: none
  json_max_bytes: 10485760
  json_files: 3
