# Compiler flags shared by all targets.
#   bf_firmware_flags(tgt): the portable-core rules: no exceptions, no RTTI, warnings are errors.
#   bf_host_flags(tgt):     host code (tools, tests): warnings on, exceptions allowed.
set(BF_SANITIZE "" CACHE STRING "Sanitizers for host builds, e.g. address,undefined")

function(bf_firmware_flags tgt)
  target_compile_options(${tgt} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics>
    -Wall -Wextra -Wconversion -Wshadow -Werror)
endfunction()

function(bf_host_flags tgt)
  target_compile_options(${tgt} PRIVATE -Wall -Wextra)
endfunction()

if(BF_SANITIZE)
  add_compile_options(-fsanitize=${BF_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${BF_SANITIZE})
endif()
