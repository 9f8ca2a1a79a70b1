// One include, named by the build (BF_PROBE_HEADER), compiled with one layer library's include
// roots: tests/layers/CMakeLists.txt says which must compile and which must fail.
#include BF_PROBE_HEADER

int bf_layer_probe() { return 0; }
