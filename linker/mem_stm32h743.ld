/* STM32H743ZI (RM0433 §2.3.2 memory map): flash bank 1+2 at 0x08000000 (2 MiB, 16 sectors of
   128 KiB), DTCM at 0x20000000 (128 KiB, zero wait state, not reachable by the Ethernet DMA),
   AXI SRAM at 0x24000000 (512 KiB), SRAM1..3 in D2 at 0x30000000 (288 KiB; the Ethernet DMA
   descriptors and buffers live in SRAM3 at 0x30040000 under a non-cacheable MPU region).
   The last two flash sectors (bank 2, sectors 6 and 7 at 0x081C0000) are the parameter store
   and are kept out of FLASH here. Budgets (flash <= 128 KiB, RAM <= 64 KiB) are checked by
   boards/nucleo-h743zi/size-report.sh, not by these lengths. */
MEMORY
{
  FLASH   (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K - 256K
  RAM     (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  AXISRAM (rw)  : ORIGIN = 0x24000000, LENGTH = 512K
  ETHRAM  (rw)  : ORIGIN = 0x30040000, LENGTH = 32K
}
INCLUDE sections.ld
SECTIONS
{
  /* Ethernet DMA descriptors and frame buffers: D2 SRAM3, non-cacheable (MPU region 0). */
  .eth_dma (NOLOAD) : ALIGN(32) { _seth_dma = .; *(.eth_dma .eth_dma.*) . = ALIGN(32); _eeth_dma = .; } > ETHRAM
}
