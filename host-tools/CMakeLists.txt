# Host side: bf_host (simulators, emulators, references, calibration; may allocate and use Eigen)
# and the `beltforce` command-line tool. Each `beltforce` subcommand is one cmd_*.cpp file in
# host-tools/beltforce/ that registers itself (see host-tools/beltforce/command.hpp).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
file(GLOB_RECURSE BF_HOST_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lib/*.cpp)
list(FILTER BF_HOST_LIB_SOURCES EXCLUDE REGEX "_test\\.cpp$")
add_library(bf_host STATIC ${BF_HOST_LIB_SOURCES})
target_include_directories(bf_host PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bf_host PUBLIC bf_firmware bf_hal_virtual Eigen3::Eigen)
if(TARGET bf_hal_linux)
  target_link_libraries(bf_host PUBLIC bf_hal_linux)
endif()
bf_host_flags(bf_host)

file(GLOB BF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/beltforce/*.cpp)
list(FILTER BF_CLI_SOURCES EXCLUDE REGEX "_test\\.cpp$")
add_executable(beltforce ${BF_CLI_SOURCES})
target_link_libraries(beltforce PRIVATE bf_host bf_build_id)
# Default data paths (scenarios) of the source tree; every command also takes explicit paths.
target_compile_definitions(beltforce PRIVATE BF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
bf_host_flags(beltforce)
