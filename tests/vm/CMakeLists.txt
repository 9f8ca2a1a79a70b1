# tests/vm: the vcan VM harness (shell scripts) and the vcan latency benchmark it runs.
add_executable(vcan_latency_bench ${CMAKE_CURRENT_SOURCE_DIR}/vcan_latency_bench.cpp)
# only the HAL and the portable core: host-tools (bf_host) is not needed on this path
target_link_libraries(vcan_latency_bench PRIVATE bf_hal_linux bf_firmware)
bf_host_flags(vcan_latency_bench)

# the guest's bound on each step of the VM suites (run-vcan-suites.sh): see vm_guard.cpp
add_executable(vm_guard ${CMAKE_CURRENT_SOURCE_DIR}/vm_guard.cpp)
bf_host_flags(vm_guard)
