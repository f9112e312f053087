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
