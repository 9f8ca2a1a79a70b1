# boards/linux-rt: beltforced, the daemon running the firmware on a PREEMPT_RT Linux box.
file(GLOB BF_LINUXRT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(BF_LINUXRT_SOURCES)
  add_executable(beltforced ${BF_LINUXRT_SOURCES})
  target_link_libraries(beltforced PRIVATE bf_host)
  bf_host_flags(beltforced)
endif()
