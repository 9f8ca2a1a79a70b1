/* Test images (CppUTest on target): same map, all 4 MiB of SSRAM2/3 as RAM, and a heap from
   the top of the stack to the end of RAM (CppUTest's test registry and leak detector need it;
   these images link with --defsym=__ALLOW_HEAP__=1). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4096K
}
INCLUDE sections.ld
_heap_start = _estack;
_heap_end = ORIGIN(RAM) + LENGTH(RAM);
