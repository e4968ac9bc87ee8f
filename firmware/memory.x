/* QEMU mps2-an386 (ARM's AN386 FPGA image for the MPS2 board: Cortex-M4 with FPU), as QEMU 7.2
 * maps it (`info mtree` in its monitor):
 *   0x00000000 - 0x003fffff  ZBT SSRAM1, 4 MiB: code, where the vector table is fetched at reset
 *                            (mirrored at 0x00400000)
 *   0x01000000 - 0x01003fff  block RAM, 16 KiB (mirrored up to 0x0100ffff)
 *   0x20000000 - 0x203fffff  ZBT SSRAM2/3, 4 MiB: data (mirrored at 0x20400000)
 *   0x21000000 - 0x21ffffff  16 MiB RAM
 * SSRAM1 plays the part of flash and SSRAM2/3 that of RAM. The budgets the firmware is held to
 * (flash < 64 KiB, RAM < 8 KiB with the stack) are checked by scripts/firmware.sh on the ELF,
 * not here: the regions are the board's real sizes. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
