# Project-wide warning set; applied to our own targets only (never to system headers).
add_library(driveline_warnings INTERFACE)
target_compile_options(driveline_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion -Wnon-virtual-dtor
  -Wold-style-cast -Wcast-align -Woverloaded-virtual -Wdouble-promotion
  -Wformat=2 -Wimplicit-fallthrough)
if(DRIVELINE_WERROR)
  target_compile_options(driveline_warnings INTERFACE -Werror)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 at -O3 reports -Wrestrict inside libstdc++'s std::string (GCC bug 105329): a false
    # positive in a system header that we cannot fix; it stays a warning, not an error.
    target_compile_options(driveline_warnings INTERFACE -Wno-error=restrict)
  endif()
endif()
if(CMAKE_INTERPROCEDURAL_OPTIMIZATION AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # With LTO (release preset) GCC 12 re-runs its middle-end warnings at link time across
  # translation units and reports -Wstringop-overflow inside libstdc++'s char_traits::copy with an
  # impossible bound (GCC bug 105651 family); our code is checked by the non-LTO builds.
  target_link_options(driveline_warnings INTERFACE -Wno-stringop-overflow)
endif()
