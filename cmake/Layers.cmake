# Layers the build enforces (docs/layers.md). No library of the portable core has the repo root on
# its include path. Each gets an include root of its own in the build tree,
#   ${CMAKE_BINARY_DIR}/layers/<lib>/firmware/<folder>  ->  symlink to the source folder,
# so "#include "firmware/<folder>/x.hpp"" keeps its spelling but resolves only for a target that
# links <folder>'s library: an include against the arrows fails to compile ("No such file").
set(BF_LAYERS_DIR ${CMAKE_BINARY_DIR}/layers)

# bf_layer_root(<lib> <relative path> <source dir>): the include root of <lib>, exposing <source dir>
# as <relative path> under it. Sets BF_LAYER_ROOT in the caller.
function(bf_layer_root lib rel src)
  set(root ${BF_LAYERS_DIR}/${lib})
  get_filename_component(parent ${root}/${rel} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  file(CREATE_LINK ${src} ${root}/${rel} SYMBOLIC)
  set(BF_LAYER_ROOT ${root} PARENT_SCOPE)
endfunction()

# bf_layer(<folder> [DEPS <lib>...]): bf_<folder> from firmware/<folder>/*.cpp (tests excluded):
# a STATIC library, or an INTERFACE one when the folder has headers only. DEPS are the layers its
# headers and sources may include (PUBLIC: a header of this layer includes theirs).
function(bf_layer folder)
  cmake_parse_arguments(A "" "" "DEPS" ${ARGN})
  set(lib bf_${folder})
  set(dir ${PROJECT_SOURCE_DIR}/firmware/${folder})
  bf_layer_root(${lib} firmware/${folder} ${dir})
  file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "_test\\.cpp$")
  if(srcs)
    add_library(${lib} STATIC ${srcs})
    target_include_directories(${lib} PUBLIC ${BF_LAYER_ROOT})
    target_link_libraries(${lib} PUBLIC ${A_DEPS})
    target_compile_features(${lib} PUBLIC cxx_std_20)
    bf_firmware_flags(${lib})
  else()
    add_library(${lib} INTERFACE)
    target_include_directories(${lib} INTERFACE ${BF_LAYER_ROOT})
    target_link_libraries(${lib} INTERFACE ${A_DEPS})
    target_compile_features(${lib} INTERFACE cxx_std_20)
  endif()
  set_property(GLOBAL APPEND PROPERTY BF_LAYER_FOLDERS ${folder})
endfunction()
