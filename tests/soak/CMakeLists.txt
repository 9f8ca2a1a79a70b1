# bin/soak: the seeded fault-injection soak of the whole cell (docs/soak.md). One cell runtime
# (firmware/runtime/cell_runtime.hpp) on the virtual HAL in lockstep with the ATI emulator, the KUKA
# emulator and a PLC on the CAN bus; random, overlapping faults; invariants checked every cycle.
# Its exit code is the verdict (0: no violation, and with --require-coverage every fault kind
# injected and every expected reaction seen).
#   ctest soak_short (label soak): 30,000 cycles (2 simulated minutes), in every host preset;
#   soak_short_learning the same with control.pass_learning on (invariants; its coverage is seed 1's
#   of another trajectory, so it is not required).
#   by hand: build/release-soak/bin/soak --cycles 1000000 --seed 1   (docs/soak.md has the figures)
add_executable(soak soak.cpp)
target_link_libraries(soak PRIVATE bf_host)
target_compile_definitions(soak PRIVATE BF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
bf_host_flags(soak)
add_test(NAME soak_short COMMAND soak --cycles 30000 --seed 1 --require-coverage)
set_tests_properties(soak_short PROPERTIES LABELS "soak" TIMEOUT 300)
add_test(NAME soak_short_learning COMMAND soak --cycles 30000 --seed 1 --pass-learning)
set_tests_properties(soak_short_learning PROPERTIES LABELS "soak" TIMEOUT 300)
