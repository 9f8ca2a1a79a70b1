# The build enforces the layers (docs/layers.md, cmake/Layers.cmake): each probe compiles
# probe.cpp, including one header, with one layer library's usage requirements. Allowed arrows
# must compile; forbidden ones must fail with the header not found (not for any other reason).
# The probes are EXCLUDE_FROM_ALL targets the tests build (ctest label "layers").
set(BF_LAYER_PROBES
  # name                 lib         header                                  expect
  "fixed_self            bf_fixed    firmware/fixed/fixed.hpp                ok"
  "params_app            bf_params   firmware/app/cell_status.hpp            ok"
  "app_rsi               bf_app      firmware/rsi/rsi_link.hpp               ok"
  "sensing_hal           bf_sensing  hal/can.hpp                             ok"
  "fixed_app             bf_fixed    firmware/app/cell_config.hpp            fail"
  "app_params            bf_app      firmware/params/param_table.hpp         fail"
  "control_sensing       bf_control  firmware/sensing/frames.hpp             fail"
  "rsi_hal_impl          bf_rsi      hal/virtual/virtual_datagram.hpp        fail"
  "canopen_repo_root     bf_canopen  tests/layers/probe.cpp                  fail")
foreach(p ${BF_LAYER_PROBES})
  string(REGEX REPLACE " +" ";" p "${p}")
  list(GET p 0 name)
  list(GET p 1 lib)
  list(GET p 2 header)
  list(GET p 3 expect)
  set(tgt layer_probe_${name})
  add_library(${tgt} OBJECT EXCLUDE_FROM_ALL ${CMAKE_CURRENT_SOURCE_DIR}/probe.cpp)
  target_link_libraries(${tgt} PRIVATE ${lib})
  target_compile_definitions(${tgt} PRIVATE "BF_PROBE_HEADER=\"${header}\"")
  bf_firmware_flags(${tgt})
  add_test(NAME layers_${name}_${expect}
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target ${tgt})
  # one build at a time in this tree
  set_tests_properties(layers_${name}_${expect} PROPERTIES LABELS "layers" RESOURCE_LOCK build_tree)
  if(expect STREQUAL "fail")
    string(REPLACE "." "\\." h "${header}")
    set_tests_properties(layers_${name}_${expect} PROPERTIES
      PASS_REGULAR_EXPRESSION "${h}: No such file or directory|'${h}' file not found")
  endif()
endforeach()
