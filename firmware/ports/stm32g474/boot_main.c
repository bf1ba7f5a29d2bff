/* The STM32G474 bootloader: clocks, the IWDG, FDCAN1 on the UDS ids, then the port's loop
 * (boot_port.h) until it boots a slot or resets.
 *
 * Only FDCAN1_IT0 runs as an interrupt (RX FIFO 0 into the driver's ring: a 2 KiB
 * TransferData arrives as ~293 back-to-back frames, more than the 3-deep FIFO holds between
 * two loop passes). Everything else, the boot core and its ~6 KiB of state included, runs in
 * the loop on boot_main's stack in CCM SRAM. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "board.h"
#include "boot_main.h"
#include "boot_port.h"
#include "fdcan.h"

#define CAN_BITRATE 1000000UL
#define CAN_SAMPLE_POINT_PERMILLE 800U
#define FLASH_BUSY_POLLS 8000000UL  /* > 40 ms of SR reads at 170 MHz: a page erase is ~22 ms */
#define TX_DRAIN_POLLS 1700000UL    /* ~10 ms: the last answer leaves before the reset */
#define IRQ_PRIO_CAN 1U

/* The state the ISR shares with the loop: the bootloader's only mutable global. */
typedef struct {
    hdc_fdcan can;
} hdc_g4_boot_isr_shared;

static hdc_g4_boot_isr_shared g4_boot_isr;

void hdc_g4_boot_fdcan1_it0_handler(void)
{
    hdc_fdcan_isr(&g4_boot_isr.can);
}

/* The last frames (an ECUReset's answer) on the bus before the reset; bounded (bus-off). */
static void drain_tx(void)
{
    uint32_t n;
    for (n = 0U; (n < TX_DRAIN_POLLS) &&
                 (hdc_fdcan_tx_free(&g4_boot_isr.can) < (uint32_t)HDC_FDCAN_TX_BUFFERS); ++n) {
    }
}

void hdc_g4_boot_main(bool programming)
{
    hdc_g4_boot boot; /* ~6 KiB, on the CCM SRAM stack */
    hdc_g4_boot_setup setup;
    hdc_fdcan_config can_cfg;

    (void)hdc_g4_clock_init();
    hdc_g4_cycle_counter_init();
    if (!hdc_g4_watchdog_start((uint32_t)HDC_G4_BOOT_WATCHDOG_MS)) {
        hdc_g4_default_handler();
    }
    hdc_g4_can_board_init();
    setup.rng_regs = hdc_g4_rng_board_init() ? hdc_g4_rng_block() : NULL;
    hdc_g4_device_uid(setup.uid);
    if (hdc_fdcan_timing_for(HDC_G4_FDCAN_KERNEL_HZ, CAN_BITRATE, CAN_SAMPLE_POINT_PERMILLE,
                             &can_cfg.timing) != HDC_FDCAN_OK) {
        hdc_g4_default_handler();
    }
    can_cfg.std_ids = hdc_g4_boot_rx_ids(&can_cfg.std_id_count);
    can_cfg.disable_retransmission = false;
    if (hdc_fdcan_init(&g4_boot_isr.can, hdc_g4_fdcan1(), hdc_g4_fdcan1_ram(), &can_cfg) !=
        HDC_FDCAN_OK) {
        hdc_g4_default_handler();
    }
    setup.can = &g4_boot_isr.can;
    setup.flash_regs = hdc_g4_flash_regs_block();
    setup.flash_array = hdc_g4_flash_array();
    setup.flash_poll_limit = FLASH_BUSY_POLLS;
    setup.backup.tamp = hdc_g4_tamp_block();
    setup.backup.pwr = hdc_g4_pwr_block();
    setup.backup.rcc = hdc_g4_rcc_block();
    setup.programming = programming;
    if (!hdc_g4_boot_start(&boot, &setup)) {
        hdc_g4_default_handler(); /* the flash does not fit the map: nothing can work */
    }
    hdc_g4_irq_enable(HDC_G4_IRQ_FDCAN1_IT0, IRQ_PRIO_CAN);
    for (;;) {
        const hdc_g4_boot_action action = hdc_g4_boot_pass(&boot);
        hdc_g4_watchdog_feed();
        if (action == HDC_G4_BOOT_JUMP) {
            (void)hdc_g4_boot_leave_for_slot(&boot);
            drain_tx();
            hdc_g4_system_reset();
        } else if (action == HDC_G4_BOOT_RESET) {
            drain_tx();
            hdc_g4_system_reset();
        } else {
            /* keep serving */
        }
    }
}
