/* The mps2-an386 test image: the portable control core, E2E and the generated TORQUE_CMD
 * packer on a Cortex-M4F, over the golden inputs of hil/arm_golden.py, printed through
 * semihosting so that tests/arm compares them with the native build bit for bit.
 *
 * Command line (QEMU -append): none = the equivalence run, "bench" = instruction counts
 * (bench.c; run QEMU with -icount shift=0).
 *
 * Equivalence output, one record per line, every float as its IEEE bits in hex:
 *   S <sizeof hdc_config here> <native sizeof>
 *   L <leaf> <offset here> <native offset>           for every scalar field of hdc_config
 *   H <FNV-1a of the inputs>
 *   C <cfg> <leaf> <value>                           the configuration as this build holds it
 *   T <cfg> <tick> <status> <ints...> <floats...> <frame> <crc> <check>
 *   E <configs> <ticks>
 *   M <peak stack bytes below main>
 * The lists of ints and floats come from golden.h (HDC_GOLDEN_INT_OUTPUTS/FLOAT_OUTPUTS). */
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "drive.h"
#include "e2e_p02.h"
#include "golden.h"
#include "hdc/controller.h"
#include "hdc_can.h"
#include "hdc_can_e2e.h"
#include "m4_bench.h"
#include "m4_port.h"

int main(int argc, char **argv);

/* Sizes and offsets of hdc_config here and natively: the raw bytes are only portable when
 * they agree (they do not under arm-none-eabi's one-byte enums; the header therefore sets
 * fields one by one). Printed, not asserted: the test reports it. */
static void print_layout(void)
{
    unsigned i;
    printf("S %lu %lu\n", (unsigned long)sizeof(hdc_config),
           (unsigned long)HDC_GOLDEN_NATIVE_CONFIG_SIZE);
    for (i = 0U; i < HDC_GOLDEN_CONFIG_LEAVES; ++i) {
        printf("L %u %u %u\n", i, (unsigned)hdc_golden_offset[i],
               (unsigned)hdc_golden_native_offset[i]);
    }
}

static uint32_t fnv1a(uint32_t h, uint8_t byte)
{
    return (h ^ byte) * 0x01000193UL;
}

/* The same hash as hil.arm_golden.input_hash: the mode byte, then the words little-endian. */
static uint32_t input_hash(void)
{
    uint32_t h = 0x811C9DC5UL;
    unsigned k, w, b;
    for (k = 0U; k < HDC_GOLDEN_TICKS; ++k) {
        h = fnv1a(h, hdc_golden_mode[k]);
        for (w = 0U; w < HDC_GOLDEN_INPUT_WORDS; ++w) {
            for (b = 0U; b < 4U; ++b) {
                h = fnv1a(h, (uint8_t)(hdc_golden_input[k][w] >> (8U * b)));
            }
        }
    }
    return h;
}

static float from_bits(uint32_t u)
{
    float v;
    memcpy(&v, &u, sizeof v);
    return v;
}

static uint32_t to_bits(float v)
{
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u;
}

void hdc_m4_golden_inputs(unsigned tick, hdc_measurement *meas, hdc_setpoint *sp)
{
    const uint32_t *w = hdc_golden_input[tick];
    unsigned i;
    memset(meas, 0, sizeof *meas);
    memset(sp, 0, sizeof *sp);
    for (i = 0U; i < 2U; ++i) {
        meas->q[i] = from_bits(w[i]);
        meas->qd[i] = from_bits(w[2U + i]);
        meas->force[i] = from_bits(w[4U + i]);
        sp->force[i] = from_bits(w[6U + i]);
        sp->velocity[i] = from_bits(w[8U + i]);
    }
}

unsigned hdc_m4_golden_ticks(bool recorded_only)
{
    return recorded_only ? HDC_GOLDEN_RECORDED_TICKS : HDC_GOLDEN_TICKS;
}

unsigned hdc_m4_golden_configs(void)
{
    return HDC_GOLDEN_CONFIGS;
}

const char *hdc_m4_golden_config(unsigned index, hdc_config *cfg)
{
    hdc_golden_config_set[index](cfg);
    return hdc_golden_config_name[index];
}

/* What the drive would put on the bus for this tick: TORQUE_CMD packed by the generated
 * code, protected by E2E profile 2, then checked by a receiver as the bench would. */
typedef struct {
    const hdc_e2e_p02_config_t *e2e;
    hdc_e2e_p02_tx_state_t tx;
    hdc_e2e_p02_rx_state_t rx;
} torque_link;

static void print_tick(unsigned c, unsigned k, hdc_status st, const hdc_controller *ctl,
                       const hdc_command *cmd, torque_link *link)
{
    const float floats[HDC_GOLDEN_OUTPUT_FLOATS] = HDC_GOLDEN_FLOAT_OUTPUTS(ctl, cmd);
    const uint32_t ints[HDC_GOLDEN_OUTPUT_INTS] = HDC_GOLDEN_INT_OUTPUTS(ctl, cmd);
    struct hdc_can_torque_cmd_t msg;
    uint8_t data[HDC_CAN_TORQUE_CMD_LENGTH];
    uint8_t crc;
    hdc_e2e_status_t check;
    unsigned i;

    (void)hdc_can_torque_cmd_init(&msg);
    msg.drive_state = (uint8_t)HDC_DRIVE_RUNNING;
    msg.cycle = (uint16_t)(k % 60000U);
    msg.tau1 = hdc_can_torque_cmd_tau1_encode(cmd->tau[0]);
    msg.tau2 = hdc_can_torque_cmd_tau2_encode(cmd->tau[1]);
    if (hdc_can_torque_cmd_pack(data, &msg, sizeof data) != (int)sizeof data
        || hdc_e2e_p02_protect(link->e2e, &link->tx, data, sizeof data) != HDC_E2E_OK) {
        memset(data, 0xEE, sizeof data); /* a marker the comparison cannot miss */
    }
    crc = hdc_e2e_crc8h2f(data, sizeof data, 0xFFU, true);
    check = hdc_e2e_p02_check(link->e2e, &link->rx, data, sizeof data);

    printf("T %u %u %d", c, k, (int)st);
    for (i = 0U; i < HDC_GOLDEN_OUTPUT_INTS; ++i) {
        printf(" %lx", (unsigned long)ints[i]);
    }
    for (i = 0U; i < HDC_GOLDEN_OUTPUT_FLOATS; ++i) {
        printf(" %08lx", (unsigned long)to_bits(floats[i]));
    }
    printf(" ");
    for (i = 0U; i < sizeof data; ++i) {
        printf("%02x", (unsigned)data[i]);
    }
    printf(" %02x %d\n", (unsigned)crc, (int)check);
}

/* One configuration over every golden tick, as hil.arm_golden.replay does natively. */
static int run_config(unsigned c)
{
    hdc_config cfg;
    hdc_controller ctl;
    hdc_measurement meas;
    hdc_setpoint sp;
    hdc_command cmd;
    torque_link link;
    hdc_status st;
    unsigned i, k;

    printf("# config %u: %s\n", c, hdc_m4_golden_config(c, &cfg));
    for (i = 0U; i < HDC_GOLDEN_CONFIG_LEAVES; ++i) {
        printf("C %u %u %lx\n", c, i, (unsigned long)hdc_golden_config_leaf(&cfg, i));
    }
    link.e2e = hdc_can_e2e_config((uint32_t)HDC_CAN_ID_TORQUE_CMD);
    if (link.e2e == 0 || hdc_e2e_p02_tx_init(&link.tx) != HDC_E2E_OK
        || hdc_e2e_p02_rx_init(&link.rx) != HDC_E2E_OK) {
        printf("# no E2E configuration for TORQUE_CMD\n");
        return 1;
    }
    hdc_m4_golden_inputs(0U, &meas, &sp);
    st = hdc_controller_init(&ctl, &cfg, &meas);
    if (st != HDC_OK) {
        printf("# hdc_controller_init refused config %u: status %d\n", c, (int)st);
        return 1;
    }
    memset(&cmd, 0, sizeof cmd);
    for (k = 0U; k < HDC_GOLDEN_TICKS; ++k) {
        hdc_m4_golden_inputs(k, &meas, &sp);
        if (hdc_golden_mode[k] == HDC_GOLDEN_MODE_HOLD) {
            st = hdc_controller_hold(&ctl, &cmd);
        } else {
            st = hdc_controller_step(&ctl, &meas, &sp, &cmd);
        }
        print_tick(c, k, st, &ctl, &cmd, &link);
    }
    return 0;
}

static int run_equivalence(void)
{
    unsigned c;
    print_layout();
    printf("H %08lx\n", (unsigned long)input_hash());
    if (input_hash() != HDC_GOLDEN_INPUT_HASH) {
        printf("# the inputs in flash do not hash to the generator's value\n");
        return 1;
    }
    for (c = 0U; c < HDC_GOLDEN_CONFIGS; ++c) {
        if (run_config(c) != 0) {
            return 1;
        }
    }
    printf("E %u %u\n", (unsigned)HDC_GOLDEN_CONFIGS, (unsigned)HDC_GOLDEN_TICKS);
    return 0;
}

/* How much stack below main either run needs (printf's included): what a real part's linker
 * script must reserve. 64 kB painted; QEMU's stack (PSRAM top) has room for it. */
#define STACK_PAINT_BYTES 65536UL

int main(int argc, char **argv)
{
    hdc_m4_stack_probe probe;
    int rc;
    hdc_m4_stack_paint(&probe, STACK_PAINT_BYTES);
    if (argc > 1 && strcmp(argv[1], "bench") == 0) {
        rc = hdc_m4_bench();
        printf("BENCH stack: %lu bytes used below main (peak)\n",
               (unsigned long)hdc_m4_stack_peak(&probe));
        return rc;
    }
    if (argc > 1) {
        printf("usage: image.elf [bench]\n");
        return 2;
    }
    rc = run_equivalence();
    printf("M %lu\n", (unsigned long)hdc_m4_stack_peak(&probe));
    return rc;
}
