/* qemu-m0 on-device test and benchmark images (golden vectors: their tables alone exceed the budget; imuq-bench:
 * the application plus its measuring code): the whole nRF51822 (256 KB flash, 16 KB RAM), not the firmware's
 * 16 KB / 4 KB budget, which the product image (link.ld) keeps. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 256K
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 16K
}
STACK_SIZE = 2K;
INCLUDE common.ld
