/* QEMU's mps2-an386 (Arm MPS2 with the AN386 FPGA image, Cortex-M4F): code runs from ZBT SSRAM1
   at 0x00000000 (4 MiB) and data lives in ZBT SSRAM2/3 at 0x20000000 (4 MiB); the vector table
   is read at address 0 (qemu hw/arm/mps2.c, the AN385/AN386 memory map). cortex-m-rt's link.x
   puts .text and .rodata in FLASH, .data and .bss at the bottom of RAM and the stack at its
   top, growing down. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
