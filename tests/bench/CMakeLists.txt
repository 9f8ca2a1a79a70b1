# Google Benchmark programs, built only with BF_BENCHMARKS=ON (the release preset, -O2).
# controller_bench links fuzzylite (GPL) as the comparison: a bench program, never shipped.
if(NOT BF_BENCHMARKS)
  return()
endif()
find_package(benchmark REQUIRED)
find_library(FUZZYLITE_LIB fuzzylite REQUIRED)
add_executable(controller_bench controller_bench.cpp)
target_link_libraries(controller_bench PRIVATE bf_host benchmark::benchmark ${FUZZYLITE_LIB})
bf_host_flags(controller_bench)
# Registered so CI runs it once briefly (it prints figures; nothing asserts on timing).
add_test(NAME controller_bench COMMAND controller_bench --benchmark_min_time=0.05)
set_tests_properties(controller_bench PROPERTIES LABELS "bench")
