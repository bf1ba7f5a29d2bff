/* Cost of the control core's two ticks on this machine: `make bench` runs it.
 *
 * Native port (uses the OS clock, so it lives under ports/): the paper configuration, fed a
 * smooth synthetic joint trajectory near the task's start pose; times many task ticks and
 * joint ticks separately with CLOCK_MONOTONIC and prints the median of repeated batches. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "hdc/controller.h"
#include "hdc/trig.h"

#define BATCH 2000
#define REPEATS 15

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static void measurement(unsigned k, hdc_measurement *m)
{
    const real_t t = (real_t)k * HDC_R(0.001);
    real_t s, c;
    hdc_sincos(HDC_R(3.0) * t, &s, &c);
    m->q[0] = HDC_R(1.4877) + HDC_R(0.01) * s;
    m->q[1] = HDC_R(-1.8965) - HDC_R(0.01) * s;
    m->qd[0] = HDC_R(0.03) * c;
    m->qd[1] = HDC_R(-0.03) * c;
    m->force[0] = HDC_R(0.0);
    m->force[1] = HDC_R(10.0) + s;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median_ns(hdc_controller *ctl, const hdc_setpoint *sp, int task)
{
    static hdc_measurement meas[BATCH];
    double runs[REPEATS];
    hdc_command cmd;
    unsigned r, k;
    for (k = 0U; k < BATCH; ++k) {
        measurement(k, &meas[k]);
    }
    for (r = 0U; r < REPEATS; ++r) {
        const double t0 = now_ns();
        for (k = 0U; k < BATCH; ++k) {
            if (task) {
                uint32_t flags = 0U;
                hdc_controller_task_tick(ctl, &meas[k], sp, &flags);
            } else {
                cmd.flags = 0U;
                hdc_controller_joint_tick(ctl, &meas[k], &cmd);
            }
        }
        runs[r] = (now_ns() - t0) / BATCH;
    }
    qsort(runs, REPEATS, sizeof runs[0], cmp);
    return runs[REPEATS / 2];
}

int main(void)
{
    static hdc_controller ctl;
    hdc_config cfg;
    hdc_measurement m0;
    hdc_setpoint sp = {{HDC_R(0.0), HDC_R(20.0)}, {HDC_R(0.2), HDC_R(0.0)}};
    hdc_config_paper_defaults(&cfg);
    measurement(0U, &m0);
    if (hdc_controller_init(&ctl, &cfg, &m0) != HDC_OK) {
        fprintf(stderr, "core_bench: controller refused the paper configuration\n");
        return 1;
    }
    printf("task_tick_ns %.1f\n", median_ns(&ctl, &sp, 1));
    printf("joint_tick_ns %.1f\n", median_ns(&ctl, &sp, 0));
    cfg.joint_rate_mapping = true;
    (void)hdc_controller_init(&ctl, &cfg, &m0);
    printf("joint_tick_joint_rate_mapping_ns %.1f\n", median_ns(&ctl, &sp, 0));
    cfg.joint_rate_mapping = false;
    cfg.nominal = HDC_NOMINAL_FULL;
    (void)hdc_controller_init(&ctl, &cfg, &m0);
    printf("joint_tick_full_model_ns %.1f\n", median_ns(&ctl, &sp, 0));
    return 0;
}
