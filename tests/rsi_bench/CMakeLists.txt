# bin/rsi_latency: RSI reply latency through the firmware path (RsiLink + limiter on a UDP socket)
# next to a bare UDP echo, real time at the robot's cycle, idle and with the other core loaded.
add_executable(rsi_latency rsi_latency.cpp)
target_link_libraries(rsi_latency PRIVATE bf_host)
bf_host_flags(rsi_latency)

# bin/rsi_codec_bench: parse / format / link ns per packet (Google Benchmark; release preset).
if(BF_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(rsi_codec_bench rsi_codec_bench.cpp)
  target_link_libraries(rsi_codec_bench PRIVATE bf_host benchmark::benchmark)
  bf_host_flags(rsi_codec_bench)
endif()

# Deterministic smoke test of the CLI: the robot emulator against the firmware's RsiLink in
# lockstep, correcting until the POSCORR envelope; must PASS (exit 0).
add_test(NAME rsi_sim_robot_lockstep COMMAND beltforce sim robot --lockstep --cycles 2000 --korr-z 0.01 --old-rsi)
set_tests_properties(rsi_sim_robot_lockstep PROPERTIES LABELS "unit" PASS_REGULAR_EXPRESSION "PASS")
if(BF_BENCHMARKS)
  # Once briefly so CI sees it run (prints figures; nothing asserts on timing).
  add_test(NAME rsi_codec_bench COMMAND rsi_codec_bench --benchmark_min_time=0.05)
  set_tests_properties(rsi_codec_bench PROPERTIES LABELS "bench")
endif()
