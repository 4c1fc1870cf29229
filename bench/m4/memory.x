/* QEMU's mps2-an386 (ARM's AN386 FPGA image for the MPS2 board, a Cortex-M4 with FPU):
   4 MiB of SSRAM1 at 0x0 (the "flash": the image is loaded there) and 4 MiB of SSRAM2/3 at
   0x20000000. A real board puts its own flash and RAM here (docs/firmware.md). */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
