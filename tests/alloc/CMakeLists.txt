# Allocation count: 100,000 full controller steps (FC1 + FC2 + PID + speed gain) under a counting
# malloc/new must allocate nothing; and beltforced's serving loop
# (beltforced_alloc_watch: defined in boards/linux-rt/CMakeLists.txt, run by the vcan suite). A standalone program (CppUTest's own leak detector replaces
# operator new too); its exit code is the verdict. Not under sanitizers: ASan owns malloc.
if(BF_SANITIZE)
  return()
endif()
add_executable(alloc_count alloc_count.cpp alloc_hook.cpp)
target_link_libraries(alloc_count PRIVATE bf_firmware)
target_include_directories(alloc_count PRIVATE ${PROJECT_SOURCE_DIR})
bf_host_flags(alloc_count)
add_test(NAME alloc_count COMMAND alloc_count)
set_tests_properties(alloc_count PROPERTIES LABELS "unit")

