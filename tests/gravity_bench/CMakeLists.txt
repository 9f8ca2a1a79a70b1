# bin/gravity_bench: cost of the contact-force perception on the host (Google Benchmark; release
# preset): fixed-point sincos, the KUKA rotation, one full compensation (eqs. 1-3, per RSI cycle),
# and a 20-pose identification (host, Eigen). Prints figures; asserts nothing.
if(BF_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(gravity_bench gravity_bench.cpp)
  target_link_libraries(gravity_bench PRIVATE bf_host benchmark::benchmark)
  bf_host_flags(gravity_bench)
endif()
