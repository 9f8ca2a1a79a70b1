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
