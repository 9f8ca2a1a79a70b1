# libFuzzer targets (preset "fuzz": clang-14, ASan + UBSan, -fsanitize=fuzzer): the inputs that
# cross a trust boundary into the portable core. Each fuzz_<name>.cpp states its invariants;
# corpus/<name>/ holds its seeds (and what runs found worth keeping), <name>.dict its tokens.
# scripts/fuzz.sh runs them; scripts/test-all.sh replays the corpora and runs each briefly.
foreach(t rsi_parser udp_stack can_tunnel param_record)
  add_executable(fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE bf_firmware)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
# The seeds only the product's encoders can make (records with CRCs, frames with checksums).
add_executable(fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE bf_firmware)
