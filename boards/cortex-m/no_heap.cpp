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

// With -fno-exceptions, libstdc++'s range checks (string_view::substr, array::at, ...) end in
// std::__throw_*(), whose library versions call abort(); newlib's abort() raises SIGABRT through
// signal(), which allocates its handler table with malloc. Found by the heap ASSERT on the
// first nucleo link (rsi_parser's string_view::substr). Replacements: a failed range check is a
// bug, and it traps (HardFault -> the board's fault handler; the watchdog resets a production
// board) without touching the heap.
namespace std {
[[noreturn]] void __throw_bad_alloc() { __builtin_trap(); }
[[noreturn]] void __throw_bad_array_new_length() { __builtin_trap(); }
[[noreturn]] void __throw_length_error(const char*) { __builtin_trap(); }
[[noreturn]] void __throw_logic_error(const char*) { __builtin_trap(); }
[[noreturn]] void __throw_invalid_argument(const char*) { __builtin_trap(); }
[[noreturn]] void __throw_out_of_range(const char*) { __builtin_trap(); }
[[noreturn]] void __throw_out_of_range_fmt(const char*, ...) { __builtin_trap(); }
[[noreturn]] void __throw_bad_function_call() { __builtin_trap(); }
}  // namespace std
extern "C" [[noreturn]] void abort() { __builtin_trap(); }
