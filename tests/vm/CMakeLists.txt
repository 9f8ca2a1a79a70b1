# tests/vm: the vcan VM harness (shell scripts) and the vcan latency benchmark it runs.
add_executable(vcan_latency_bench ${CMAKE_CURRENT_SOURCE_DIR}/vcan_latency_bench.cpp)
# only the HAL and the portable core: host-tools (bf_host) is not needed on this path
target_link_libraries(vcan_latency_bench PRIVATE bf_hal_linux bf_firmware)
bf_host_flags(vcan_latency_bench)
