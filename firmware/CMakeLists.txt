# The portable core. Sources are collected per module folder; *_test.cpp files are the
# unit tests beside the code (built by tests/ on the host and by the qemu board on target).
file(GLOB_RECURSE BF_FIRMWARE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER BF_FIRMWARE_SOURCES EXCLUDE REGEX "_test\\.cpp$")
add_library(bf_firmware STATIC ${BF_FIRMWARE_SOURCES})
target_include_directories(bf_firmware PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_features(bf_firmware PUBLIC cxx_std_20)
bf_firmware_flags(bf_firmware)

file(GLOB_RECURSE BF_FIRMWARE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
set(BF_FIRMWARE_TESTS ${BF_FIRMWARE_TESTS} CACHE INTERNAL "firmware unit tests beside the code")
