/* The STM32G474 drive application (linked for slot A or B, started by the bootloader):
 * board, FDCAN1, the drive application with its UDS, the control loop.
 *
 * Interrupts only move data: FDCAN1_IT0 empties RX FIFO 0 into the driver's ring, TIM6
 * counts joint-timer updates. The drive itself runs in the main loop (drive_port.c), which
 * busy-polls: a WFI would add up to a timer period of latency to a SYNC that lands between
 * the check and the sleep. Two watchdogs: the IWDG (LSI, 128 ms) is fed only when a control
 * cycle completed in order; the WWDG (PCLK1, a window around the joint period, wwdg.h) is
 * refreshed by the port's sequence monitor at the end of each cycle whose checkpoints came in
 * order, and tripped by it when they did not. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "board.h"
#include "drive_port.h"
#include "drive_uds.h"
#include "fdcan.h"
#include "g4_flash.h"
#include "startup.h"

/* The start of this image's slot (its header area): slot_a.ld / slot_b.ld; only its
 * address is used. */
extern const uint32_t __hdc_slot_start;

#ifndef HDC_G4_CYCLE_MASTER
#define HDC_G4_CYCLE_MASTER 0
#endif

#define CAN_BITRATE 1000000UL
#define CAN_SAMPLE_POINT_PERMILLE 800U
/* Longest main-loop pass without a completed cycle: a parameter SAVE erases two 2 KiB
 * pages (up to ~25 ms each, datasheet DS12288 tERASE) and programs ~1 KiB; 128 ms covers
 * it with margin, and still resets a hung loop well before a person could react. */
#define WATCHDOG_MS 128U
#define FLASH_BUSY_POLLS 8000000UL  /* > 40 ms of SR reads at 170 MHz */
#define IRQ_PRIO_CAN 1U             /* the 3-deep RX FIFO must be emptied first */
#define IRQ_PRIO_TIMER 2U

/* The state the ISRs share with the main loop: the image's only mutable global.
 *   can          written by FDCAN1_IT0 (ring head, ISR counters), read by the main loop
 *   joint_ticks  incremented by TIM6 only, read by the main loop */
typedef struct {
    hdc_fdcan can;
    volatile uint32_t joint_ticks;
} hdc_g4_isr_shared;

static hdc_g4_isr_shared g4_isr;

void hdc_g4_fdcan1_it0_handler(void)
{
    hdc_fdcan_isr(&g4_isr.can);
}

void hdc_g4_tim6_handler(void)
{
    hdc_g4_joint_timer_ack();
    g4_isr.joint_ticks = g4_isr.joint_ticks + 1U;
}

/* A drive that cannot start must not run: off the bus, no watchdog (it would only restart
 * into the same failure), a debugger finds it here. */
static void stop(void)
{
    hdc_g4_default_handler();
}

int main(void)
{
    hdc_g4_drive_port port; /* ~19 KiB, in main's frame on the CCM SRAM stack (sections.ld) */
    hdc_g4_flash flash;
    hdc_flash medium;
    const hdc_flash *store = NULL;
    hdc_fdcan_config can_cfg;
    hdc_g4_drive_uds_setup uds;
    uint16_t rx_ids[HDC_FDCAN_MAX_IDS];
    const uint16_t *ids;
    uint8_t n_drive;
    uint8_t n_uds;
    uint8_t i;

    (void)hdc_g4_clock_init();
    (void)hdc_g4_reset_by_watchdog();
    hdc_g4_cycle_counter_init();
    hdc_g4_can_board_init();
    hdc_g4_wwdg_board_init();

    if (hdc_g4_flash_open(&flash, hdc_g4_flash_regs_block(), hdc_g4_store_region(),
                          HDC_G4_STORE_OFFSET, HDC_G4_STORE_SIZE, FLASH_BUSY_POLLS,
                          &medium) == (int)HDC_FLASH_OK) {
        store = &medium;
    }
    if (hdc_fdcan_timing_for(HDC_G4_FDCAN_KERNEL_HZ, CAN_BITRATE, CAN_SAMPLE_POINT_PERMILLE,
                             &can_cfg.timing) != HDC_FDCAN_OK) {
        stop();
    }
    /* the drive's ids and the two UDS ids: nothing else reaches the loop */
    ids = hdc_g4_drive_rx_ids(&n_drive);
    for (i = 0U; (i < n_drive) && (i < (uint8_t)HDC_FDCAN_MAX_IDS); ++i) {
        rx_ids[i] = ids[i];
    }
    ids = hdc_g4_uds_rx_ids(&n_uds);
    for (i = 0U; (i < n_uds) && ((n_drive + i) < (uint8_t)HDC_FDCAN_MAX_IDS); ++i) {
        rx_ids[n_drive + i] = ids[i];
    }
    can_cfg.std_ids = rx_ids;
    can_cfg.std_id_count = (uint8_t)(n_drive + n_uds);
    can_cfg.disable_retransmission = false;
    if (hdc_fdcan_init(&g4_isr.can, hdc_g4_fdcan1(), hdc_g4_fdcan1_ram(), &can_cfg) != HDC_FDCAN_OK) {
        stop();
    }
    if (hdc_g4_drive_port_init(&port, &g4_isr.can, &g4_isr.joint_ticks, store,
                               hdc_g4_wwdg_block(), HDC_G4_CYCLE_MASTER != 0) != HDC_OK) {
        stop();
    }
    /* UDS: a drive that cannot serve it still drives (it is then flashed with an ST-LINK) */
    uds.flash_regs = hdc_g4_flash_regs_block();
    uds.flash_array = hdc_g4_flash_array();
    uds.flash_poll_limit = FLASH_BUSY_POLLS;
    uds.slot_base = (uint32_t)(uintptr_t)&__hdc_slot_start;
    uds.backup.tamp = hdc_g4_tamp_block();
    uds.backup.pwr = hdc_g4_pwr_block();
    uds.backup.rcc = hdc_g4_rcc_block();
    hdc_g4_device_uid(uds.uid);
    uds.drive_active = NULL; /* the port's own (hdc_g4_drive_port_attach_uds) */
    uds.ctx = NULL;
    (void)hdc_g4_drive_port_attach_uds(&port, &uds);
    hdc_g4_irq_enable(HDC_G4_IRQ_FDCAN1_IT0, IRQ_PRIO_CAN);
    hdc_g4_irq_enable(HDC_G4_IRQ_TIM6_DAC, IRQ_PRIO_TIMER);
    if (!hdc_g4_joint_timer_start(hdc_g4_drive_port_timer_us(&port)) ||
        !hdc_g4_watchdog_start(WATCHDOG_MS)) {
        stop();
    }
    /* last: a failed start above stays off the bus for a debugger instead of resetting */
    hdc_g4_drive_port_start_watchdog(&port);
    for (;;) {
        if (hdc_g4_drive_port_poll(&port)) {
            hdc_g4_watchdog_feed();
        }
    }
}
