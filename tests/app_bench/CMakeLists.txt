# bin/cell_step_bench: ns per app::step in FORCE (one RSI cycle of the cell: supervision, dual fuzzy
# PID, speed gain, selection, belt->base rotation, POSCORR limits). Google Benchmark; release preset.
if(BF_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(cell_step_bench cell_step_bench.cpp)
  target_link_libraries(cell_step_bench PRIVATE bf_host benchmark::benchmark)
  bf_host_flags(cell_step_bench)
  add_test(NAME cell_step_bench COMMAND cell_step_bench --benchmark_min_time=0.05)
  set_tests_properties(cell_step_bench PROPERTIES LABELS "bench")
endif()
