#include "drive_signals.h"

#define TANGENT 0U /* task axes of the task frame (3) */
#define NORMAL 1U

void hdc_drive_signals(const hdc_drive *drive, const hdc_command *cmd,
                       float out[HDC_TRACE_SIGNAL_COUNT])
{
    const hdc_controller *c = &drive->ctl;
    const bool running = drive->state == HDC_DRIVE_RUNNING;
    const bool force_normal = (drive->cfg.force_axes & (1U << NORMAL)) != 0U;
    unsigned i;
    for (i = 0U; i < (unsigned)HDC_TRACE_SIGNAL_COUNT; ++i) {
        out[i] = 0.0f;
    }
    /* controller internals are only meaningful while it runs; otherwise they read 0 */
    if (running) {
        out[HDC_TRACE_SIG_SIGMA1] = (float)c->sigma[0];
        out[HDC_TRACE_SIG_SIGMA2] = (float)c->sigma[1];
        out[HDC_TRACE_SIG_U0_1] = (float)c->u0[0];
        out[HDC_TRACE_SIG_U0_2] = (float)c->u0[1];
        out[HDC_TRACE_SIG_QD_DES1] = (float)c->qd_desired[0];
        out[HDC_TRACE_SIG_QD_DES2] = (float)c->qd_desired[1];
        out[HDC_TRACE_SIG_QDD_DES1] = (float)c->qdd_desired[0];
        out[HDC_TRACE_SIG_QDD_DES2] = (float)c->qdd_desired[1];
        out[HDC_TRACE_SIG_FORCE_TANGENTIAL] = (float)c->f_task[TANGENT];
        out[HDC_TRACE_SIG_FORCE_NORMAL] = (float)c->f_task[NORMAL];
        out[HDC_TRACE_SIG_VELOCITY_TANGENTIAL] = (float)c->v_task[TANGENT];
        out[HDC_TRACE_SIG_VELOCITY_NORMAL] = (float)c->v_task[NORMAL];
        out[HDC_TRACE_SIG_FORCE_ERROR_NORMAL] = (float)c->force_error[NORMAL];
        out[HDC_TRACE_SIG_VELOCITY_ERROR_TANGENTIAL] = (float)c->velocity_error[TANGENT];
        out[HDC_TRACE_SIG_TASK_ACCEL_TANGENTIAL] = (float)c->a_task[TANGENT];
        out[HDC_TRACE_SIG_TASK_ACCEL_NORMAL] = (float)c->a_task[NORMAL];
    }
    out[HDC_TRACE_SIG_TAU1] = (float)cmd->tau[0];
    out[HDC_TRACE_SIG_TAU2] = (float)cmd->tau[1];
    out[HDC_TRACE_SIG_Q1] = (float)drive->meas.q[0];
    out[HDC_TRACE_SIG_Q2] = (float)drive->meas.q[1];
    out[HDC_TRACE_SIG_QD1] = (float)drive->meas.qd[0];
    out[HDC_TRACE_SIG_QD2] = (float)drive->meas.qd[1];
    out[HDC_TRACE_SIG_FORCE_X] = (float)drive->meas.force[0];
    out[HDC_TRACE_SIG_FORCE_Y] = (float)drive->meas.force[1];
    out[HDC_TRACE_SIG_FORCE_DESIRED] =
        (float)drive->setpoint.force[force_normal ? NORMAL : TANGENT];
    out[HDC_TRACE_SIG_VELOCITY_DESIRED] =
        (float)drive->setpoint.velocity[force_normal ? TANGENT : NORMAL];
    out[HDC_TRACE_SIG_DRIVE_STATE] = (float)drive->state;
    out[HDC_TRACE_SIG_FAULT_BITS] = (float)drive->fault_bits;
    out[HDC_TRACE_SIG_SATURATED] = (float)cmd->saturated;
    out[HDC_TRACE_SIG_TASK_TICK] =
        ((cmd->flags & (uint32_t)HDC_FLAG_TASK_TICK) != 0U) ? 1.0f : 0.0f;
}
