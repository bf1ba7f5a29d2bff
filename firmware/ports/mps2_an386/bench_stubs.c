/* Empty stand-ins for the timed functions (see m4_bench.h): one instruction each (bx lr),
 * two for the one returning a status (movs, bx lr). */
#include "m4_bench.h"

void hdc_m4_stub_task_tick(hdc_controller *ctl, const hdc_measurement *meas,
                           const hdc_setpoint *sp, uint32_t *flags)
{
    (void)ctl;
    (void)meas;
    (void)sp;
    (void)flags;
}

void hdc_m4_stub_joint_tick(hdc_controller *ctl, const hdc_measurement *meas,
                            hdc_command *cmd)
{
    (void)ctl;
    (void)meas;
    (void)cmd;
}

hdc_status hdc_m4_stub_step(hdc_controller *ctl, const hdc_measurement *meas,
                            const hdc_setpoint *sp, hdc_command *cmd)
{
    (void)ctl;
    (void)meas;
    (void)sp;
    (void)cmd;
    return HDC_OK;
}

void hdc_m4_stub_work(void *ctx)
{
    (void)ctx;
}
