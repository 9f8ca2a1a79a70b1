# The ATI sensing path beyond the unit suites:
#   ctest sim_sensor_virtual*: `beltforce sim sensor --virtual` runs the firmware driver against the
#     emulator in virtual time; it exits non-zero when the conversion differs from double by more
#     than 1.5 LSB or a fault latched that was not injected (label "unit").
#   bin/ati_sensing_bench: per-sample host cost (Google Benchmark; release preset), prints figures.
add_test(NAME sim_sensor_virtual COMMAND beltforce sim sensor --virtual --duration 1 --load 5,-3,-20,0.1,0.05,0.01)
add_test(NAME sim_sensor_virtual_250k COMMAND beltforce sim sensor --virtual --duration 1 --baud-code 7 --rate 800 --fw 3.6)
add_test(NAME sim_sensor_virtual_swapped COMMAND beltforce sim sensor --virtual --duration 1 --inject swap:5)
set_tests_properties(sim_sensor_virtual sim_sensor_virtual_250k sim_sensor_virtual_swapped PROPERTIES LABELS "unit")
set_tests_properties(sim_sensor_virtual_swapped PROPERTIES PASS_REGULAR_EXPRESSION "105 sensor_frame_order x5; latched: 0")

if(BF_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_executable(ati_sensing_bench ati_sensing_bench.cpp)
  target_link_libraries(ati_sensing_bench PRIVATE bf_host benchmark::benchmark)
  bf_host_flags(ati_sensing_bench)
endif()
