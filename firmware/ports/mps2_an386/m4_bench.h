/* The instruction-count bench of the mps2-an386 image (bench.c) and the golden data it
 * borrows from main.c (golden.h is included there only, so its tables exist once). */
#ifndef HDC_M4_BENCH_H
#define HDC_M4_BENCH_H

#include <stdbool.h>

#include "hdc/controller.h"

/* Runs the bench and prints its report; 0 when the harness checks passed. Meaningful only
 * under QEMU -icount shift=0 (the calibration says so when it is not). */
int hdc_m4_bench(void);

/* Golden data, from main.c */
unsigned hdc_m4_golden_ticks(bool recorded_only);
unsigned hdc_m4_golden_configs(void);
const char *hdc_m4_golden_config(unsigned index, hdc_config *cfg);
void hdc_m4_golden_inputs(unsigned tick, hdc_measurement *meas, hdc_setpoint *sp);

/* Stand-ins with the signatures of the timed functions, in their own translation unit so
 * that nothing inlines them: their count is the harness's share of a measurement. */
void hdc_m4_stub_task_tick(hdc_controller *ctl, const hdc_measurement *meas,
                           const hdc_setpoint *sp, uint32_t *flags);
void hdc_m4_stub_joint_tick(hdc_controller *ctl, const hdc_measurement *meas,
                            hdc_command *cmd);
hdc_status hdc_m4_stub_step(hdc_controller *ctl, const hdc_measurement *meas,
                            const hdc_setpoint *sp, hdc_command *cmd);
void hdc_m4_stub_work(void *ctx);

#endif
