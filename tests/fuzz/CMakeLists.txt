# libFuzzer targets (preset "fuzz": clang-14, ASan + UBSan, -fsanitize=fuzzer): the inputs that
# cross a trust boundary into the portable core. Each fuzz_<name>.cpp states its invariants;
# corpus/<name>/ holds its seeds (and what runs found worth keeping), <name>.dict its tokens.
# scripts/fuzz.sh runs them; scripts/test-all.sh replays the corpora and runs each briefly.
# The host-tools readers that take files and user text, built here with clang (the fuzz preset
# has no BF_HOST, so no bf_host): only their own sources, with the same include root as bf_host.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
add_library(bf_fuzz_host STATIC
  ${PROJECT_SOURCE_DIR}/host-tools/lib/calib/calib_csv.cpp
  ${PROJECT_SOURCE_DIR}/host-tools/lib/cell_sim/scenario.cpp
  ${PROJECT_SOURCE_DIR}/host-tools/lib/params/param_text.cpp
  ${PROJECT_SOURCE_DIR}/host-tools/lib/text/key_value.cpp)
target_include_directories(bf_fuzz_host PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(bf_fuzz_host PUBLIC bf_params Eigen3::Eigen)
bf_host_flags(bf_fuzz_host)

# Each target links the one library it fuzzes (and what that links), not the bf_firmware aggregate.
set(BF_FUZZ_LIB_rsi_parser bf_rsi)
set(BF_FUZZ_LIB_rsi_link bf_rsi)
set(BF_FUZZ_LIB_udp_stack bf_net)
set(BF_FUZZ_LIB_can_tunnel bf_net)
set(BF_FUZZ_LIB_param_record bf_params)
set(BF_FUZZ_LIB_param_node bf_params)
set(BF_FUZZ_LIB_ati_driver bf_sensing)
set(BF_FUZZ_LIB_calib_csv bf_fuzz_host)
set(BF_FUZZ_LIB_scenario bf_fuzz_host)
set(BF_FUZZ_LIB_param_value bf_fuzz_host)
foreach(t rsi_parser rsi_link udp_stack can_tunnel param_record param_node ati_driver calib_csv scenario param_value)
  add_executable(fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE ${BF_FUZZ_LIB_${t}})
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
# The seeds only the product's encoders can make (records with CRCs, frames with checksums).
add_executable(fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE bf_net bf_params bf_rsi bf_sensing)
