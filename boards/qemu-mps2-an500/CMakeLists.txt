# boards/qemu-mps2-an500: the emulated Cortex-M7 (QEMU -M mps2-an500) used by CI.
#   target_tests.elf  every portable CppUTest suite (BF_FIRMWARE_TESTS) + tests/target golden vectors
#   bench.elf         instruction counts per control step (benchcount plugin, run-bench.sh)
#   benchcount.so     the QEMU TCG plugin, built for the host with the host C compiler
#   heap-guard probes (tests/target/heap_guard) proving the linker's heap ASSERTs fire
# ctest in this build dir (label "target") runs them all; run-target-tests.sh is the entry point.
include(${PROJECT_SOURCE_DIR}/boards/cortex-m/image.cmake)
# newlib-nano (the toolchain file's default) for production-like images only: the test image links
# the full newlib, whose printf has long long and float conversions that test files use
# (snprintf "%lld" builds inputs in firmware/rsi tests; nano would print garbage there).
string(REPLACE "--specs=nano.specs" "" CMAKE_EXE_LINKER_FLAGS "${CMAKE_EXE_LINKER_FLAGS}")
set(BF_NANO --specs=nano.specs)
bf_mcu_startup_lib()
enable_testing()

set(BF_QEMU_ARM qemu-system-arm CACHE STRING "QEMU for the emulated target")
set(BF_QEMU_ARGS -M mps2-an500 -nographic -monitor none -serial none
    -semihosting-config enable=on,target=native)
set(BF_TARGET_CPPUTEST_DIR ${PROJECT_SOURCE_DIR}/build/target-cache/cpputest-m7 CACHE PATH
    "CppUTest cross-built for Cortex-M7 (boards/qemu-mps2-an500/build-cpputest.sh)")
# Instruction budgets (run-bench.sh, docs/mcu.md has the table):
#   BF_STEP_BUDGET       issue 8's control step = bench group 2: sensing::compensate (gravity
#                        compensation + belt-frame transform) + control::correction_limit (speed gain)
#                        + control::update (FC1 + FC2 + PID + clamp). The target, 2000, is the gate.
#   BF_FULL_STEP_BUDGET  bench group 1: sensing::compensate + the cell's whole app::step in FORCE
#                        (also command, supervisor, state machine, selection, correction-frame rotation,
#                        POSCORR limiter). A regression guard at the measured worst case (2520) + ~7 %.
# Build dirs configured before this change cache the old full-step guard (5500, on group 1): drop it
# so the gate takes its new meaning and value there too.
if(BF_STEP_BUDGET STREQUAL "5500")
  unset(BF_STEP_BUDGET CACHE)
endif()
set(BF_STEP_BUDGET 2000 CACHE STRING "Budget (instructions, worst case) of the control step on Cortex-M7 (bench group 2)")
set(BF_FULL_STEP_BUDGET 2900 CACHE STRING "Budget (instructions, worst case) of the full cell step on Cortex-M7 (bench group 1)")
# RSI parse of the full 464-byte packet (bench group 9): measured 11146 after the parser work, a
# regression guard at + ~8 % (it was 31206 before; docs/rsi.md "Parser cost").
set(BF_PARSE_BUDGET 12000 CACHE STRING "Budget (instructions) of rsi::parse_rob of the full RSI 3 packet on Cortex-M7 (bench group 9)")

# An OBJECT library: its strong bf_board_exit/bf_board_fault must override startup's weak ones,
# which an archive member would not (nothing references it).
add_library(bf_board_qemu OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/board.cpp)
target_link_libraries(bf_board_qemu PUBLIC bf_cortex_m)
bf_firmware_flags(bf_board_qemu)

# --- on-target unit tests ------------------------------------------------------------------
file(GLOB BF_TARGET_ONLY_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/target/*_test.cpp)
if(EXISTS ${BF_TARGET_CPPUTEST_DIR}/lib/libCppUTest.a)
  add_executable(target_tests ${CMAKE_CURRENT_SOURCE_DIR}/test_main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/syscalls.cpp
                 ${BF_FIRMWARE_TESTS} ${BF_TARGET_ONLY_TESTS} ${PROJECT_SOURCE_DIR}/hal/stm32h7/fdcan.cpp
                 ${PROJECT_SOURCE_DIR}/hal/stm32h7/flash.cpp
                 ${PROJECT_SOURCE_DIR}/hal/stm32h7/flash_banks.cpp ${PROJECT_SOURCE_DIR}/hal/stm32h7/program_flash.cpp)
  target_include_directories(target_tests PRIVATE ${BF_TARGET_CPPUTEST_DIR}/include)
  target_compile_definitions(target_tests PRIVATE CPPUTEST_USE_STD_CPP_LIB=0 CPPUTEST_USE_LONG_LONG=1)
  # The host's CppUTest (CPPUTEST_USE_STD_CPP_LIB=1) includes <new>, <memory> and <string> into every
  # test file; the target build (=0) does not. Force-including the same three gives the test files
  # the same declarations on both, so a suite that builds on the host builds here unchanged.
  target_compile_options(target_tests PRIVATE -Wall -Wextra
                         "SHELL:-include new" "SHELL:-include memory" "SHELL:-include string")
  target_link_libraries(target_tests PRIVATE bf_firmware bf_board_qemu
                        ${BF_TARGET_CPPUTEST_DIR}/lib/libCppUTestExt.a ${BF_TARGET_CPPUTEST_DIR}/lib/libCppUTest.a)
  bf_mcu_image(target_tests MEMORY mem_mps2_an500_test.ld HEAP STACK 65536)
  add_test(NAME target_tests COMMAND ${BF_QEMU_ARM} ${BF_QEMU_ARGS} -kernel $<TARGET_FILE:target_tests>)
  set_tests_properties(target_tests PROPERTIES LABELS "target" TIMEOUT 300)
else()
  message(STATUS "qemu-mps2-an500: no cross-built CppUTest at ${BF_TARGET_CPPUTEST_DIR}; "
                 "run boards/qemu-mps2-an500/build-cpputest.sh (target_tests not built)")
endif()

# --- instruction budget --------------------------------------------------------------------
add_executable(bench ${CMAKE_CURRENT_SOURCE_DIR}/bench_main.cpp)
target_link_libraries(bench PRIVATE bf_firmware bf_board_qemu)
target_link_options(bench PRIVATE ${BF_NANO})
bf_firmware_flags(bench)
bf_mcu_image(bench MEMORY mem_mps2_an500.ld)

# The plugin is host code: built with the host C compiler, not the cross toolchain.
find_program(BF_HOST_CC NAMES cc gcc REQUIRED)
set(BF_BENCHCOUNT ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/benchcount.so)
add_custom_command(OUTPUT ${BF_BENCHCOUNT}
  COMMAND ${BF_HOST_CC} -O2 -Wall -Wextra -Werror -shared -fPIC -o ${BF_BENCHCOUNT} ${CMAKE_CURRENT_SOURCE_DIR}/benchcount.c
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/benchcount.c VERBATIM)
add_custom_target(benchcount ALL DEPENDS ${BF_BENCHCOUNT})

add_test(NAME step_instruction_budget
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-bench.sh $<TARGET_FILE:bench> ${BF_BENCHCOUNT} ${BF_STEP_BUDGET}
                 ${BF_FULL_STEP_BUDGET} ${BF_PARSE_BUDGET})
set_tests_properties(step_instruction_budget PROPERTIES LABELS "target" TIMEOUT 120)

# --- allocation-free by construction: the link must fail when the heap is pulled in ---------
set(BF_HEAP_GUARD_DIR ${PROJECT_SOURCE_DIR}/tests/target/heap_guard)
set(BF_HEAP_GUARD_MSG_malloc "FORBIDDEN: C heap")
set(BF_HEAP_GUARD_MSG_new "FORBIDDEN: global operator new")
foreach(probe malloc new)
  add_executable(heap_probe_${probe} EXCLUDE_FROM_ALL ${BF_HEAP_GUARD_DIR}/uses_${probe}.cpp)
  target_link_libraries(heap_probe_${probe} PRIVATE bf_board_qemu)
  target_link_options(heap_probe_${probe} PRIVATE ${BF_NANO})
  bf_mcu_image(heap_probe_${probe} MEMORY mem_mps2_an500.ld)
  add_test(NAME heap_guard_rejects_${probe}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target heap_probe_${probe})
  # The build must fail, and for the right reason (not, say, an undefined symbol).
  set_tests_properties(heap_guard_rejects_${probe} PROPERTIES LABELS "target"
                       PASS_REGULAR_EXPRESSION "${BF_HEAP_GUARD_MSG_${probe}}")
  # Control: the same objects link once the opt-out is given, so the ASSERT is the only obstacle.
  add_executable(heap_probe_${probe}_allowed EXCLUDE_FROM_ALL ${BF_HEAP_GUARD_DIR}/uses_${probe}.cpp)
  target_link_libraries(heap_probe_${probe}_allowed PRIVATE bf_board_qemu)
  target_link_options(heap_probe_${probe}_allowed PRIVATE ${BF_NANO})
  bf_mcu_image(heap_probe_${probe}_allowed MEMORY mem_mps2_an500.ld HEAP)
  add_test(NAME heap_guard_opt_out_links_${probe}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target heap_probe_${probe}_allowed)
  set_tests_properties(heap_guard_opt_out_links_${probe} PROPERTIES LABELS "target")
endforeach()

# --- RSI over the emulated LAN9118 (run-rsi-lan9118.sh; needs the host's beltforce CLI) ------
add_executable(rsi_node ${CMAKE_CURRENT_SOURCE_DIR}/rsi_node_main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/lan9118.cpp)
target_link_libraries(rsi_node PRIVATE bf_firmware bf_board_qemu)
target_link_options(rsi_node PRIVATE ${BF_NANO})
bf_firmware_flags(rsi_node)
bf_mcu_image(rsi_node MEMORY mem_mps2_an500.ld)

# --- CAN over the emulated LAN9118 (CAN tunnel in UDP; docs/emulated-mcu.md) -----------------
# The board's CAN port (board_net.*) and an echo image proving it against the host's tools.
add_library(bf_board_net_qemu STATIC ${CMAKE_CURRENT_SOURCE_DIR}/board_net.cpp ${CMAKE_CURRENT_SOURCE_DIR}/lan9118.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/board_time.cpp ${CMAKE_CURRENT_SOURCE_DIR}/semihost_file.cpp)
target_link_libraries(bf_board_net_qemu PUBLIC bf_firmware bf_cortex_m)
bf_firmware_flags(bf_board_net_qemu)
add_executable(can_echo ${CMAKE_CURRENT_SOURCE_DIR}/can_echo_main.cpp)
target_link_libraries(can_echo PRIVATE bf_board_net_qemu bf_firmware bf_board_qemu)
target_link_options(can_echo PRIVATE ${BF_NANO})
bf_firmware_flags(can_echo)
bf_mcu_image(can_echo MEMORY mem_mps2_an500.ld)
# label emulated-mcu: QEMU + the host's beltforce (can-bridge, can-ping); skipped (77) without it.
set(BF_BELTFORCE ${PROJECT_SOURCE_DIR}/build/host/bin/beltforce CACHE FILEPATH
    "host beltforce CLI for the emulated-mcu tests (build the host preset first)")
add_test(NAME can_tunnel_echo
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-can-tunnel.sh $<TARGET_FILE:can_echo> ${BF_BELTFORCE})
set_tests_properties(can_tunnel_echo PROPERTIES LABELS "emulated-mcu" TIMEOUT 120 SKIP_RETURN_CODE 77)
# The ATI driver against the host's NETCANOEM emulator through the tunnel (run-can-tunnel-ati.sh).
add_executable(ati_node ${CMAKE_CURRENT_SOURCE_DIR}/ati_node_main.cpp)
target_link_libraries(ati_node PRIVATE bf_board_net_qemu bf_firmware bf_board_qemu)
target_link_options(ati_node PRIVATE ${BF_NANO})
bf_firmware_flags(ati_node)
bf_mcu_image(ati_node MEMORY mem_mps2_an500.ld)
add_test(NAME can_tunnel_ati
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-can-tunnel-ati.sh $<TARGET_FILE:ati_node> ${BF_BELTFORCE})
set_tests_properties(can_tunnel_ati PROPERTIES LABELS "emulated-mcu" TIMEOUT 120 SKIP_RETURN_CODE 77)

# --- the flash store in a host file (semihosting): a save survives a restart ------------------
add_executable(store_node ${CMAKE_CURRENT_SOURCE_DIR}/store_node_main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/semihost_file.cpp)
target_link_libraries(store_node PRIVATE bf_firmware bf_board_qemu)
target_link_options(store_node PRIVATE ${BF_NANO})
bf_firmware_flags(store_node)
bf_mcu_image(store_node MEMORY mem_mps2_an500.ld)
add_test(NAME flash_store_restart COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-flash-store.sh $<TARGET_FILE:store_node>)
set_tests_properties(flash_store_restart PROPERTIES LABELS "emulated-mcu" TIMEOUT 120 SKIP_RETURN_CODE 77)

# The firmware's CANopen node on the tunnel + flash file: `beltforce param --can udp:` against the
# board, a save surviving a restart (run-can-param.sh). Until the runtime's QEMU image replaces it.
add_executable(param_node ${CMAKE_CURRENT_SOURCE_DIR}/param_node_main.cpp)
target_link_libraries(param_node PRIVATE bf_board_net_qemu bf_firmware bf_board_qemu)
target_link_options(param_node PRIVATE ${BF_NANO})
bf_firmware_flags(param_node)
bf_mcu_image(param_node MEMORY mem_mps2_an500.ld)
add_test(NAME can_tunnel_param COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-can-param.sh $<TARGET_FILE:param_node> ${BF_BELTFORCE})
set_tests_properties(can_tunnel_param PROPERTIES LABELS "emulated-mcu" TIMEOUT 120 SKIP_RETURN_CODE 77)

# The emulated MCU product: the NUCLEO image's composition (runtime::McuCell) on the tunnel, the
# LAN9118's UDP, the flash file, SysTick and a stand-in watchdog, against the host's cell: robot
# emulator, ATI emulator with a contact model, PLC (run-cell-node.sh, docs/emulated-mcu.md).
add_executable(cell_node ${CMAKE_CURRENT_SOURCE_DIR}/cell_node_main.cpp)
target_link_libraries(cell_node PRIVATE bf_board_net_qemu bf_firmware bf_board_qemu)
target_link_options(cell_node PRIVATE ${BF_NANO})
bf_firmware_flags(cell_node)
bf_mcu_image(cell_node MEMORY mem_mps2_an500.ld)

# The update over CAN (docs/firmware-update.md): the bootloader, and the product image built to
# run behind it from slot A. run-update.sh seals the app, flashes it into the flash file as SWD
# would, and updates it over the emulated CAN with `beltforce flash` (ctests update_*).
add_executable(boot ${CMAKE_CURRENT_SOURCE_DIR}/boot_main.cpp)
target_link_libraries(boot PRIVATE bf_board_net_qemu bf_firmware bf_board_qemu)
target_link_options(boot PRIVATE ${BF_NANO})
bf_firmware_flags(boot)
bf_mcu_boot_image(boot MEMORY mem_mps2_an500_boot.ld)
add_executable(cell_node_app ${CMAKE_CURRENT_SOURCE_DIR}/cell_node_main.cpp)
target_link_libraries(cell_node_app PRIVATE bf_board_net_qemu bf_firmware bf_board_qemu)
target_link_options(cell_node_app PRIVATE ${BF_NANO})
bf_firmware_flags(cell_node_app)
bf_mcu_app_image(cell_node_app MEMORY mem_mps2_an500_app.ld TARGET 0x4D325000 LOAD 0x00020400)
foreach(mode update refused powercut)
  add_test(NAME update_${mode}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-update.sh $<TARGET_FILE:boot> $<TARGET_FILE_DIR:cell_node_app>/cell_node_app.bin
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}-next ${BF_BELTFORCE} ${mode})
  set_tests_properties(update_${mode} PROPERTIES LABELS "emulated-mcu;update" TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
foreach(mode force save silent faults)
  add_test(NAME cell_node_${mode}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-cell-node.sh $<TARGET_FILE:cell_node> ${BF_BELTFORCE} ${mode})
  set_tests_properties(cell_node_${mode} PROPERTIES LABELS "emulated-mcu" TIMEOUT 180 SKIP_RETURN_CODE 77)
endforeach()
