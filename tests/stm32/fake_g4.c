/* Register-level fakes of the STM32G474's FDCAN, flash interface and system window watchdog
 * for the host tests of firmware/ports/stm32g474 (see fake_g4.h). The drivers are compiled
 * with HDC_G4_FAKE_BUS=1: each register access calls hdc_g4_bus_read/hdc_g4_bus_write below,
 * which play the part as RM0440 describes it (chapter 44 FDCAN, chapter 3 flash, chapter 43
 * WWDG). The register blocks handed to the drivers are address tokens only; the values live
 * in the arrays of this file. Time is a PCLK1 cycle count the tests (and the port harness's
 * cycle counter, and flash operations) move forward; the WWDG counts it.
 *
 * Test code: it keeps its state in file-scope statics, which the firmware may not. */
#include "fake_g4.h"

#include <stddef.h>
#include <string.h>

#include "fdcan.h"
#include "g4_flash.h"
#include "g4_mmio.h"
#include "g4_regs.h"
#include "wwdg.h"

#define LOG_MAX 512U
#define REG(off) ((off) / 4U)

/* ======================================================================================
 * FDCAN */
enum {
    O_CREL = 0x000, O_ENDN = 0x004, O_DBTP = 0x00C, O_TEST = 0x010, O_RWD = 0x014,
    O_CCCR = 0x018, O_NBTP = 0x01C, O_TSCC = 0x020, O_TSCV = 0x024, O_TOCC = 0x028,
    O_TOCV = 0x02C, O_ECR = 0x040, O_PSR = 0x044, O_TDCR = 0x048, O_IR = 0x050,
    O_RXGFC = 0x080, O_XIDAM = 0x084, O_HPMS = 0x088, O_RXF0S = 0x090, O_RXF0A = 0x094,
    O_RXF1S = 0x098, O_TXBC = 0x0C0, O_TXFQS = 0x0C4, O_TXBRP = 0x0C8, O_TXBAR = 0x0CC,
    O_TXBCR = 0x0D0, O_TXEFS = 0x0E4
};

#define CCCR_CONFIG_BITS 0x0000F3E4UL /* ASM, MON, DAR, TEST, FDOE, BRSE, PXHD, EFBI, TXP, NISO */

static hdc_g4_fdcan_regs can_token;
static uint32_t can_ram_words[HDC_FDCAN_RAM_WORDS];

static struct {
    uint32_t reg[0x100 / 4];
    uint32_t init_lag, init_countdown, init_target;
    int init_stuck;
    uint32_t rx_fl, rx_gi, rx_pi;
    uint32_t tx_put, tx_get, tx_free, tx_pending;
    int bus_off;
    uint32_t protected_violations, cce_refused, ack_errors, txbar_errors, ro_writes,
        bad_access, recoveries_started, tx_cancelled, cancel_errors, lost, filtered, fifo1;
    uint32_t log_len, log_off[LOG_MAX], log_val[LOG_MAX];
} can;

void fake_can_reset(void)
{
    memset(&can, 0, sizeof can);
    memset(can_ram_words, 0xA5, sizeof can_ram_words); /* RAM content is random at power-up */
    can.reg[REG(O_CREL)] = 0x32141218UL;
    can.reg[REG(O_ENDN)] = 0x87654321UL;
    can.reg[REG(O_CCCR)] = HDC_FDCAN_CCCR_INIT; /* RM0440 44.4.7 reset value: INIT = 1 */
    can.reg[REG(O_NBTP)] = 0x06000A03UL;       /* reset value */
    can.reg[REG(O_PSR)] = 0x00000707UL;
    can.tx_free = HDC_FDCAN_TX_BUFFERS;
    can.init_lag = 2U;
    can.init_target = HDC_FDCAN_CCCR_INIT;
}

uint32_t fake_can_peek(uint32_t offset) { return can.reg[REG(offset) % (0x100 / 4)]; }
void fake_can_poke(uint32_t offset, uint32_t value) { can.reg[REG(offset) % (0x100 / 4)] = value; }
uint32_t fake_can_ram(uint32_t word) { return can_ram_words[word % HDC_FDCAN_RAM_WORDS]; }
void fake_can_set_init_lag(uint32_t reads) { can.init_lag = reads; }
void fake_can_set_init_stuck(int stuck) { can.init_stuck = stuck; }

static void apply_init(uint32_t init)
{
    uint32_t *cccr = &can.reg[REG(O_CCCR)];
    if (init != 0U) {
        *cccr |= HDC_FDCAN_CCCR_INIT;
    } else {
        /* leaving INIT clears CCE (RM0440 44.4.7); during bus-off it starts the recovery */
        *cccr &= ~(HDC_FDCAN_CCCR_INIT | HDC_FDCAN_CCCR_CCE);
        if (can.bus_off) {
            can.recoveries_started++;
        }
    }
}

static uint32_t can_rxf0s(void)
{
    return can.rx_fl | (can.rx_gi << 8) | (can.rx_pi << 16) |
           (can.rx_fl == HDC_FDCAN_RX_FIFO_DEPTH ? HDC_FDCAN_RXF0S_F0F : 0U) |
           ((can.reg[REG(O_IR)] & HDC_FDCAN_IR_RF0L) != 0U ? HDC_FDCAN_RXF0S_RF0L : 0U);
}

/* Time passes with every access: a pending INIT change lands after init_lag of them */
static void can_clock(void)
{
    if (can.init_countdown > 0U) {
        if (--can.init_countdown == 0U) {
            apply_init(can.init_target);
        }
    }
}

void fake_can_settle(void)
{
    if (can.init_countdown > 0U) {
        can.init_countdown = 0U;
        apply_init(can.init_target);
    }
}

static uint32_t can_read(uint32_t off)
{
    uint32_t v;
    can_clock();
    switch (off) {
    case O_CCCR:
        return can.reg[REG(O_CCCR)];
    case O_ECR:
        v = can.reg[REG(O_ECR)];
        can.reg[REG(O_ECR)] &= ~(0xFFUL << 16); /* CEL is cleared by reading */
        return v;
    case O_PSR:
        v = can.reg[REG(O_PSR)];
        can.reg[REG(O_PSR)] |= 0x7UL;             /* LEC reads back 7 (no change) */
        return v;
    case O_RXF0S:
        return can_rxf0s();
    case O_TXFQS:
        return can.tx_free | (can.tx_get << 8) | (can.tx_put << 16) |
               (can.tx_free == 0U ? HDC_FDCAN_TXFQS_TFQF : 0U);
    case O_TXBRP:
        return can.tx_pending;
    default:
        return can.reg[REG(off)];
    }
}

static int config_allowed(void)
{
    const uint32_t c = can.reg[REG(O_CCCR)];
    return (c & HDC_FDCAN_CCCR_INIT) != 0U && (c & HDC_FDCAN_CCCR_CCE) != 0U;
}

static void can_write_cccr(uint32_t v)
{
    uint32_t *cccr = &can.reg[REG(O_CCCR)];
    const uint32_t init_now = *cccr & HDC_FDCAN_CCCR_INIT;
    if (((v ^ *cccr) & CCCR_CONFIG_BITS) != 0U) {
        if (config_allowed()) {
            *cccr = (*cccr & ~CCCR_CONFIG_BITS) | (v & CCCR_CONFIG_BITS);
        } else {
            can.protected_violations++;
        }
    }
    /* clock stop: CSA follows CSR at once here */
    *cccr = (*cccr & ~(HDC_FDCAN_CCCR_CSR | HDC_FDCAN_CCCR_CSA)) |
            ((v & HDC_FDCAN_CCCR_CSR) != 0U ? (HDC_FDCAN_CCCR_CSR | HDC_FDCAN_CCCR_CSA) : 0U);
    if ((v & HDC_FDCAN_CCCR_CCE) == 0U) {
        *cccr &= ~HDC_FDCAN_CCCR_CCE;
    } else if (init_now != 0U) {
        *cccr |= HDC_FDCAN_CCCR_CCE;
    } else {
        can.cce_refused++; /* CCE without INIT has no effect */
    }
    if ((v & HDC_FDCAN_CCCR_INIT) != init_now || can.init_countdown > 0U) {
        can.init_target = v & HDC_FDCAN_CCCR_INIT;
        if (can.init_stuck) {
            can.init_countdown = 0U;
        } else if (can.init_lag == 0U) {
            can.init_countdown = 0U;
            apply_init(can.init_target);
        } else {
            can.init_countdown = can.init_lag;
        }
    }
}

static void can_write(uint32_t off, uint32_t v)
{
    uint32_t b;
    can_clock();
    if (can.log_len < LOG_MAX) {
        can.log_off[can.log_len] = off;
        can.log_val[can.log_len] = v;
        can.log_len++;
    }
    switch (off) {
    case O_CCCR:
        can_write_cccr(v);
        break;
    case O_DBTP: case O_TEST: case O_RWD: case O_NBTP: case O_TSCC: case O_TOCC: case O_TDCR:
    case O_RXGFC: case O_XIDAM: case O_TXBC:
        if (config_allowed()) {
            can.reg[REG(off)] = v;
        } else {
            can.protected_violations++;
        }
        break;
    case O_IR:
        can.reg[REG(O_IR)] &= ~v; /* write 1 to clear */
        break;
    case O_RXF0A:
        if (can.rx_fl > 0U && (v & 0x7UL) == can.rx_gi) {
            can.rx_gi = (can.rx_gi + 1U) % HDC_FDCAN_RX_FIFO_DEPTH;
            can.rx_fl--;
        } else {
            can.ack_errors++;
        }
        break;
    case O_TXBAR:
        for (b = 0U; b < 32U; ++b) {
            if ((v & (1UL << b)) == 0U) {
                continue;
            }
            if (b == can.tx_put && can.tx_free > 0U && (can.tx_pending & (1UL << b)) == 0U) {
                can.tx_pending |= 1UL << b;
                can.tx_put = (can.tx_put + 1U) % HDC_FDCAN_TX_BUFFERS;
                can.tx_free--;
            } else {
                can.txbar_errors++;
            }
        }
        break;
    case O_TXBCR:
        if ((v & can.tx_pending) == can.tx_pending) {
            for (b = 0U; b < HDC_FDCAN_TX_BUFFERS; ++b) {
                can.tx_cancelled += (can.tx_pending >> b) & 1U;
            }
            can.tx_pending = 0U;
            can.tx_get = can.tx_put;
            can.tx_free = HDC_FDCAN_TX_BUFFERS;
        } else {
            can.cancel_errors++;
        }
        break;
    case O_CREL: case O_ENDN: case O_TSCV: case O_TOCV: case O_ECR: case O_PSR: case O_HPMS:
    case O_RXF0S: case O_RXF1S: case O_TXFQS: case O_TXBRP: case O_TXEFS:
        can.ro_writes++;
        break;
    default:
        can.reg[REG(off)] = v;
        break;
    }
}

/* Acceptance filtering as RM0440 44.3.? describes it: 0 = FIFO 0, 1 = FIFO 1, -1 = reject;
 * *index = the matching element (-1: none) */
static int filter(uint32_t id, int xtd, int rtr, int *index)
{
    const uint32_t g = can.reg[REG(O_RXGFC)];
    uint32_t i, lss = (g >> 16) & 0x1FUL;
    *index = -1;
    if (rtr && (g & (xtd ? HDC_FDCAN_RXGFC_RRFE : HDC_FDCAN_RXGFC_RRFS)) != 0U) {
        return -1;
    }
    if (!xtd) {
        if (lss > HDC_FDCAN_STD_FILTERS) {
            lss = HDC_FDCAN_STD_FILTERS;
        }
        for (i = 0U; i < lss; ++i) {
            const uint32_t e = can_ram_words[HDC_FDCAN_RAM_STD_FILTER + i];
            const uint32_t sft = e >> 30, sfec = (e >> 27) & 7U;
            const uint32_t id1 = (e >> 16) & 0x7FFU, id2 = e & 0x7FFU;
            int match;
            switch (sft) {
            case 0: match = id >= id1 && id <= id2; break;
            case 1: match = id == id1 || id == id2; break;
            case 2: match = (id & id2) == (id1 & id2); break;
            default: match = 0; break;
            }
            if (!match || sfec == 0U) {
                continue;
            }
            *index = (int)i;
            if (sfec == 3U) {
                return -1;
            }
            return (sfec == 2U || sfec == 6U) ? 1 : 0;
        }
    }
    switch ((g >> (xtd ? 2U : 4U)) & 3U) {
    case 0: return 0;
    case 1: return 1;
    default: return -1;
    }
}

int fake_can_rx_push(uint32_t id, int xtd, int rtr, uint8_t dlc, const uint8_t *data)
{
    int index, dest;
    uint32_t *el, i;
    if ((can.reg[REG(O_CCCR)] & HDC_FDCAN_CCCR_INIT) != 0U) {
        return 3; /* not on the bus */
    }
    dest = filter(id, xtd, rtr, &index);
    if (dest < 0) {
        can.filtered++;
        return 2;
    }
    if (dest == 1) {
        can.fifo1++;
        return 4;
    }
    if (can.rx_fl == HDC_FDCAN_RX_FIFO_DEPTH) { /* blocking mode: the new frame is lost */
        can.lost++;
        can.reg[REG(O_IR)] |= HDC_FDCAN_IR_RF0L;
        return 1;
    }
    el = &can_ram_words[HDC_FDCAN_RAM_RX_FIFO0 + can.rx_pi * HDC_FDCAN_ELEMENT_WORDS];
    el[0] = (xtd ? (HDC_FDCAN_ELEM_XTD | (id & 0x1FFFFFFFUL)) : ((id & 0x7FFUL) << 18)) |
            (rtr ? HDC_FDCAN_ELEM_RTR : 0U);
    el[1] = ((uint32_t)(dlc & 0xFU) << 16) | 0x1234U | (index < 0 ? (1UL << 31) : ((uint32_t)index << 24));
    for (i = 0U; i < 16U; ++i) {
        el[2U + i] = 0U;
    }
    for (i = 0U; i < dlc && i < 8U; ++i) {
        el[2U + i / 4U] |= (uint32_t)data[i] << (8U * (i % 4U));
    }
    can.rx_pi = (can.rx_pi + 1U) % HDC_FDCAN_RX_FIFO_DEPTH;
    can.rx_fl++;
    can.reg[REG(O_IR)] |= HDC_FDCAN_IR_RF0N;
    if (can.rx_fl == HDC_FDCAN_RX_FIFO_DEPTH) {
        can.reg[REG(O_IR)] |= HDC_FDCAN_IR_RF0F;
    }
    return 0;
}

int fake_can_tx_pop(uint32_t *t0, uint32_t *t1, uint32_t *d0, uint32_t *d1)
{
    const uint32_t bit = 1UL << can.tx_get;
    const uint32_t *el;
    if ((can.tx_pending & bit) == 0U || can.bus_off ||
        (can.reg[REG(O_CCCR)] & HDC_FDCAN_CCCR_INIT) != 0U) {
        return 0;
    }
    el = &can_ram_words[HDC_FDCAN_RAM_TX_BUFFER + can.tx_get * HDC_FDCAN_ELEMENT_WORDS];
    *t0 = el[0];
    *t1 = el[1];
    *d0 = el[2];
    *d1 = el[3];
    can.tx_pending &= ~bit;
    can.tx_get = (can.tx_get + 1U) % HDC_FDCAN_TX_BUFFERS;
    can.tx_free++;
    can.reg[REG(O_IR)] |= HDC_FDCAN_IR_TC;
    return 1;
}

void fake_can_bus_off(void)
{
    can.bus_off = 1;
    can.reg[REG(O_ECR)] = (can.reg[REG(O_ECR)] & ~0xFFUL) | 0xF8UL;
    can.reg[REG(O_PSR)] |= HDC_FDCAN_PSR_BO | HDC_FDCAN_PSR_EP | HDC_FDCAN_PSR_EW;
    can.reg[REG(O_IR)] |= HDC_FDCAN_IR_BO;
    can.reg[REG(O_CCCR)] |= HDC_FDCAN_CCCR_INIT; /* the node leaves the bus by itself */
    can.init_countdown = 0U;
}

int fake_can_recovery_done(void)
{
    if (!can.bus_off || (can.reg[REG(O_CCCR)] & HDC_FDCAN_CCCR_INIT) != 0U) {
        return 0; /* nobody started the recovery */
    }
    can.bus_off = 0;
    can.reg[REG(O_ECR)] &= ~0x7FFFUL;
    can.reg[REG(O_PSR)] &= ~(HDC_FDCAN_PSR_BO | HDC_FDCAN_PSR_EP | HDC_FDCAN_PSR_EW);
    can.reg[REG(O_IR)] |= HDC_FDCAN_IR_BO;
    return 1;
}

void fake_can_set_errors(uint32_t tec, uint32_t rec, int rp, uint32_t cel, uint32_t psr_bits)
{
    can.reg[REG(O_ECR)] = (tec & 0xFFU) | ((rec & 0x7FU) << 8) | (rp ? (1UL << 15) : 0U) |
                          ((cel & 0xFFU) << 16);
    can.reg[REG(O_PSR)] = psr_bits;
}

uint32_t fake_can_stat(const char *name)
{
    static const struct { const char *name; const uint32_t *value; } table[] = {
        {"protected_violations", &can.protected_violations}, {"cce_refused", &can.cce_refused},
        {"ack_errors", &can.ack_errors}, {"txbar_errors", &can.txbar_errors},
        {"ro_writes", &can.ro_writes}, {"bad_access", &can.bad_access},
        {"recoveries_started", &can.recoveries_started}, {"tx_cancelled", &can.tx_cancelled},
        {"cancel_errors", &can.cancel_errors}, {"lost", &can.lost}, {"filtered", &can.filtered},
        {"fifo1", &can.fifo1}, {"rx_fill", &can.rx_fl}, {"tx_pending", &can.tx_pending},
        {"tx_free", &can.tx_free}};
    size_t i;
    for (i = 0U; i < sizeof table / sizeof table[0]; ++i) {
        if (strcmp(name, table[i].name) == 0) {
            return *table[i].value;
        }
    }
    return 0xDEADBEEFUL;
}

uint32_t fake_can_log_len(void) { return can.log_len; }
uint32_t fake_can_log_offset(uint32_t i) { return i < can.log_len ? can.log_off[i] : 0xFFFFFFFFUL; }
uint32_t fake_can_log_value(uint32_t i) { return i < can.log_len ? can.log_val[i] : 0U; }

/* ---- driver through the fake ---- */
static hdc_fdcan drv;

int h_can_timing(uint32_t kernel_hz, uint32_t bitrate, uint32_t sp_permille, uint32_t *prescaler,
                 uint32_t *tseg1, uint32_t *tseg2, uint32_t *sjw)
{
    hdc_fdcan_bit_timing t;
    const int st = hdc_fdcan_timing_for(kernel_hz, bitrate, (uint16_t)sp_permille, &t);
    if (st == HDC_FDCAN_OK) {
        *prescaler = t.prescaler;
        *tseg1 = t.tseg1;
        *tseg2 = t.tseg2;
        *sjw = t.sjw;
    }
    return st;
}

int h_can_init(const uint16_t *ids, uint32_t count, uint32_t kernel_hz, uint32_t bitrate,
               int disable_retransmission)
{
    hdc_fdcan_config cfg;
    int st = hdc_fdcan_timing_for(kernel_hz, bitrate, 800U, &cfg.timing);
    if (st != HDC_FDCAN_OK) {
        return st;
    }
    cfg.std_ids = ids;
    cfg.std_id_count = (uint8_t)(count > 255U ? 255U : count);
    cfg.disable_retransmission = disable_retransmission != 0;
    return hdc_fdcan_init(&drv, &can_token, can_ram_words, &cfg);
}

void h_can_isr(void) { hdc_fdcan_isr(&drv); }
hdc_fdcan *h_can_driver(void);
hdc_fdcan *h_can_driver(void) { return &drv; }

int h_can_receive(uint32_t *id, uint8_t *dlc, uint8_t *data)
{
    hdc_fdcan_frame f;
    if (!hdc_fdcan_receive(&drv, &f)) {
        return 0;
    }
    *id = f.id;
    *dlc = f.dlc;
    memcpy(data, f.data, 8U);
    return 1;
}

int h_can_send(uint32_t id, uint8_t dlc, const uint8_t *data)
{
    hdc_fdcan_frame f;
    f.id = id;
    f.dlc = dlc;
    memcpy(f.data, data, 8U);
    return hdc_fdcan_send(&drv, &f);
}

uint32_t h_can_tx_free(void) { return hdc_fdcan_tx_free(&drv); }
void h_can_service(void) { hdc_fdcan_service(&drv); }

uint32_t h_can_stat(const char *name)
{
    const hdc_fdcan_counters *c = &drv.counters;
    const hdc_fdcan_errors *e = &drv.errors;
    if (strcmp(name, "rx_frames") == 0) return c->rx_frames;
    if (strcmp(name, "rx_ring_overruns") == 0) return c->rx_ring_overruns;
    if (strcmp(name, "rx_fifo_lost") == 0) return c->rx_fifo_lost;
    if (strcmp(name, "rx_fifo_full") == 0) return c->rx_fifo_full;
    if (strcmp(name, "rx_rejected") == 0) return c->rx_rejected;
    if (strcmp(name, "bus_off_events") == 0) return c->bus_off_events;
    if (strcmp(name, "error_passive_events") == 0) return c->error_passive_events;
    if (strcmp(name, "warning_events") == 0) return c->warning_events;
    if (strcmp(name, "bus_off_recoveries") == 0) return c->bus_off_recoveries;
    if (strcmp(name, "tx_frames") == 0) return c->tx_frames;
    if (strcmp(name, "tx_fifo_full") == 0) return c->tx_fifo_full;
    if (strcmp(name, "tx_bus_off_drops") == 0) return c->tx_bus_off_drops;
    if (strcmp(name, "protocol_errors") == 0) return c->protocol_errors;
    if (strcmp(name, "tec") == 0) return e->tec;
    if (strcmp(name, "rec") == 0) return e->rec;
    if (strcmp(name, "rx_error_passive") == 0) return e->rx_error_passive;
    if (strcmp(name, "error_passive") == 0) return e->error_passive;
    if (strcmp(name, "warning") == 0) return e->warning;
    if (strcmp(name, "bus_off") == 0) return e->bus_off;
    if (strcmp(name, "last_error_code") == 0) return e->last_error_code;
    if (strcmp(name, "recovering") == 0) return drv.recovering;
    return 0xDEADBEEFUL;
}

/* ======================================================================================
 * Flash interface and the whole 512 KiB array (RM0440 chapter 3), with write protection, an
 * ECC model and power cuts.
 *
 * The array is flash_words[]: offset 0 is 0x08000000. Pages are 2 KiB (DBANK = 1: bank 1
 * pages 0-127, bank 2 pages 128-255 as global numbers) or 4 KiB (DBANK = 0). Every page starts
 * "not erased" (0x5A bytes) unless a test writes it.
 * - Guard: erases and programs outside [guard_lo, guard_hi) are counted (erase_outside,
 *   program_outside) and not done: a test names what the code under test may write (the
 *   store's 8 KiB by default) and any other write is a finding.
 * - WRP: a protected page refuses erase and program with WRPERR (RM0440 3.5.2, set here per
 *   page instead of by option-byte ranges).
 * - ECC: each double word has a "torn" flag (data and ECC disagree), left by a power cut
 *   during its program or its page's erase. The ECC-safe load (hdc_g4_ecc_load, below)
 *   raises the "NMI" for it: FLASH_ECCR gets ECCD, BK_ECC and ADDR_ECC as the part sets them,
 *   and the port's handler (hdc_g4_flash_ecc_nmi) decides on a stacked frame. A plain bus read
 *   of a torn double word is counted as an unhandled NMI (the part would hang).
 * - Power cut: after `cut_after` operations (page erases, double-word programs) the next one
 *   is cut, half done if `tear` (erase: the page's first half erased, the second half torn;
 *   program: the low word programmed, the double word torn) or not at all; from then the
 *   part is dead: nothing reaches the array, every operation fails with OPERR. A test then
 *   "powers on" again (fake_flash_power_on) on the array as the cut left it.
 * - Log: every operation that reached the array, in order (kind, offset, CR of an erase). */
#define FL_WORDS (0x80000U / 4U)
#define FL_STORE_OFFSET 0x7E000UL
#define FL_LOG_MAX 16384U
#define FL_BANK_BYTES 0x40000UL
enum { F_ACR = 0x00, F_KEYR = 0x08, F_SR = 0x10, F_CR = 0x14, F_ECCR = 0x18, F_OPTR = 0x20 };
enum { OP_ERASE = 1, OP_PROGRAM = 2 };
/* where the fake's "ECC-safe load" is, for the stacked PC of its NMI (any two values) */
#define FAKE_LOAD_PC 0x08001000UL
#define FAKE_LOAD_END 0x08001006UL

static hdc_g4_flash_regs flash_token;
static uint32_t flash_words[FL_WORDS];
static uint8_t flash_torn[FL_WORDS / 2U];

static struct {
    uint32_t reg[0x40 / 4];
    int dual_bank;
    uint8_t wrp[256];
    uint32_t key_state;
    int locked_out, latch_valid, stuck;
    uint32_t latch_word, latch_value, busy_reads, busy_left;
    uint32_t erases, programs, pgserr, pgaerr, progerr, wrperr, bad_access, erase_outside,
        program_outside, cache_resets, cache_reset_misuse, key_errors, writes_while_locked,
        writes_while_busy, unlocks, relocks;
    uint32_t erase_us, program_us; /* time an erase / a double word takes (0: none) */
    uint32_t guard_lo, guard_hi;
    uint32_t ops, cut_after, dead, after_cut, torn_ops;
    int cut_armed, cut_tear;
    uint32_t ecc_loads, ecc_nmis, fatal_nmis, unsafe_reads;
    uint32_t log_len, log_kind[FL_LOG_MAX], log_off[FL_LOG_MAX], log_cr[FL_LOG_MAX];
} fl;

static void fl_set_geometry(int dual_bank)
{
    fl.dual_bank = dual_bank;
    fl.reg[REG(F_OPTR)] = 0xFFEFF8AAUL & ~HDC_FLASH_OPTR_DBANK;
    if (dual_bank) {
        fl.reg[REG(F_OPTR)] |= HDC_FLASH_OPTR_DBANK;
    }
}

/* The registers after a reset of the part; the array, WRP and geometry stay. */
static void fl_registers_at_reset(void)
{
    memset(fl.reg, 0, sizeof fl.reg);
    fl.reg[REG(F_ACR)] = 0x00000600UL | HDC_FLASH_ACR_PRFTEN | 4U; /* caches on, 4 WS */
    fl.reg[REG(F_CR)] = HDC_FLASH_CR_LOCK | (1UL << 30);            /* LOCK, OPTLOCK */
    fl_set_geometry(fl.dual_bank);
    fl.key_state = 0U;
    fl.locked_out = 0;
    fl.latch_valid = 0;
    fl.busy_left = 0U;
}

void fake_flash_reset(int dual_bank)
{
    memset(&fl, 0, sizeof fl);
    memset(flash_words, 0x5A, sizeof flash_words); /* not erased */
    memset(flash_torn, 0, sizeof flash_torn);
    fl.dual_bank = dual_bank;
    fl_registers_at_reset();
    fl.busy_reads = 3U;
    fl.guard_lo = FL_STORE_OFFSET;
    fl.guard_hi = 0x80000UL;
}

/* Power back: the array as the cut left it, the registers at reset; a cut armed but not
 * yet reached stays armed (it may be meant for this power-on's own writes). */
void fake_flash_power_on(void)
{
    fl_registers_at_reset();
    fl.dead = 0U;
    fl.stuck = 0;
}

uint8_t fake_flash_byte(uint32_t offset)
{
    return fake_flash_abs_byte(FL_STORE_OFFSET + (offset % 0x2000U));
}

void fake_flash_set_byte(uint32_t offset, uint8_t value)
{
    fake_flash_set_abs_byte(FL_STORE_OFFSET + (offset % 0x2000U), value);
}

uint8_t fake_flash_abs_byte(uint32_t offset)
{
    offset %= FL_WORDS * 4U;
    return (uint8_t)(flash_words[offset / 4U] >> (8U * (offset % 4U)));
}

void fake_flash_set_abs_byte(uint32_t offset, uint8_t value)
{
    uint32_t *w;
    offset %= FL_WORDS * 4U;
    w = &flash_words[offset / 4U];
    *w = (*w & ~(0xFFUL << (8U * (offset % 4U)))) | ((uint32_t)value << (8U * (offset % 4U)));
}

void fake_flash_write(uint32_t offset, const uint8_t *data, uint32_t len)
{
    uint32_t i;
    for (i = 0U; i < len && offset + i < FL_WORDS * 4U; ++i) {
        fake_flash_set_abs_byte(offset + i, data[i]);
        flash_torn[(offset + i) / 8U] = 0U;
    }
}

void fake_flash_read(uint32_t offset, uint8_t *out, uint32_t len)
{
    uint32_t i;
    for (i = 0U; i < len; ++i) {
        out[i] = fake_flash_abs_byte(offset + i);
    }
}

static uint32_t snap_words[FL_WORDS];
static uint8_t snap_torn[FL_WORDS / 2U];

void fake_flash_snapshot(void)
{
    memcpy(snap_words, flash_words, sizeof flash_words);
    memcpy(snap_torn, flash_torn, sizeof flash_torn);
}

void fake_flash_restore(void)
{
    const int dual = fl.dual_bank;
    const uint32_t lo = fl.guard_lo, hi = fl.guard_hi, busy = fl.busy_reads;
    memcpy(flash_words, snap_words, sizeof flash_words);
    memcpy(flash_torn, snap_torn, sizeof flash_torn);
    memset(&fl, 0, sizeof fl);
    fl.dual_bank = dual;
    fl_registers_at_reset();
    fl.guard_lo = lo;
    fl.guard_hi = hi;
    fl.busy_reads = busy;
}

void fake_flash_set_torn(uint32_t offset, int torn) { flash_torn[(offset % (FL_WORDS * 4U)) / 8U] = torn ? 1U : 0U; }
int fake_flash_torn(uint32_t offset) { return flash_torn[(offset % (FL_WORDS * 4U)) / 8U]; }
void fake_flash_set_guard(uint32_t lo, uint32_t hi) { fl.guard_lo = lo; fl.guard_hi = hi; }
void fake_flash_cut_after(uint32_t ops, int tear)
{
    fl.ops = 0U;
    fl.cut_after = ops;
    fl.cut_tear = tear;
    fl.cut_armed = 1;
}
uint32_t fake_flash_log_len(void) { return fl.log_len; }
uint32_t fake_flash_log_kind(uint32_t i) { return i < fl.log_len ? fl.log_kind[i] : 0U; }
uint32_t fake_flash_log_offset(uint32_t i) { return i < fl.log_len ? fl.log_off[i] : 0xFFFFFFFFUL; }
uint32_t fake_flash_log_cr(uint32_t i) { return i < fl.log_len ? fl.log_cr[i] : 0U; }
void fake_flash_clear_log(void) { fl.log_len = 0U; }

void fake_flash_protect_page(uint32_t global_page) { fl.wrp[global_page % 256U] = 1U; }
void fake_flash_set_op_time_us(uint32_t erase_us, uint32_t program_us)
{
    fl.erase_us = erase_us;
    fl.program_us = program_us;
}
void fake_flash_set_busy_reads(uint32_t reads) { fl.busy_reads = reads; }
void fake_flash_set_stuck_busy(int stuck) { fl.stuck = stuck; }
void fake_flash_poke_sr(uint32_t bits) { fl.reg[REG(F_SR)] |= bits; }
uint32_t fake_flash_peek(uint32_t offset) { return fl.reg[REG(offset) % (0x40 / 4)]; }

static uint32_t fl_page_size(void) { return fl.dual_bank ? 2048U : 4096U; }

static uint32_t fl_global_page_of_word(uint32_t word)
{
    return (word * 4U) / fl_page_size();
}

static int fl_busy(void) { return fl.stuck || fl.busy_left > 0U; }

static void fl_log(uint32_t kind, uint32_t offset, uint32_t cr)
{
    if (fl.log_len < FL_LOG_MAX) {
        fl.log_kind[fl.log_len] = kind;
        fl.log_off[fl.log_len] = offset;
        fl.log_cr[fl.log_len] = cr;
        fl.log_len++;
    }
}

/* An operation is about to reach the array: 0 do it, 1 tear it (and die), 2 drop it (dead). */
static int fl_power(void)
{
    if (fl.dead) {
        fl.after_cut++;
        return 2;
    }
    if (fl.cut_armed && fl.ops >= fl.cut_after) {
        fl.dead = 1U;
        fl.cut_armed = 0;
        if (fl.cut_tear) {
            fl.torn_ops++;
            return 1;
        }
        fl.after_cut++;
        return 2;
    }
    fl.ops++;
    return 0;
}

static int fl_guarded(uint32_t offset, uint32_t len)
{
    return offset >= fl.guard_lo && offset + len <= fl.guard_hi;
}

static void fl_start(uint32_t cr)
{
    const uint32_t errors = fl.reg[REG(F_SR)] & HDC_FLASH_SR_ERRORS;
    uint32_t page, first, w, half;
    int power;
    if (errors != 0U || (cr & HDC_FLASH_CR_PG) != 0U || (cr & HDC_FLASH_CR_PER) == 0U) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_PGSERR;
        fl.pgserr++;
        return;
    }
    page = (cr >> HDC_FLASH_CR_PNB_POS) & HDC_FLASH_CR_PNB_MASK;
    if (fl.dual_bank && (cr & HDC_FLASH_CR_BKER) != 0U) {
        page += 128U;
    }
    if (fl.wrp[page] != 0U) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_WRPERR;
        fl.wrperr++;
        return;
    }
    first = page * fl_page_size();
    if (!fl_guarded(first, fl_page_size())) {
        fl.erase_outside++; /* would have erased what the test said must stay */
        return;
    }
    power = fl_power();
    if (power == 2) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_OPERR;
        return;
    }
    fl_log(OP_ERASE, first, cr);
    half = (power == 1) ? fl_page_size() / 8U : fl_page_size() / 4U; /* words erased */
    for (w = 0U; w < fl_page_size() / 4U; ++w) {
        if (w < half) {
            flash_words[first / 4U + w] = 0xFFFFFFFFUL;
            flash_torn[(first / 4U + w) / 2U] = 0U;
        } else {
            flash_torn[(first / 4U + w) / 2U] = 1U; /* the cut caught these cells mid-erase */
        }
    }
    fl.erases++;
    fl.busy_left = fl.busy_reads;
    fake_clock_advance_us(fl.erase_us); /* the CPU polls BSY meanwhile */
}

static void fl_write_reg(uint32_t off, uint32_t v)
{
    uint32_t *r = &fl.reg[REG(off)];
    switch (off) {
    case F_KEYR:
        if (fl.locked_out) {
            fl.key_errors++;
        } else if (fl.key_state == 0U && v == HDC_FLASH_KEY1) {
            fl.key_state = 1U;
        } else if (fl.key_state == 1U && v == HDC_FLASH_KEY2) {
            fl.key_state = 0U;
            fl.reg[REG(F_CR)] &= ~HDC_FLASH_CR_LOCK;
            fl.unlocks++;
        } else {
            fl.locked_out = 1; /* RM0440 3.3.5: a wrong sequence locks CR until reset */
            fl.key_errors++;
        }
        break;
    case F_SR:
        *r &= ~(v & (HDC_FLASH_SR_ERRORS | HDC_FLASH_SR_EOP));
        break;
    case F_ECCR: /* ECCD, ECCC: write 1 to clear; ECCCIE: read/write; the rest read-only */
        *r = (*r & ~(v & (HDC_FLASH_ECCR_ECCD | HDC_FLASH_ECCR_ECCC)) & ~HDC_FLASH_ECCR_ECCCIE) |
             (v & HDC_FLASH_ECCR_ECCCIE);
        break;
    case F_CR:
        if ((*r & HDC_FLASH_CR_LOCK) != 0U) {
            fl.writes_while_locked++;
            break;
        }
        if (fl_busy()) {
            fl.writes_while_busy++;
        }
        if ((v & HDC_FLASH_CR_LOCK) != 0U) {
            fl.relocks++;
        }
        *r = v & ~HDC_FLASH_CR_STRT;
        if ((v & HDC_FLASH_CR_STRT) != 0U) {
            fl_start(v);
        }
        break;
    case F_ACR:
        if ((v & HDC_FLASH_ACR_DCRST) != 0U) {
            if ((v & HDC_FLASH_ACR_DCEN) == 0U) {
                fl.cache_resets++;
            } else {
                fl.cache_reset_misuse++;
            }
        }
        *r = v;
        break;
    case F_OPTR:
        fl.bad_access++;
        break;
    default:
        *r = v;
        break;
    }
}

static uint32_t fl_read_reg(uint32_t off)
{
    if (off == F_SR) {
        const uint32_t v = fl.reg[REG(F_SR)] | (fl_busy() ? HDC_FLASH_SR_BSY : 0U);
        if (fl.busy_left > 0U) {
            fl.busy_left--;
        }
        return v;
    }
    return fl.reg[REG(off)];
}

static void fl_write_mem(uint32_t word, uint32_t v)
{
    const uint32_t cr = fl.reg[REG(F_CR)];
    uint32_t d;
    int power;
    if ((cr & HDC_FLASH_CR_PG) == 0U || (cr & HDC_FLASH_CR_LOCK) != 0U ||
        (fl.reg[REG(F_SR)] & HDC_FLASH_SR_ERRORS) != 0U) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_PGSERR; /* a write without PG (RM0440 3.7.5) */
        fl.pgserr++;
        fl.latch_valid = 0;
        return;
    }
    if (fl_busy()) {
        fl.writes_while_busy++;
    }
    if (!fl.latch_valid) {
        if ((word % 2U) != 0U) {
            fl.reg[REG(F_SR)] |= HDC_FLASH_SR_PGAERR;
            fl.pgaerr++;
            return;
        }
        fl.latch_valid = 1;
        fl.latch_word = word;
        fl.latch_value = v;
        return;
    }
    fl.latch_valid = 0;
    if (word != fl.latch_word + 1U) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_PGAERR;
        fl.pgaerr++;
        return;
    }
    d = fl.latch_word;
    if (fl.wrp[fl_global_page_of_word(d)] != 0U) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_WRPERR;
        fl.wrperr++;
        return;
    }
    if (!fl_guarded(d * 4U, 8U)) {
        fl.program_outside++;
        return;
    }
    if ((flash_words[d] != 0xFFFFFFFFUL || flash_words[d + 1U] != 0xFFFFFFFFUL ||
         flash_torn[d / 2U] != 0U) && !(fl.latch_value == 0U && v == 0U)) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_PROGERR; /* RM0440 3.7.5 PROGERR */
        fl.progerr++;
        return;
    }
    power = fl_power();
    if (power == 2) {
        fl.reg[REG(F_SR)] |= HDC_FLASH_SR_OPERR;
        return;
    }
    fl_log(OP_PROGRAM, d * 4U, 0U);
    flash_words[d] &= fl.latch_value;
    if (power == 1) {
        flash_torn[d / 2U] = 1U; /* the second word never made it; ECC disagrees */
    } else {
        flash_words[d + 1U] &= v;
    }
    fl.programs++;
    fl.busy_left = fl.busy_reads;
    fake_clock_advance_us(fl.program_us);
}

/* A plain read of the array (not the ECC-safe load): a torn double word is an NMI nobody
 * handles on the part. */
static uint32_t fl_read_mem(uint32_t word)
{
    if (flash_torn[word / 2U] != 0U) {
        fl.unsafe_reads++;
        fl.fatal_nmis++;
    }
    return flash_words[word];
}

/* The port's ECC-safe load, played by the fake: the word, or the NMI of a torn double word
 * delivered to the port's handler on a stacked frame. */
uint64_t hdc_g4_ecc_load(const volatile uint32_t *addr)
{
    const uintptr_t a = (uintptr_t)addr;
    const uintptr_t base = (uintptr_t)flash_words;
    uint32_t off, eccr, frame[8];
    fl.ecc_loads++;
    if (a < base || a >= base + sizeof flash_words || ((a - base) % 4U) != 0U) {
        fl.bad_access++;
        return 0xFFFFFFFFULL;
    }
    off = (uint32_t)(a - base);
    if (flash_torn[off / 8U] == 0U) {
        return flash_words[off / 4U];
    }
    fl.ecc_nmis++;
    /* RM0440 3.3.9: ECCD, the bank and the double word's byte offset within it */
    eccr = HDC_FLASH_ECCR_ECCD | (fl.reg[REG(F_ECCR)] & HDC_FLASH_ECCR_ECCCIE);
    if (fl.dual_bank && off >= FL_BANK_BYTES) {
        eccr |= HDC_FLASH_ECCR_BK_ECC | ((off - FL_BANK_BYTES) & ~7UL & HDC_FLASH_ECCR_ADDR_MASK);
    } else {
        eccr |= (off & ~7UL) & HDC_FLASH_ECCR_ADDR_MASK;
    }
    fl.reg[REG(F_ECCR)] = eccr;
    frame[0] = (uint32_t)a;          /* r0: the address (truncated: only its register slot) */
    frame[1] = 0U;                   /* r1: the routine's "no error" */
    frame[2] = frame[3] = frame[4] = frame[5] = 0U;
    frame[6] = FAKE_LOAD_PC + 2U;    /* after the ldr: the dsb */
    frame[7] = 0x01000000UL;         /* xPSR: Thumb */
    if (!hdc_g4_flash_ecc_nmi(&flash_token, frame, FAKE_LOAD_PC, FAKE_LOAD_END)) {
        fl.fatal_nmis++;             /* the part would stop here for good */
        return flash_words[off / 4U];
    }
    return (uint64_t)frame[0] | ((uint64_t)frame[1] << 32);
}

/* The NMI handler's decision on a frame the test makes (every case it must refuse). */
int h_ecc_nmi(uint32_t eccr, uint32_t pc, uint32_t *frame_out)
{
    uint32_t frame[8] = {0x1234U, 0U, 0U, 0U, 0U, 0U, 0U, 0x01000000UL};
    int handled;
    frame[6] = pc;
    fl.reg[REG(F_ECCR)] = eccr;
    handled = hdc_g4_flash_ecc_nmi(&flash_token, frame, FAKE_LOAD_PC, FAKE_LOAD_END) ? 1 : 0;
    memcpy(frame_out, frame, sizeof frame);
    return handled;
}

uint32_t fake_flash_stat(const char *name)
{
    static const struct { const char *name; const uint32_t *value; } table[] = {
        {"erases", &fl.erases}, {"programs", &fl.programs}, {"pgserr", &fl.pgserr},
        {"pgaerr", &fl.pgaerr}, {"progerr", &fl.progerr}, {"wrperr", &fl.wrperr},
        {"bad_access", &fl.bad_access}, {"erase_outside", &fl.erase_outside},
        {"program_outside", &fl.program_outside},
        {"cache_resets", &fl.cache_resets}, {"cache_reset_misuse", &fl.cache_reset_misuse},
        {"key_errors", &fl.key_errors}, {"writes_while_locked", &fl.writes_while_locked},
        {"writes_while_busy", &fl.writes_while_busy}, {"unlocks", &fl.unlocks},
        {"relocks", &fl.relocks}, {"ops", &fl.ops}, {"dead", &fl.dead},
        {"after_cut", &fl.after_cut}, {"torn_ops", &fl.torn_ops}, {"ecc_loads", &fl.ecc_loads},
        {"ecc_nmis", &fl.ecc_nmis}, {"fatal_nmis", &fl.fatal_nmis},
        {"unsafe_reads", &fl.unsafe_reads}};
    size_t i;
    for (i = 0U; i < sizeof table / sizeof table[0]; ++i) {
        if (strcmp(name, table[i].name) == 0) {
            return *table[i].value;
        }
    }
    return 0xDEADBEEFUL;
}

/* ---- backend through the hdc_flash interface ---- */
static hdc_g4_flash flash_state;
static hdc_flash medium;

int h_flash_open(uint32_t region_offset, uint32_t region_size, uint32_t poll_limit,
                 uint32_t *page_size, uint32_t *page_count, uint32_t *write_unit)
{
    const int st = hdc_g4_flash_open(&flash_state, &flash_token,
                                     &flash_words[(region_offset % (FL_WORDS * 4U)) / 4U],
                                     region_offset, region_size, poll_limit, &medium);
    if (st == HDC_FLASH_OK) {
        *page_size = medium.page_size;
        *page_count = medium.page_count;
        *write_unit = medium.write_unit;
    }
    return st;
}

int h_flash_open_window(uint32_t region_offset, uint32_t region_size, uint32_t write_offset,
                        uint32_t write_size, uint32_t poll_limit, uint32_t *page_size,
                        uint32_t *page_count)
{
    const int st = hdc_g4_flash_open_window(&flash_state, &flash_token,
                                            &flash_words[(region_offset % (FL_WORDS * 4U)) / 4U],
                                            region_offset, region_size, write_offset, write_size,
                                            poll_limit, &medium);
    if (st == HDC_FLASH_OK) {
        *page_size = medium.page_size;
        *page_count = medium.page_count;
    }
    return st;
}

int h_flash_read(uint32_t offset, uint8_t *dst, uint32_t len)
{
    return medium.ops->read(medium.ctx, offset, dst, len);
}

int h_flash_erase(uint32_t page) { return medium.ops->erase_page(medium.ctx, page); }

int h_flash_program(uint32_t offset, const uint8_t *src, uint32_t len)
{
    return medium.ops->program(medium.ctx, offset, src, len);
}

uint32_t h_flash_last_error_flags(void) { return flash_state.last_error_flags; }
uint32_t h_flash_ecc_errors(void) { return flash_state.ecc_errors; }
hdc_g4_flash_regs *h_flash_regs_token(void); /* for the harnesses */
volatile uint32_t *h_flash_region(void);
volatile uint32_t *h_flash_array(void);
const hdc_flash *h_flash_medium(void);
hdc_g4_flash_regs *h_flash_regs_token(void) { return &flash_token; }
volatile uint32_t *h_flash_region(void) { return &flash_words[FL_STORE_OFFSET / 4U]; }
volatile uint32_t *h_flash_array(void) { return flash_words; }
const hdc_flash *h_flash_medium(void) { return &medium; }

/* ======================================================================================
 * Time and the system window watchdog (RM0440 chapter 43)
 *
 * The 7-bit counter steps down once every 4096 x 2^WDGTB PCLK1 cycles and free-runs, enabled
 * or not (43.3.3); the prescaler is not reset by a write, so the first step after a refresh
 * comes anywhere within one step (its phase is a parameter of fake_wwdg_reset). With WDGA = 1
 * a reset follows when the counter steps from 0x40 to 0x3F (late), when WWDG_CR is written
 * while the counter is above W (early: the comparator CMP = T[6:0] > W[6:0] of the block
 * diagram, 43.3.1), or when T6 is written 0 (43.3.3 note). A reset puts the WWDG back to its
 * reset values (WDGA = 0, T = 0x7F, W = 0x7F, WDGTB = 0) and marks the part as in reset until
 * the harness has rebooted it (fake_wwdg_ack_reset): writes meanwhile are counted, not done. */
enum { W_CR = 0x00, W_CFR = 0x04, W_SR = 0x08 };
enum { CAUSE_NONE = 0, CAUSE_EARLY = 1, CAUSE_LATE = 2, CAUSE_SOFTWARE = 3 };

static hdc_g4_wwdg_regs wwdg_token;

static struct {
    uint32_t now;          /* PCLK1 cycles, wrapping */
    uint32_t prescaler;    /* cycles into the current counter step */
    uint32_t wdga, counter, cfr, sr;
    uint32_t in_reset, resets, cause, reset_at, refresh_at;
    uint32_t refreshes, early, late, software, writes_in_reset, bad_writes, ewif_sets, enables;
    uint32_t log_len, log_off[LOG_MAX], log_val[LOG_MAX];
} wd;

static void wd_registers_at_reset(void)
{
    wd.wdga = 0U;
    wd.counter = 0x7FU;
    wd.cfr = 0x7FU;
    wd.sr = 0U;
}

void fake_wwdg_reset(uint32_t prescaler_phase)
{
    memset(&wd, 0, sizeof wd);
    wd_registers_at_reset();
    wd.prescaler = prescaler_phase % (HDC_WWDG_PRESCALER_BASE << HDC_WWDG_WDGTB_MAX);
}

static void wd_system_reset(uint32_t cause)
{
    wd.resets++;
    wd.cause = cause;
    wd.reset_at = wd.now;
    wd.in_reset = 1U;
    wd_registers_at_reset();
}

static uint32_t wd_step_cycles(void)
{
    return HDC_WWDG_PRESCALER_BASE << ((wd.cfr & HDC_WWDG_CFR_WDGTB_MASK) >> HDC_WWDG_CFR_WDGTB_POS);
}

void fake_clock_advance(uint32_t cycles)
{
    while (cycles > 0U) {
        const uint32_t step = wd_step_cycles();
        const uint32_t left = step > wd.prescaler ? step - wd.prescaler : 0U;
        if (cycles < left) {
            wd.prescaler += cycles;
            wd.now += cycles;
            return;
        }
        cycles -= left;
        wd.now += left;
        wd.prescaler = 0U;
        if (wd.counter == 0x40U && wd.wdga != 0U) {
            wd.late++;
            wd_system_reset(CAUSE_LATE); /* T6 cleared: 0x40 -> 0x3F */
            continue;
        }
        wd.counter = (wd.counter - 1U) & HDC_WWDG_CR_T_MASK;
        if (wd.counter == 0x40U) {
            wd.sr |= HDC_WWDG_SR_EWIF; /* early wakeup (EWI is not enabled by the port) */
            wd.ewif_sets++;
        }
    }
}

void fake_clock_advance_us(uint32_t us)
{
    uint32_t i;
    for (i = 0U; i < us; ++i) {
        fake_clock_advance(170U);
    }
}

uint32_t fake_clock_now(void) { return wd.now; }

uint32_t fake_wwdg_peek(uint32_t offset)
{
    switch (offset) {
    case W_CR: return (wd.wdga != 0U ? HDC_WWDG_CR_WDGA : 0U) | wd.counter;
    case W_CFR: return wd.cfr;
    case W_SR: return wd.sr;
    default: return 0xDEADBEEFUL;
    }
}

uint32_t fake_wwdg_counter(void) { return wd.counter; }
uint32_t fake_wwdg_resets(void) { return wd.resets; }
uint32_t fake_wwdg_last_cause(void) { return wd.cause; }
uint32_t fake_wwdg_last_reset_at(void) { return wd.reset_at; }
uint32_t fake_wwdg_last_refresh_at(void) { return wd.refresh_at; }
void fake_wwdg_ack_reset(void) { wd.in_reset = 0U; }

static void wd_write(uint32_t off, uint32_t v)
{
    if (wd.log_len < LOG_MAX) {
        wd.log_off[wd.log_len] = off;
        wd.log_val[wd.log_len] = v;
        wd.log_len++;
    }
    if (wd.in_reset != 0U) {
        wd.writes_in_reset++; /* the CPU is in reset: nothing it does reaches the part */
        return;
    }
    switch (off) {
    case W_CR: {
        const uint32_t enabled = wd.wdga | (v & HDC_WWDG_CR_WDGA);
        if ((v & ~(HDC_WWDG_CR_WDGA | HDC_WWDG_CR_T_MASK)) != 0U) {
            wd.bad_writes++;
        }
        if (enabled != 0U && (v & HDC_WWDG_CR_T6) == 0U) {
            wd.software++;
            wd_system_reset(CAUSE_SOFTWARE);
        } else if (wd.wdga != 0U && wd.counter > (wd.cfr & HDC_WWDG_CFR_W_MASK)) {
            wd.early++;
            wd_system_reset(CAUSE_EARLY);
        } else {
            if (wd.wdga == 0U && enabled != 0U) {
                wd.enables++;
            } else if (enabled != 0U) {
                wd.refreshes++;
            }
            wd.wdga = enabled; /* WDGA: set by software, cleared by reset only */
            wd.counter = v & HDC_WWDG_CR_T_MASK;
            wd.refresh_at = wd.now;
        }
        break;
    }
    case W_CFR:
        if ((v & ~(HDC_WWDG_CFR_W_MASK | HDC_WWDG_CFR_EWI | HDC_WWDG_CFR_WDGTB_MASK)) != 0U) {
            wd.bad_writes++;
        }
        wd.cfr = v & (HDC_WWDG_CFR_W_MASK | HDC_WWDG_CFR_EWI | HDC_WWDG_CFR_WDGTB_MASK);
        break;
    case W_SR:
        wd.sr &= v; /* EWIF: rc_w0 */
        break;
    default:
        wd.bad_writes++;
        break;
    }
}

static uint32_t wd_read(uint32_t off)
{
    return off <= W_SR ? fake_wwdg_peek(off) : 0U;
}

uint32_t fake_wwdg_stat(const char *name)
{
    static const struct { const char *name; const uint32_t *value; } table[] = {
        {"refreshes", &wd.refreshes}, {"early", &wd.early}, {"late", &wd.late},
        {"software", &wd.software}, {"writes_in_reset", &wd.writes_in_reset},
        {"bad_writes", &wd.bad_writes}, {"ewif_sets", &wd.ewif_sets}, {"enables", &wd.enables},
        {"wdga", &wd.wdga}, {"in_reset", &wd.in_reset}};
    size_t i;
    for (i = 0U; i < sizeof table / sizeof table[0]; ++i) {
        if (strcmp(name, table[i].name) == 0) {
            return *table[i].value;
        }
    }
    return 0xDEADBEEFUL;
}

uint32_t fake_wwdg_log_len(void) { return wd.log_len; }
uint32_t fake_wwdg_log_offset(uint32_t i) { return i < wd.log_len ? wd.log_off[i] : 0xFFFFFFFFUL; }
uint32_t fake_wwdg_log_value(uint32_t i) { return i < wd.log_len ? wd.log_val[i] : 0U; }

/* ---- the WWDG driver and the sequence monitor through the fake ---- */
static hdc_g4_wwdg hwd;
static hdc_g4_seqmon hmon;

hdc_g4_wwdg_regs *h_wwdg_token(void); /* for port_harness.c */
hdc_g4_wwdg_regs *h_wwdg_token(void) { return &wwdg_token; }

int h_wd_config(uint32_t pclk_hz, uint32_t period_us, uint32_t *out)
{
    hdc_g4_wwdg_config c;
    if (!hdc_g4_wwdg_config_for(pclk_hz, period_us, &c)) {
        return 0;
    }
    out[0] = c.wdgtb;
    out[1] = c.t;
    out[2] = c.w;
    out[3] = c.step_ns;
    out[4] = c.early_ns;
    out[5] = c.open_ns;
    out[6] = c.close_ns;
    out[7] = c.late_ns;
    return 1;
}

int h_wd_start(uint32_t period_us, int primed)
{
    hdc_g4_wwdg_config c;
    if (!hdc_g4_wwdg_config_for(170000000UL, period_us, &c)) {
        return -1;
    }
    memset(&hwd, 0, sizeof hwd);
    hdc_g4_wwdg_start(&hwd, &wwdg_token, &c);
    hdc_g4_seqmon_init(&hmon, &hwd, primed != 0);
    return 0;
}

void h_wd_pass(uint32_t checkpoint) { hdc_g4_seqmon_pass(&hmon, (hdc_g4_checkpoint)checkpoint); }
void h_wd_joint_tick(int task_cycle) { hdc_g4_seqmon_joint_tick(&hmon, task_cycle != 0); }
void h_wd_abandon(void) { hdc_g4_seqmon_abandon(&hmon); }
int h_wd_feed(void) { return (int)hdc_g4_seqmon_feed(&hmon); }
void h_wd_hold(void) { hdc_g4_wwdg_hold(&hwd); }
void h_wd_raw_refresh(void) { (void)hdc_g4_wwdg_refresh(&hwd); }
int h_wd_window_open(void) { return hdc_g4_wwdg_window_open(&hwd) ? 1 : 0; }

void h_wd_poke(uint32_t expected, uint32_t signature_xor)
{
    if (expected != 0xFFFFFFFFUL) {
        hmon.expected = (uint8_t)expected;
    }
    hmon.signature ^= signature_xor;
}

uint32_t h_wd_stat(const char *name)
{
    if (strcmp(name, "expected") == 0) return hmon.expected;
    if (strcmp(name, "kind") == 0) return hmon.kind;
    if (strcmp(name, "task_cycle") == 0) return hmon.task_cycle;
    if (strcmp(name, "resync") == 0) return hmon.resync;
    if (strcmp(name, "failed") == 0) return hmon.failed;
    if (strcmp(name, "bad_checkpoint") == 0) return hmon.bad_checkpoint;
    if (strcmp(name, "bad_expected") == 0) return hmon.bad_expected;
    if (strcmp(name, "refreshed") == 0) return hmon.refreshed;
    if (strcmp(name, "deferred") == 0) return hmon.deferred;
    if (strcmp(name, "abandoned") == 0) return hmon.abandoned;
    if (strcmp(name, "held") == 0) return hwd.held;
    if (strcmp(name, "holds") == 0) return hwd.holds;
    return 0xDEADBEEFUL;
}

/* ======================================================================================
 * RCC, PWR, TAMP (backup registers) and the RNG
 *
 * RCC and PWR are plain storage (the code under test sets and restores bus clocks and DBP;
 * the tests read them back). TAMP's backup registers model what the mailbox relies on: they
 * read 0 while the RTCAPB bus clock is off, refuse writes without PWR_CR1.DBP (counted), and
 * keep their contents across every reset the harnesses play (fake_backup_power_loss clears
 * them). The RNG gives a xorshift sequence one word per DRDY, with injectable faults: a
 * seed error (SECS/SEIS until RNGEN is cycled), a clock error (CECS/CEIS), a stuck output,
 * or no DRDY at all. */
static hdc_g4_rcc_regs rcc_token;
static hdc_g4_pwr_regs pwr_token;
static hdc_g4_tamp_regs tamp_token;
static hdc_g4_rng_regs rng_token;

static struct {
    uint32_t rcc[0x100 / 4];
    uint32_t pwr[0x100 / 4];
    uint32_t bkp[32];
    uint32_t refused_writes, dead_reads;
} bk;

static struct {
    uint32_t cr, sr, state, fault, words, restarts;
} rn;

void fake_backup_reset(void)
{
    memset(bk.rcc, 0, sizeof bk.rcc);
    memset(bk.pwr, 0, sizeof bk.pwr);
    bk.refused_writes = 0U;
    bk.dead_reads = 0U;
}

void fake_backup_power_loss(void) { memset(bk.bkp, 0, sizeof bk.bkp); }
uint32_t fake_backup_register(uint32_t i) { return bk.bkp[i % 32U]; }
void fake_backup_set_register(uint32_t i, uint32_t v) { bk.bkp[i % 32U] = v; }
uint32_t fake_rcc_peek(uint32_t offset) { return bk.rcc[(offset / 4U) % (0x100 / 4)]; }
uint32_t fake_pwr_peek(uint32_t offset) { return bk.pwr[(offset / 4U) % (0x100 / 4)]; }

uint32_t fake_backup_stat(const char *name)
{
    if (strcmp(name, "refused_writes") == 0) return bk.refused_writes;
    if (strcmp(name, "dead_reads") == 0) return bk.dead_reads;
    return 0xDEADBEEFUL;
}

static int tamp_clocked(void)
{
    return (bk.rcc[0x58 / 4] & HDC_RCC_APB1ENR1_RTCAPBEN) != 0U;
}

static uint32_t tamp_read(uint32_t off)
{
    if (off < 0x100U || off >= 0x180U) {
        return 0U;
    }
    if (!tamp_clocked()) {
        bk.dead_reads++;
        return 0U;
    }
    return bk.bkp[(off - 0x100U) / 4U];
}

static void tamp_write(uint32_t off, uint32_t v)
{
    if (off < 0x100U || off >= 0x180U) {
        return;
    }
    if (!tamp_clocked() || (bk.pwr[0] & HDC_PWR_CR1_DBP) == 0U) {
        bk.refused_writes++; /* backup domain write-protected */
        return;
    }
    bk.bkp[(off - 0x100U) / 4U] = v;
}

void fake_rng_reset(uint32_t seed, uint32_t fault)
{
    memset(&rn, 0, sizeof rn);
    rn.state = seed != 0U ? seed : 0x9E3779B9UL;
    rn.fault = fault;
}

uint32_t fake_rng_stat(const char *name)
{
    if (strcmp(name, "words") == 0) return rn.words;
    if (strcmp(name, "restarts") == 0) return rn.restarts;
    if (strcmp(name, "cr") == 0) return rn.cr;
    return 0xDEADBEEFUL;
}

void fake_rng_set_fault(uint32_t fault) { rn.fault = fault; }

static uint32_t rng_sr(void)
{
    uint32_t sr = rn.sr;
    if ((rn.cr & HDC_RNG_CR_RNGEN) == 0U) {
        return sr & (HDC_RNG_SR_CEIS | HDC_RNG_SR_SEIS);
    }
    switch (rn.fault) {
    case 1: rn.sr |= HDC_RNG_SR_SEIS; return rn.sr | HDC_RNG_SR_SECS;  /* seed error */
    case 2: rn.sr |= HDC_RNG_SR_CEIS; return rn.sr | HDC_RNG_SR_CECS;  /* clock error */
    case 4: return sr;                                                 /* never ready */
    default: return sr | HDC_RNG_SR_DRDY;
    }
}

static uint32_t rng_read(uint32_t off)
{
    switch (off) {
    case 0x00: return rn.cr;
    case 0x04: return rng_sr();
    case 0x08:
        if ((rn.cr & HDC_RNG_CR_RNGEN) == 0U || rn.fault == 4U) {
            return 0U;
        }
        rn.words++;
        if (rn.fault == 3U) {
            return 0x5EED5EEDUL; /* stuck */
        }
        rn.state ^= rn.state << 13;
        rn.state ^= rn.state >> 17;
        rn.state ^= rn.state << 5;
        return rn.state;
    default: return 0U;
    }
}

static void rng_write(uint32_t off, uint32_t v)
{
    if (off == 0x00) {
        if ((rn.cr & HDC_RNG_CR_RNGEN) != 0U && (v & HDC_RNG_CR_RNGEN) == 0U && rn.fault == 1U) {
            rn.fault = 0U; /* RM0440: a seed error is cured by restarting the RNG */
            rn.restarts++;
        }
        rn.cr = v;
    } else if (off == 0x04) {
        rn.sr &= v | ~(HDC_RNG_SR_CEIS | HDC_RNG_SR_SEIS); /* rc_w0 */
    }
}

hdc_g4_rcc_regs *h_rcc_token(void);
hdc_g4_pwr_regs *h_pwr_token(void);
hdc_g4_tamp_regs *h_tamp_token(void);
hdc_g4_rng_regs *h_rng_token(void);
hdc_g4_rcc_regs *h_rcc_token(void) { return &rcc_token; }
hdc_g4_pwr_regs *h_pwr_token(void) { return &pwr_token; }
hdc_g4_tamp_regs *h_tamp_token(void) { return &tamp_token; }
hdc_g4_rng_regs *h_rng_token(void) { return &rng_token; }

/* ======================================================================================
 * The bus: every register access of the drivers */
static int within(uintptr_t a, const void *base, size_t size, uint32_t *off)
{
    const uintptr_t b = (uintptr_t)base;
    if (a >= b && a < b + size && ((a - b) % 4U) == 0U) {
        *off = (uint32_t)(a - b);
        return 1;
    }
    return 0;
}

uint32_t hdc_g4_bus_read(const volatile uint32_t *reg)
{
    const uintptr_t a = (uintptr_t)reg;
    uint32_t off;
    if (within(a, &can_token, sizeof can_token, &off)) {
        return can_read(off);
    }
    if (within(a, &flash_token, sizeof flash_token, &off)) {
        return fl_read_reg(off);
    }
    if (within(a, flash_words, sizeof flash_words, &off)) {
        return fl_read_mem(off / 4U);
    }
    if (within(a, &wwdg_token, sizeof wwdg_token, &off)) {
        return wd_read(off);
    }
    if (within(a, &rcc_token, sizeof rcc_token, &off)) {
        return bk.rcc[off / 4U];
    }
    if (within(a, &pwr_token, sizeof pwr_token, &off)) {
        return bk.pwr[off / 4U];
    }
    if (within(a, &tamp_token, sizeof tamp_token, &off)) {
        return tamp_read(off);
    }
    if (within(a, &rng_token, sizeof rng_token, &off)) {
        return rng_read(off);
    }
    can.bad_access++;
    fl.bad_access++;
    return 0U;
}

void hdc_g4_bus_write(volatile uint32_t *reg, uint32_t value)
{
    const uintptr_t a = (uintptr_t)reg;
    uint32_t off;
    if (within(a, &can_token, sizeof can_token, &off)) {
        can_write(off, value);
    } else if (within(a, &flash_token, sizeof flash_token, &off)) {
        fl_write_reg(off, value);
    } else if (within(a, flash_words, sizeof flash_words, &off)) {
        fl_write_mem(off / 4U, value);
    } else if (within(a, &wwdg_token, sizeof wwdg_token, &off)) {
        wd_write(off, value);
    } else if (within(a, &rcc_token, sizeof rcc_token, &off)) {
        bk.rcc[off / 4U] = value;
    } else if (within(a, &pwr_token, sizeof pwr_token, &off)) {
        bk.pwr[off / 4U] = value;
    } else if (within(a, &tamp_token, sizeof tamp_token, &off)) {
        tamp_write(off, value);
    } else if (within(a, &rng_token, sizeof rng_token, &off)) {
        rng_write(off, value);
    } else {
        can.bad_access++;
        fl.bad_access++;
    }
}
