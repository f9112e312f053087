# yaml-cpp for the arm64 cross build, without libyaml-cpp-dev:arm64: Debian 12 does not let it sit
# beside the host's libyaml-cpp-dev (not Multi-Arch: same; installing one removes the other, and
# the host build with it). The headers are architecture-independent, so the host's serve; the
# library is the arm64 runtime package's (libyaml-cpp0.7:arm64, co-installable).
set(_lib /usr/lib/aarch64-linux-gnu/libyaml-cpp.so.0.7)
if(NOT EXISTS "${_lib}" OR NOT EXISTS /usr/include/yaml-cpp/yaml.h)
  set(yaml-cpp_FOUND FALSE)
  set(yaml-cpp_NOT_FOUND_MESSAGE "needs libyaml-cpp0.7:arm64 (${_lib}) and the host's libyaml-cpp-dev")
  return()
endif()
if(NOT TARGET yaml-cpp)
  add_library(yaml-cpp SHARED IMPORTED)
  set_target_properties(yaml-cpp PROPERTIES IMPORTED_LOCATION "${_lib}" INTERFACE_INCLUDE_DIRECTORIES /usr/include)
endif()
set(yaml-cpp_FOUND TRUE)
