/* cdef of boot_harness.c (no preprocessor lines beyond the guard) */
#ifndef BOOT_HARNESS_H
#define BOOT_HARNESS_H
#include <stdint.h>
int h_boot_start(int programming);
int h_boot_pass(void);
void h_boot_set_cycle_step(uint32_t cycles);
uint32_t h_boot_stat(const char *name);
int h_boot_slot_info(uint32_t slot, uint32_t *out);
int h_boot_leave(void);
uint32_t h_boot_update_erase(uint32_t address, uint32_t size);
uint32_t h_boot_update_begin(uint32_t address, uint32_t size);
uint32_t h_boot_update_block(const uint8_t *data, uint32_t len);
uint32_t h_boot_update_end(void);
uint32_t h_boot_uds_session(void);
int h_boot_at_reset(uint32_t *cmd, uint32_t *vtor, uint32_t *msp, uint32_t *pc);
uint32_t h_boot_watchdog_feeds(void);
void h_mailbox_put(uint32_t cmd);
uint32_t h_mailbox_take(void);
void h_handoff_put(const uint32_t *fields, const uint8_t *fingerprints); /* fields[15] */
int h_handoff_get(uint32_t *fields, uint8_t *fingerprints);
int h_rng_init(void);
int h_rng_fill(uint8_t *dst, uint32_t len);
uint32_t h_rng_stat(const char *name);
#endif
