# bin/ati_sensing_bench: per-sample cost of the sensing path on the host (Google Benchmark;
# release preset): gage -> wrench conversion, six-axis biquad, one whole SG answer through the
# driver core, and the start-up calibration conversion. Prints figures; asserts nothing.
if(BF_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(ati_sensing_bench ati_sensing_bench.cpp)
  target_link_libraries(ati_sensing_bench PRIVATE bf_host benchmark::benchmark)
  bf_host_flags(ati_sensing_bench)
endif()
