/* cdef of port_harness.c (no preprocessor lines beyond the guard) */
#ifndef PORT_HARNESS_H
#define PORT_HARNESS_H
#include <stdint.h>
int h_port_init(int master);
int h_port_reboot(int master);
int h_port_start(int master, uint32_t slot);
uint32_t h_port_rx_id(uint32_t i);
int h_port_poll(void);
void h_port_tick(void);
void h_port_set_cycle_step(uint32_t cycles);
uint32_t h_port_timer_us(void);
uint32_t h_port_joint_period_us(void);
uint32_t h_port_state(void);
uint32_t h_port_timer_restarts(void);
uint32_t h_port_tick_time(void);
uint32_t h_port_stat(const char *name);
uint32_t h_port_wwdg_config(uint32_t i);
void h_port_seq_poke(uint32_t expected, uint32_t signature_xor);
#endif
