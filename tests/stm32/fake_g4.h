/* Register-level fakes of the STM32G474's FDCAN1, flash interface (the whole array, WRP, ECC,
 * power cuts), window watchdog, RCC/PWR/TAMP backup registers and RNG, a PCLK1 clock that
 * drives the watchdog, and the harness
 * calls the Python tests make (through cffi). Built natively with gcc, together with the
 * port's fdcan.c and g4_flash.c compiled with HDC_G4_FAKE_BUS=1, so that every register
 * access of the drivers lands in hdc_g4_bus_read / hdc_g4_bus_write here.
 *
 * This header is also the cffi cdef: plain declarations only, no preprocessor lines
 * beyond the guard. */
#ifndef FAKE_G4_H
#define FAKE_G4_H

#include <stdint.h>

/* ---- FDCAN fake ---- */
void fake_can_reset(void);
uint32_t fake_can_peek(uint32_t offset);            /* register by byte offset, no side effect */
void fake_can_poke(uint32_t offset, uint32_t value); /* set a register's stored value */
uint32_t fake_can_ram(uint32_t word);               /* message RAM word */
void fake_can_set_init_lag(uint32_t reads);         /* CCCR reads before INIT follows a write */
void fake_can_set_init_stuck(int stuck);            /* INIT never follows: a dead kernel clock */
void fake_can_settle(void);                          /* time passes: a pending INIT change lands */
int fake_can_rx_push(uint32_t id, int xtd, int rtr, uint8_t dlc, const uint8_t *data);
int fake_can_tx_pop(uint32_t *t0, uint32_t *t1, uint32_t *d0, uint32_t *d1);
void fake_can_bus_off(void);                        /* TEC > 255: PSR.BO, IR.BO, INIT set */
int fake_can_recovery_done(void);                   /* 129 x 11 recessive bits seen */
void fake_can_set_errors(uint32_t tec, uint32_t rec, int rp, uint32_t cel, uint32_t psr_bits);
uint32_t fake_can_stat(const char *name);
uint32_t fake_can_log_len(void);
uint32_t fake_can_log_offset(uint32_t i);
uint32_t fake_can_log_value(uint32_t i);

/* ---- the FDCAN driver through the fake ---- */
int h_can_timing(uint32_t kernel_hz, uint32_t bitrate, uint32_t sp_permille, uint32_t *prescaler,
                 uint32_t *tseg1, uint32_t *tseg2, uint32_t *sjw);
int h_can_init(const uint16_t *ids, uint32_t count, uint32_t kernel_hz, uint32_t bitrate,
               int disable_retransmission);
void h_can_isr(void);
int h_can_receive(uint32_t *id, uint8_t *dlc, uint8_t *data);
int h_can_send(uint32_t id, uint8_t dlc, const uint8_t *data);
uint32_t h_can_tx_free(void);
void h_can_service(void);
uint32_t h_can_stat(const char *name);

/* ---- flash fake: the whole 512 KiB array and the FLASH registers (offsets from 0x08000000
 * unless a name says "store": those are relative to the store at 0x7E000) ---- */
void fake_flash_reset(int dual_bank);               /* power-on: every page 0x5A, guard = store */
void fake_flash_power_on(void);                     /* after a cut: registers at reset, array kept */
uint8_t fake_flash_byte(uint32_t offset);           /* store-relative */
void fake_flash_set_byte(uint32_t offset, uint8_t value);
uint8_t fake_flash_abs_byte(uint32_t offset);
void fake_flash_set_abs_byte(uint32_t offset, uint8_t value);
void fake_flash_write(uint32_t offset, const uint8_t *data, uint32_t len); /* as a programmer would */
void fake_flash_read(uint32_t offset, uint8_t *out, uint32_t len);
void fake_flash_set_torn(uint32_t offset, int torn); /* the double word's data and ECC disagree */
int fake_flash_torn(uint32_t offset);
void fake_flash_set_guard(uint32_t lo, uint32_t hi); /* writes outside are findings, not done */
void fake_flash_cut_after(uint32_t ops, int tear);  /* power cut at operation ops + 1 */
uint32_t fake_flash_log_len(void);
uint32_t fake_flash_log_kind(uint32_t i);           /* 1 erase, 2 double-word program */
uint32_t fake_flash_log_offset(uint32_t i);
uint32_t fake_flash_log_cr(uint32_t i);             /* FLASH_CR of an erase (PNB, BKER) */
void fake_flash_clear_log(void);
void fake_flash_protect_page(uint32_t global_page); /* WRP: writes and erases refused */
void fake_flash_set_busy_reads(uint32_t reads);     /* SR reads with BSY after an operation */
void fake_flash_set_stuck_busy(int stuck);
void fake_flash_poke_sr(uint32_t bits);             /* an error flag left from before */
uint32_t fake_flash_peek(uint32_t offset);
uint32_t fake_flash_stat(const char *name);
int h_ecc_nmi(uint32_t eccr, uint32_t pc, uint32_t *frame_out); /* frame_out[8] */
void fake_flash_snapshot(void);                    /* the array and its ECC flags, kept aside */
void fake_flash_restore(void);                     /* ... and put back (WRP, log and counters reset) */

/* ---- the flash backend through the hdc_flash interface ---- */
int h_flash_open(uint32_t region_offset, uint32_t region_size, uint32_t poll_limit,
                 uint32_t *page_size, uint32_t *page_count, uint32_t *write_unit);
int h_flash_open_window(uint32_t region_offset, uint32_t region_size, uint32_t write_offset,
                        uint32_t write_size, uint32_t poll_limit, uint32_t *page_size,
                        uint32_t *page_count);
int h_flash_read(uint32_t offset, uint8_t *dst, uint32_t len);
int h_flash_erase(uint32_t page);
int h_flash_program(uint32_t offset, const uint8_t *src, uint32_t len);
uint32_t h_flash_last_error_flags(void);
uint32_t h_flash_ecc_errors(void);

/* ---- RCC, PWR, TAMP backup registers, RNG ---- */
void fake_backup_reset(void);                       /* RCC/PWR at reset; backup registers kept */
void fake_backup_power_loss(void);                  /* VDD and VBAT gone: backup registers 0 */
uint32_t fake_backup_register(uint32_t i);
void fake_backup_set_register(uint32_t i, uint32_t v);
uint32_t fake_rcc_peek(uint32_t offset);
uint32_t fake_pwr_peek(uint32_t offset);
uint32_t fake_backup_stat(const char *name);
void fake_rng_reset(uint32_t seed, uint32_t fault); /* fault: 0 none, 1 seed, 2 clock, 3 stuck, 4 no DRDY */
void fake_rng_set_fault(uint32_t fault);
uint32_t fake_rng_stat(const char *name);

/* ---- time: PCLK1 cycles (170 per us); moves the WWDG's prescaler and counter ---- */
void fake_clock_advance(uint32_t cycles);
void fake_clock_advance_us(uint32_t us);
uint32_t fake_clock_now(void);                      /* cycles since fake_wwdg_reset, wrapping */

/* ---- WWDG fake (RM0440 chapter 43) ---- */
void fake_wwdg_reset(uint32_t prescaler_phase);     /* power-on: registers at reset values */
uint32_t fake_wwdg_peek(uint32_t offset);           /* CR (live counter), CFR, SR */
uint32_t fake_wwdg_counter(void);
uint32_t fake_wwdg_resets(void);                    /* resets the WWDG has caused */
uint32_t fake_wwdg_last_cause(void);                /* 0 none, 1 early, 2 late, 3 T6 written 0 */
uint32_t fake_wwdg_last_reset_at(void);             /* fake_clock_now() of the last reset */
uint32_t fake_wwdg_last_refresh_at(void);
void fake_wwdg_ack_reset(void);                     /* the part has rebooted */
uint32_t fake_wwdg_stat(const char *name);
uint32_t fake_wwdg_log_len(void);
uint32_t fake_wwdg_log_offset(uint32_t i);
uint32_t fake_wwdg_log_value(uint32_t i);
void fake_flash_set_op_time_us(uint32_t erase_us, uint32_t program_us); /* time an op takes */

/* ---- the WWDG driver and the sequence monitor through the fake ---- */
int h_wd_config(uint32_t pclk_hz, uint32_t period_us, uint32_t *out); /* out[8]: wdgtb t w step early open close late */
int h_wd_start(uint32_t period_us, int primed);
void h_wd_pass(uint32_t checkpoint);
void h_wd_joint_tick(int task_cycle);
void h_wd_abandon(void);
int h_wd_feed(void);
void h_wd_hold(void);
void h_wd_raw_refresh(void);                        /* the driver's refresh, no monitor */
int h_wd_window_open(void);
uint32_t h_wd_stat(const char *name);
void h_wd_poke(uint32_t expected, uint32_t signature_xor); /* fault injection: corrupt the monitor */

#endif
