/* Output sections shared by every Cortex-M7 image. A memory file (mem_*.ld) defines the
   regions FLASH and RAM (and optionally AXISRAM) and then INCLUDEs this file.
   Symbols for startup (boards/cortex-m/startup.cpp): _sidata/_sdata/_edata, _sbss/_ebss, _estack. */
ENTRY(Reset_Handler)
_stack_size = DEFINED(__stack_size__) ? __stack_size__ : 8K;

SECTIONS
{
  /* VTOR needs the table aligned to its size rounded up to a power of two: 1 KiB covers the
     16 core + 150 STM32H743 IRQ vectors (664 bytes). */
  .isr_vector : ALIGN(1024) { KEEP(*(.isr_vector)) KEEP(*(.isr_vector.irq)) } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.* .gnu.linkonce.t.*)
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
    KEEP(*(.init)) KEEP(*(.fini))
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array*)) PROVIDE_HIDDEN(__preinit_array_end = .); } > FLASH
  .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*)) PROVIDE_HIDDEN(__init_array_end = .); } > FLASH
  .fini_array : { KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array*)) } > FLASH

  _sidata = LOADADDR(.data);
  .data : ALIGN(4) { _sdata = .; *(.data .data.*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH

  .bss (NOLOAD) : ALIGN(4) { _sbss = .; *(.bss .bss.* COMMON) . = ALIGN(4); _ebss = .; } > RAM

  .stack (NOLOAD) : ALIGN(8) { . = . + _stack_size; _estack = .; } > RAM

  /* No heap region here: nothing provides 'end'/'_end'/__heap_start, so _sbrk cannot link.
     Test images add one in their memory file (mem_mps2_an500_test.ld). */
  /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) *(.ARM.attributes.discard) }
}

/* Allocation-free by construction, checked by the linker after archive resolution: the link
   fails if anything pulled in the C heap or global operator new (Cortex-M: size_t = unsigned int,
   hence _Znwj/_Znaj). A test image that really needs a heap (CppUTest's registry and leak
   detector) links with -Wl,--defsym=__ALLOW_HEAP__=1. tests/target/heap_guard checks these fire. */
ASSERT(DEFINED(__ALLOW_HEAP__) || !DEFINED(malloc) && !DEFINED(_malloc_r) && !DEFINED(calloc) && !DEFINED(_calloc_r) && !DEFINED(realloc) && !DEFINED(_realloc_r) && !DEFINED(free) && !DEFINED(_free_r),
       "FORBIDDEN: C heap (malloc/free) linked into allocation-free firmware")
ASSERT(DEFINED(__ALLOW_HEAP__) || !DEFINED(_Znwj) && !DEFINED(_Znaj) && !DEFINED(_ZnwjRKSt9nothrow_t) && !DEFINED(_ZnajRKSt9nothrow_t) && !DEFINED(_ZnwjSt11align_val_t) && !DEFINED(_ZnajSt11align_val_t),
       "FORBIDDEN: global operator new linked into allocation-free firmware")
