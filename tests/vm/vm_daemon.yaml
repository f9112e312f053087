# drivelined for `vm: daemon`: placed at /data/config/drivelined.yaml in the VM, beside the
# bundled analyzer.yaml (which names ../dbc/vehicle.dbc), so the shipped files run unmodified.
analyzer: analyzer.yaml
input:
  interface: vcan0                # canplayer replays the recording here
  receive_buffer_bytes: 4194304   # the default queue (~200 frames) overflowed when TCG stalled the reader
publish:
  interface: vcan0                # and the ROM frames go back onto the same bus, as in a vehicle
  dbc: ../dbc/drivelined_rom.dbc
state:
  path: /tmp/drivelined.state     # /data is read-only in spirit; /tmp is the VM's tmpfs
  period_s: 10
log:
  health_period_s: 1              # the shortest allowed: a 2 s outage shows in at least one line
