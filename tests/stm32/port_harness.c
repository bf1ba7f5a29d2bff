/* Host harness for drive_port.c: the drive application on the FDCAN and flash fakes, with
 * the two board calls drive_port.c makes (cycle counter, timer restart) stubbed. */
#include <stdbool.h>
#include <stdint.h>

#include "board.h"
#include "drive_port.h"
#include "fake_g4.h"
#include "g4_flash.h"
#include "port_harness.h"

static uint32_t fake_cycles;
static uint32_t timer_restarts;
static volatile uint32_t joint_ticks;
static hdc_g4_drive_port port;
static hdc_fdcan *port_can;
static hdc_g4_flash store_state;
static hdc_flash store;

uint32_t hdc_g4_cycles(void) { fake_cycles += 1700U; return fake_cycles; } /* 10 us per call */
void hdc_g4_joint_timer_restart(void) { timer_restarts++; }

hdc_fdcan *h_can_driver(void);               /* fake_g4.c */
hdc_g4_flash_regs *h_flash_regs_token(void);
volatile uint32_t *h_flash_region(void);

int h_port_init(int master)
{
    uint8_t n;
    const uint16_t *ids = hdc_g4_drive_rx_ids(&n);
    int st = h_can_init(ids, n, 170000000UL, 1000000UL, 0);
    if (st != 0) {
        return 100 + st;
    }
    port_can = h_can_driver();
    joint_ticks = 0U;
    timer_restarts = 0U;
    fake_flash_reset(1);
    st = hdc_g4_flash_open(&store_state, h_flash_regs_token(), h_flash_region(), 0x7E000UL,
                           0x2000UL, 100000UL, &store);
    if (st != 0) {
        return 200 + st;
    }
    return (int)hdc_g4_drive_port_init(&port, port_can, &joint_ticks, &store, master != 0);
}

uint32_t h_port_rx_id(uint32_t i)
{
    uint8_t n;
    const uint16_t *ids = hdc_g4_drive_rx_ids(&n);
    return i < n ? ids[i] : 0xFFFFFFFFUL;
}

int h_port_poll(void) { return hdc_g4_drive_port_poll(&port) ? 1 : 0; }
void h_port_tick(void) { joint_ticks = joint_ticks + 1U; }
uint32_t h_port_timer_us(void) { return hdc_g4_drive_port_timer_us(&port); }
uint32_t h_port_joint_period_us(void) { return port.joint_period_us; }
uint32_t h_port_state(void) { return (uint32_t)port.drive.state; }
uint32_t h_port_timer_restarts(void) { return timer_restarts; }
uint32_t h_port_tick_time(void) { return port.drive.joint_tick_time; }
