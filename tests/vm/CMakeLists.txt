# SocketCAN tests in a VM: Debian's kernel under qemu (TCG), because the build host may have no
# AF_CAN. run-in-vm.sh builds the initramfs in the build directory at test time; each test boots
# once, runs one script from this folder with can_probe and can-utils, and passes on exit 0.
# A missing qemu, kernel or busybox makes the test fail with the reason (exit 125), never pass.
add_executable(can_probe can_probe.cpp)
target_link_libraries(can_probe PRIVATE drivelined_core driveline CLI11::CLI11 driveline_warnings)
set_target_properties(can_probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests")

set(DRIVELINE_VM_RUNNER "${CMAKE_CURRENT_SOURCE_DIR}/run-in-vm.sh")

# driveline_vm_test(NAME SCRIPT [FILE...]): boot, run SCRIPT inside with can_probe and the FILEs
# under /data, fail on non-zero.
function(driveline_vm_test name script)
  set(extra_files)
  foreach(f IN LISTS ARGN)
    list(APPEND extra_files --file "${f}")
  endforeach()
  add_test(NAME "vm: ${name}"
    COMMAND "${DRIVELINE_VM_RUNNER}"
      --bin "$<TARGET_FILE:can_probe>"
      --script "${CMAKE_CURRENT_SOURCE_DIR}/${script}"
      --file "${CMAKE_CURRENT_SOURCE_DIR}/vm_lib.sh"
      ${extra_files}
      --workdir "${CMAKE_CURRENT_BINARY_DIR}/vm-${name}"
      --out "${CMAKE_CURRENT_BINARY_DIR}/vm-${name}/out"
      --timeout 150)
  # One VM at a time: two TCG guests on a 2-core host would starve each other.
  set_tests_properties("vm: ${name}" PROPERTIES LABELS vm TIMEOUT 180 RESOURCE_LOCK qemu_vm)
endfunction()

driveline_vm_test(cangen vm_cangen.sh)
driveline_vm_test(writer vm_writer.sh)
driveline_vm_test(socket vm_socket.sh)
driveline_vm_test(link vm_link.sh)
driveline_vm_test(canplayer vm_canplayer.sh)
driveline_vm_test(replay vm_replay.sh "${CMAKE_SOURCE_DIR}/data/recordings/road_g3_56.log.xz")

# drivelined end to end on vcan0 (issue 9 "Real SocketCAN end-to-end"): canplayer replays a
# recording at recorded pace, the daemon publishes on vcan0, candump captures the ROM frames; vcan0
# goes down for 2 s mid-run (at 14 s, clear of the TI/TO windows); SIGTERM at the end. The host
# half decodes the capture and checks it against the truth: vm_daemon_host.sh. About 60 s.
add_test(NAME "vm: daemon"
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/vm_daemon_host.sh" "${CMAKE_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/vm-daemon"
    "$<TARGET_FILE:drivelined>" "$<TARGET_FILE:driveline_cli>" road_g4_73 14 to)
set_tests_properties("vm: daemon" PROPERTIES LABELS vm TIMEOUT 240 RESOURCE_LOCK qemu_vm)

# The harness must fail, loudly, when it cannot boot: here with a kernel that does not exist.
add_test(NAME "vm: harness refuses a missing kernel"
  COMMAND "${DRIVELINE_VM_RUNNER}" --kernel /nonexistent/vmlinuz --workdir "${CMAKE_CURRENT_BINARY_DIR}/vm-nokernel" -- true)
set_tests_properties("vm: harness refuses a missing kernel" PROPERTIES LABELS vm
  PASS_REGULAR_EXPRESSION "run-in-vm: no readable kernel image")
