# Cross build for 64-bit ARM vehicle loggers on a Debian 12 amd64 machine (tools/cross_arm64.sh):
# Debian's crossbuild-essential-arm64 compilers, the arm64 -dev packages through multiarch
# (/usr/lib/aarch64-linux-gnu), the architecture-independent headers (Eigen, Catch2, CLI11,
# nlohmann-json) from /usr/include, and qemu-user to run what it built (tests, discovery).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)
# pkg-config must read the arm64 .pc files, not the host's.
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/aarch64-linux-gnu/pkgconfig:/usr/share/pkgconfig")
# yaml-cpp's arm64 -dev package would remove the host's: use the runtime package through a shim.
if(NOT EXISTS /usr/lib/aarch64-linux-gnu/cmake/yaml-cpp)
  set(yaml-cpp_DIR "${CMAKE_CURRENT_LIST_DIR}/arm64/yaml-cpp" CACHE PATH "yaml-cpp for the arm64 build")
endif()
