// Linked into production images only (nucleo-h743zi, the benchmark image), never into test
// images (CppUTest brings its own operator new/delete).
// Any class with a virtual destructor emits a deleting destructor that references operator
// delete even when nothing is ever heap-allocated; libstdc++'s operator delete pulls in free()
// and with it malloc, which the linker ASSERTs in linker/sections.ld reject. These replacements
// trap instead: reaching one is a bug.
#include <cstddef>
#include <new>

void operator delete(void*) noexcept { __builtin_trap(); }
void operator delete(void*, std::size_t) noexcept { __builtin_trap(); }
void operator delete[](void*) noexcept { __builtin_trap(); }
void operator delete[](void*, std::size_t) noexcept { __builtin_trap(); }
