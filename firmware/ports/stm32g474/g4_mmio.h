/* Register access of the STM32G474 drivers (fdcan.c, g4_flash.c).
 *
 * On the target a register access is a plain volatile load or store. For the host tests the
 * drivers are built with HDC_G4_FAKE_BUS=1: every register access then goes through two
 * functions that the test harness (tests/stm32/fake_g4.c) implements, so the harness plays
 * the hardware on each access: write-1-to-clear flags, the INIT/CCE handshake, FIFO indices
 * that move when the driver acknowledges, a flash that programs only erased double words.
 * Message RAM is ordinary RAM on the part too, so it is accessed directly either way. */
#ifndef HDC_G4_MMIO_H
#define HDC_G4_MMIO_H

#include <stdint.h>

#if defined(HDC_G4_FAKE_BUS) && HDC_G4_FAKE_BUS
uint32_t hdc_g4_bus_read(const volatile uint32_t *reg);
void hdc_g4_bus_write(volatile uint32_t *reg, uint32_t value);
#define HDC_G4_RD(reg) hdc_g4_bus_read(&(reg))
#define HDC_G4_WR(reg, value) hdc_g4_bus_write(&(reg), (value))
#else
#define HDC_G4_RD(reg) (reg)
#define HDC_G4_WR(reg, value) ((reg) = (value))
#endif

/* The compiler must not move ordinary memory accesses across this point (a ring index
 * published by an ISR and the slot it guards). A single Cortex-M4 core needs no DMB for
 * that; the FDCAN's message RAM is device memory, ordered with the register accesses. */
#define HDC_G4_COMPILER_BARRIER() __asm__ volatile("" ::: "memory")

#endif
