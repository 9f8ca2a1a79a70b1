# boards/linux-rt: beltforced, the daemon running the firmware on a PREEMPT_RT Linux box.
# beltforced_core = everything but main.cpp, so host_tests can test the options and statistics.
# Only the portable core and hal/linux: the daemon does not depend on host-tools.
file(GLOB BF_LINUXRT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER BF_LINUXRT_SOURCES EXCLUDE REGEX "(_test|/main)\\.cpp$")
add_library(beltforced_core STATIC ${BF_LINUXRT_SOURCES})
target_include_directories(beltforced_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(beltforced_core PUBLIC bf_firmware bf_hal_linux)
bf_host_flags(beltforced_core)
target_compile_options(beltforced_core PRIVATE -Wconversion -Wshadow -Werror)

add_executable(beltforced ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(beltforced PRIVATE beltforced_core bf_build_id)
bf_host_flags(beltforced)
target_compile_options(beltforced PRIVATE -Wconversion -Wshadow -Werror)

# host_tests runs beltforced as a black box (BF_BIN_DIR) and unit-tests beltforced_core
if(TARGET host_tests)
  target_link_libraries(host_tests PRIVATE beltforced_core)
  add_dependencies(host_tests beltforced)
endif()
if(TARGET vcan_tests)
  # the real-time cell test runs `beltforce sim cell --realtime`, which starts beltforced
  add_dependencies(vcan_tests beltforced beltforce)
  # beltforced with the allocation counter around its serving loop (tests/alloc/alloc_hook.hpp);
  # BeltforcedOverVcan.NothingAllocatesWhileServing runs it. Not under sanitizers (ASan owns malloc).
  if(NOT BF_SANITIZE)
    add_executable(beltforced_alloc_watch ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp ${PROJECT_SOURCE_DIR}/tests/alloc/alloc_hook.cpp
                                          ${PROJECT_SOURCE_DIR}/tests/alloc/daemon_alloc_watch.cpp)
    target_link_libraries(beltforced_alloc_watch PRIVATE beltforced_core bf_build_id)
    target_compile_options(beltforced_alloc_watch PRIVATE -Wconversion -Wshadow -Werror)
    bf_host_flags(beltforced_alloc_watch)
    add_dependencies(vcan_tests beltforced_alloc_watch)
  endif()
endif()
