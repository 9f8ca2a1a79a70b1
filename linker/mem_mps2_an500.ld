/* QEMU mps2-an500 (Cortex-M7 FPGA image AN500): ZBT SSRAM1 at 0x0 (4 MiB, used as "flash"),
   SSRAM2/3 at 0x20000000 (4 MiB). Clipped to STM32H743-like sizes (2 MiB flash, 128 KiB DTCM)
   so an image that would not fit the real part fails here too. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 2048K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
INCLUDE sections.ld
