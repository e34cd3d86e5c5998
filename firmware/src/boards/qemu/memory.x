/* QEMU mps2-an386 (Cortex-M4, the AN385 memory map). QEMU loads the ELF into ZBT SSRAM1 at
 * address 0 and boots from the vector table there; ZBT SSRAM2&3 are the RAM. Both are plain RAM
 * to QEMU, 4 MiB each (qemu/hw/arm/mps2.c). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
