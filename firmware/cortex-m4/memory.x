/* QEMU mps2-an386 (AN386, Cortex-M4): 4 MiB ZBT SSRAM1 at 0x0000_0000 holds code and the
   vector table; 4 MiB ZBT SSRAM2/3 at 0x2000_0000 is data. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
