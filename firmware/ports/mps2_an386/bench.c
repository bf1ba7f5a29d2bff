/* Instruction counts of the control core on the Cortex-M4F, under QEMU -icount shift=0.
 *
 * Method. With -icount shift=0 QEMU advances virtual time by exactly 1 ns per executed
 * instruction, and mps2-an386 clocks SysTick from its 25 MHz processor clock, so SysTick
 * counts once per 40 executed instructions. QEMU does not model cycles: these are
 * instruction counts, not cycle counts (a real M4F takes 2 cycles for an isolated load,
 * 1 + N for LDM/STM/VPUSH, 1-3 for a taken branch, 14 for each VDIV.F32 and VSQRT.F32, plus
 * the flash wait states its accelerator does not hide).
 * 1. Calibration: subs/bne loops of a known 2,000 and 2,000,000 instructions must take 50 and
 *    50,000 SysTick counts (+- 1), or the bench stops: it is not running under
 *    -icount shift=0.
 * 2. One measurement (hdc_m4_count): wait for a SysTick edge, call the work, then count
 *    4-instruction poll iterations up to the next edge. Resolution 4 instructions; checked on
 *    the known loop (the difference between 1000 and 10 iterations must be 1980 +- 4).
 * 3. The harness's own share is the count of an empty stand-in with the same signature
 *    (bench_stubs.c), subtracted; a figure is then the instructions executed inside the
 *    timed function, its return included.
 * The ticks are timed separately by replaying hdc_controller_step's sequence with its public
 * halves (task tick, joint tick) and a copy of its delay-line step; a second controller runs
 * hdc_controller_step itself (timed too) and the two must give the same bits every tick. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "hdc/arm_model.h"
#include "hdc/deadbeat_force.h"
#include "hdc/deadbeat_velocity.h"
#include "hdc/sliding_mode.h"
#include "hdc/small_matrix.h"
#include "hdc/task_frame.h"
#include "hdc/task_to_joint.h"
#include "hdc/trig.h"
#include "m4_bench.h"
#include "m4_port.h"

/* Everything a timed call needs, reached through one pointer (hdc_m4_work's shape). */
typedef struct {
    hdc_controller *ctl;
    const hdc_measurement *meas;
    const hdc_setpoint *sp;
    hdc_command *cmd;
    uint32_t *flags;
    uint32_t loop_iterations;
} tick_ctx;

static void work_task(void *p)
{
    const tick_ctx *x = (const tick_ctx *)p;
    hdc_controller_task_tick(x->ctl, x->meas, x->sp, x->flags);
}

static void work_task_stub(void *p)
{
    const tick_ctx *x = (const tick_ctx *)p;
    hdc_m4_stub_task_tick(x->ctl, x->meas, x->sp, x->flags);
}

static void work_joint(void *p)
{
    const tick_ctx *x = (const tick_ctx *)p;
    hdc_controller_joint_tick(x->ctl, x->meas, x->cmd);
}

static void work_joint_stub(void *p)
{
    const tick_ctx *x = (const tick_ctx *)p;
    hdc_m4_stub_joint_tick(x->ctl, x->meas, x->cmd);
}

static void work_step(void *p)
{
    const tick_ctx *x = (const tick_ctx *)p;
    (void)hdc_controller_step(x->ctl, x->meas, x->sp, x->cmd);
}

static void work_step_stub(void *p)
{
    const tick_ctx *x = (const tick_ctx *)p;
    (void)hdc_m4_stub_step(x->ctl, x->meas, x->sp, x->cmd);
}

static void work_loop(void *p)
{
    hdc_m4_known_loop(((const tick_ctx *)p)->loop_iterations);
}

/* Instructions of the stand-ins themselves (bench_stubs.c), added back after subtraction */
#define STUB_VOID_INSTRUCTIONS 1
#define STUB_STATUS_INSTRUCTIONS 2

typedef struct {
    int32_t task, joint, step, work;
} harness_share;

typedef struct {
    uint32_t n;
    int64_t sum;
    int32_t min, max;
    unsigned argmax;
} stat;

static void stat_add(stat *s, int32_t v, unsigned tick)
{
    if (s->n == 0U || v < s->min) {
        s->min = v;
    }
    if (s->n == 0U || v > s->max) {
        s->max = v;
        s->argmax = tick;
    }
    s->sum += v;
    s->n++;
}

static void stat_print(const char *cfg, const char *what, const stat *s)
{
    if (s->n == 0U) {
        printf("BENCH %-18s %-26s n=0\n", cfg, what);
        return;
    }
    {
        const int64_t tenths = (s->sum * 10 + (int64_t)s->n / 2) / (int64_t)s->n;
        printf("BENCH %-18s %-26s n=%-5lu min=%-5ld mean=%ld.%ld max=%-5ld (tick %u)\n", cfg, what,
               (unsigned long)s->n, (long)s->min, (long)(tenths / 10), (long)(tenths % 10),
               (long)s->max, s->argmax);
    }
}

/* Step 1 of the method: SysTick against a known number of instructions. */
static int calibrate(void)
{
    static const uint32_t iterations[2] = { 1000UL, 1000000UL };
    uint32_t ticks[2];
    unsigned i;
    for (i = 0U; i < 2U; ++i) {
        const uint32_t t0 = hdc_m4_systick_now();
        hdc_m4_known_loop(iterations[i]);
        ticks[i] = hdc_m4_systick_elapsed(t0, hdc_m4_systick_now());
        printf("BENCH calibration: known loop of %lu instructions took %lu SysTick counts\n",
               (unsigned long)(2UL * iterations[i]), (unsigned long)ticks[i]);
    }
    /* 2,000 / 40 = 50 and 2,000,000 / 40 = 50,000, one count either way for where the loop
     * starts in a count; both, so that wall-clock SysTick (no -icount) cannot pass by luck */
    if (ticks[0] < 49UL || ticks[0] > 51UL || ticks[1] < 49999UL || ticks[1] > 50001UL) {
        printf("BENCH calibration FAILED: expected 50 and 50000 counts +- 1 (40 instructions "
               "per count); run QEMU with -icount shift=0\n");
        return 1;
    }
    printf("BENCH calibration ok: %d executed instructions per SysTick count\n",
           HDC_M4_INSTRUCTIONS_PER_TICK);
    return 0;
}

/* Step 2: the vernier measurement on the known loop. */
static int check_vernier(int32_t work_share)
{
    static const uint32_t n[4] = { 1UL, 10UL, 100UL, 1000UL };
    int32_t c[4];
    tick_ctx ctx;
    unsigned i;
    memset(&ctx, 0, sizeof ctx);
    for (i = 0U; i < 4U; ++i) {
        ctx.loop_iterations = n[i];
        c[i] = hdc_m4_count(work_loop, &ctx) - work_share;
        printf("BENCH vernier: known loop of %4lu iterations (2n = %4lu) counted %ld\n",
               (unsigned long)n[i], (unsigned long)(2UL * n[i]), (long)c[i]);
    }
    if (c[3] - c[1] < 1980 - HDC_M4_POLL_INSTRUCTIONS
        || c[3] - c[1] > 1980 + HDC_M4_POLL_INSTRUCTIONS
        || c[2] - c[0] < 198 - HDC_M4_POLL_INSTRUCTIONS
        || c[2] - c[0] > 198 + HDC_M4_POLL_INSTRUCTIONS) {
        printf("BENCH vernier FAILED: the differences should be 1980 and 198 +- %d\n",
               HDC_M4_POLL_INSTRUCTIONS);
        return 1;
    }
    printf("BENCH vernier ok: differences %ld (1980) and %ld (198), resolution +- %d "
           "instructions\n", (long)(c[3] - c[1]), (long)(c[2] - c[0]),
           HDC_M4_POLL_INSTRUCTIONS);
    return 0;
}

/* Step 3: the harness's share of each kind of measurement (minimum of a few, to be safe
 * against the vernier's +-4 phase). */
static harness_share measure_harness(void)
{
    hdc_controller ctl;
    hdc_measurement meas;
    hdc_setpoint sp;
    hdc_command cmd;
    uint32_t flags = 0U;
    tick_ctx ctx;
    harness_share h;
    unsigned i;
    memset(&ctl, 0, sizeof ctl);
    memset(&meas, 0, sizeof meas);
    memset(&sp, 0, sizeof sp);
    memset(&cmd, 0, sizeof cmd);
    ctx.ctl = &ctl;
    ctx.meas = &meas;
    ctx.sp = &sp;
    ctx.cmd = &cmd;
    ctx.flags = &flags;
    ctx.loop_iterations = 0U;
    h.task = h.joint = h.step = h.work = INT32_MAX;
    for (i = 0U; i < 16U; ++i) {
        int32_t v = hdc_m4_count(work_task_stub, &ctx);
        h.task = v < h.task ? v : h.task;
        v = hdc_m4_count(work_joint_stub, &ctx);
        h.joint = v < h.joint ? v : h.joint;
        v = hdc_m4_count(work_step_stub, &ctx);
        h.step = v < h.step ? v : h.step;
        v = hdc_m4_count(hdc_m4_stub_work, &ctx);
        h.work = v < h.work ? v : h.work;
    }
    printf("BENCH harness share: task %ld, joint %ld, step %ld, bare %ld (subtracted)\n",
           (long)h.task, (long)h.joint, (long)h.step, (long)h.work);
    return h;
}

/* Where a task tick's instructions go: its parts timed alone on the state of each task tick
 * of the paper configuration. Each figure includes its wrapper's few argument loads. */
typedef struct {
    const hdc_config *cfg;
    const hdc_controller *ctl;
    const hdc_measurement *meas;
    hdc_arm_kinematics kin;
    hdc_task_frame frame;
    hdc_mat b;
    hdc_mat jjt; /* J J^T of the task tick, for the solver alone */
    real_t n0[HDC_MAX_JOINTS];
    real_t v_base[HDC_MAX_TASK_DIM];
    real_t out[HDC_MAX_JOINTS];
    real_t us[HDC_MAX_JOINTS];
    real_t s, c, r;
    hdc_deadbeat_force_state force_state;
    hdc_deadbeat_velocity_state velocity_state;
} part_ctx;

static void part_forward(void *p)
{
    part_ctx *x = (part_ctx *)p;
    hdc_arm_forward(&x->cfg->arm, x->meas->q, x->meas->qd, &x->kin);
}

static void part_dynamics(void *p)
{
    part_ctx *x = (part_ctx *)p;
    hdc_arm_dynamics(&x->cfg->arm, x->meas->q, x->meas->qd, &x->b, x->n0);
}

static void part_sincos(void *p)
{
    part_ctx *x = (part_ctx *)p;
    hdc_sincos(x->meas->q[0], &x->s, &x->c);
}

static void part_frame(void *p)
{
    part_ctx *x = (part_ctx *)p;
    (void)hdc_task_frame_compute(&x->cfg->surface, x->ctl->kin.tip, &x->frame);
}

static void part_mat_vec(void *p)
{
    part_ctx *x = (part_ctx *)p;
    hdc_mat_vec(2U, 2U, &x->ctl->kin.jac, x->meas->qd, x->v_base);
}

static void part_task_to_joint(void *p)
{
    part_ctx *x = (part_ctx *)p;
    (void)hdc_task_to_joint(2U, &x->ctl->kin, &x->ctl->frame, x->ctl->a_task, x->v_base,
                            x->cfg->curvature_compensation, &x->cfg->singularity, x->out);
}

static void part_mat_solve(void *p)
{
    part_ctx *x = (part_ctx *)p;
    (void)hdc_mat_solve(2U, &x->jjt, x->ctl->kin.jdot_qdot, x->out, &x->r);
}

static void part_force_law(void *p)
{
    part_ctx *x = (part_ctx *)p;
    x->r = hdc_deadbeat_force_step(&x->cfg->force, &x->force_state, x->cfg->ts, HDC_R(20.0),
                                   x->ctl->f_task[1], x->ctl->v_task[1]);
}

static void part_velocity_law(void *p)
{
    part_ctx *x = (part_ctx *)p;
    x->r = hdc_deadbeat_velocity_step(&x->cfg->velocity, &x->velocity_state, x->cfg->ts,
                                      x->ctl->velocity_error[0]);
}

static void part_sliding(void *p)
{
    part_ctx *x = (part_ctx *)p;
    real_t sigma[HDC_MAX_JOINTS];
    hdc_sliding_surface(2U, x->meas->qd, x->ctl->qd_desired, sigma);
    hdc_sliding_switching_term(&x->cfg->sliding, 2U, sigma, x->us);
}

static void part_torque(void *p)
{
    part_ctx *x = (part_ctx *)p;
    (void)hdc_sliding_torque(&x->cfg->sliding, 2U, x->ctl->u0, x->us, 0, x->out);
}

typedef struct {
    const char *name;
    hdc_m4_work work;
    stat s;
} part;

static void time_parts(part *parts, unsigned count, part_ctx *x, int32_t share, unsigned tick)
{
    unsigned i, j, k;
    for (i = 0U; i < 2U; ++i) {
        for (j = 0U; j < 2U; ++j) {
            x->jjt.e[i][j] = HDC_R(0.0);
            for (k = 0U; k < 2U; ++k) {
                x->jjt.e[i][j] += x->ctl->kin.jac.e[i][k] * x->ctl->kin.jac.e[j][k];
            }
        }
    }
    for (i = 0U; i < count; ++i) {
        /* the laws keep state: time them on a copy of the controller's */
        x->force_state = x->ctl->axis[1].deadbeat_force;
        x->velocity_state = x->ctl->axis[0].deadbeat_velocity;
        stat_add(&parts[i].s, hdc_m4_count(parts[i].work, x) - share + STUB_VOID_INSTRUCTIONS,
                 tick);
    }
}

static int bench_config(unsigned c, const harness_share *h, bool breakdown)
{
    hdc_config cfg;
    hdc_controller split, ref;
    hdc_measurement meas;
    hdc_setpoint sp;
    hdc_command cmd_split, cmd_ref;
    tick_ctx xs, xr;
    stat task, joint, step_task, step_joint;
    part parts[] = {
        { "hdc_arm_forward", part_forward, { 0U, 0, 0, 0, 0U } },
        { "hdc_sincos", part_sincos, { 0U, 0, 0, 0, 0U } },
        { "hdc_task_frame_compute", part_frame, { 0U, 0, 0, 0, 0U } },
        { "hdc_mat_vec 2x2", part_mat_vec, { 0U, 0, 0, 0, 0U } },
        { "hdc_task_to_joint", part_task_to_joint, { 0U, 0, 0, 0, 0U } },
        { "  of it hdc_mat_solve 2x2", part_mat_solve, { 0U, 0, 0, 0, 0U } },
        { "deadbeat_force_step", part_force_law, { 0U, 0, 0, 0, 0U } },
        { "deadbeat_velocity_step", part_velocity_law, { 0U, 0, 0, 0, 0U } },
        { "hdc_arm_dynamics", part_dynamics, { 0U, 0, 0, 0, 0U } },
        { "sliding surface+switch", part_sliding, { 0U, 0, 0, 0, 0U } },
        { "hdc_sliding_torque", part_torque, { 0U, 0, 0, 0, 0U } },
    };
    const unsigned n_parts = (unsigned)(sizeof parts / sizeof parts[0]);
    part_ctx px;
    const char *name = hdc_m4_golden_config(c, &cfg);
    const unsigned ticks = hdc_m4_golden_ticks(true);
    unsigned k, i, mismatches = 0U;

    memset(&task, 0, sizeof task);
    memset(&joint, 0, sizeof joint);
    memset(&step_task, 0, sizeof step_task);
    memset(&step_joint, 0, sizeof step_joint);
    memset(&cmd_split, 0, sizeof cmd_split);
    memset(&cmd_ref, 0, sizeof cmd_ref);
    hdc_m4_golden_inputs(0U, &meas, &sp);
    if (hdc_controller_init(&split, &cfg, &meas) != HDC_OK
        || hdc_controller_init(&ref, &cfg, &meas) != HDC_OK) {
        printf("BENCH %s: hdc_controller_init refused the configuration\n", name);
        return 1;
    }
    xs.ctl = &split;
    xs.meas = &meas;
    xs.sp = &sp;
    xs.cmd = &cmd_split;
    xs.flags = &cmd_split.flags;
    xs.loop_iterations = 0U;
    xr = xs;
    xr.ctl = &ref;
    xr.cmd = &cmd_ref;
    xr.flags = &cmd_ref.flags;
    memset(&px, 0, sizeof px);
    px.cfg = &cfg;
    px.ctl = &split;
    px.meas = &meas;

    for (k = 0U; k < ticks; ++k) {
        bool task_tick;
        hdc_m4_golden_inputs(k, &meas, &sp);
        /* hdc_controller_step's sequence (its input checks aside: these inputs are finite) */
        cmd_split.flags = 0U;
        cmd_split.saturated = 0U;
        hdc_controller_apply_due_output(&split);
        task_tick = split.joint_ticks % split.cfg.joint_ratio == 0U;
        if (task_tick) {
            stat_add(&task, hdc_m4_count(work_task, &xs) - h->task + STUB_VOID_INSTRUCTIONS, k);
            cmd_split.flags |= (uint32_t)HDC_FLAG_TASK_TICK;
            if (breakdown) {
                time_parts(parts, n_parts, &px, h->work, k);
            }
        }
        hdc_controller_apply_due_output(&split);
        stat_add(&joint, hdc_m4_count(work_joint, &xs) - h->joint + STUB_VOID_INSTRUCTIONS, k);
        if (split.pending && split.pending_ticks > 0U) {
            split.pending_ticks--;
        }
        split.joint_ticks++;
        split.flags_seen |= cmd_split.flags;

        stat_add(task_tick ? &step_task : &step_joint,
                 hdc_m4_count(work_step, &xr) - h->step + STUB_STATUS_INSTRUCTIONS, k);
        if (memcmp(cmd_split.tau, cmd_ref.tau, sizeof cmd_ref.tau) != 0
            || memcmp(split.qd_desired, ref.qd_desired, sizeof ref.qd_desired) != 0
            || memcmp(split.sigma, ref.sigma, sizeof ref.sigma) != 0
            || cmd_split.flags != cmd_ref.flags || cmd_split.saturated != cmd_ref.saturated) {
            mismatches++;
        }
    }
    stat_print(name, "joint_tick", &joint);
    stat_print(name, "task_tick", &task);
    stat_print(name, "step (joint tick only)", &step_joint);
    stat_print(name, "step (with task tick)", &step_task);
    printf("BENCH %-18s split replay vs hdc_controller_step: %u of %u ticks differ\n", name,
           mismatches, ticks);
    if (breakdown) {
        printf("BENCH parts of the ticks, %s configuration, timed alone at every task tick "
               "(wrapper argument loads included):\n", name);
        for (i = 0U; i < n_parts; ++i) {
            stat_print("  part", parts[i].name, &parts[i].s);
        }
    }
    return mismatches == 0U ? 0 : 1;
}

int hdc_m4_bench(void)
{
    harness_share h;
    unsigned c;
    int failed = 0;
    hdc_m4_systick_start();
    if (calibrate() != 0) {
        return 1;
    }
    h = measure_harness();
    if (check_vernier(h.work) != 0) {
        return 1;
    }
    printf("BENCH instructions per call (inside the function, return included), %u joint "
           "ticks of the paper task; goal: joint tick <= 500, task tick <= 3000\n",
           hdc_m4_golden_ticks(true));
    for (c = 0U; c < hdc_m4_golden_configs(); ++c) {
        failed |= bench_config(c, &h, c == 0U);
    }
    return failed;
}
