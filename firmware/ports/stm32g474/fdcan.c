/* FDCAN driver, classic CAN on the STM32G474 (RM0440 chapter 44). See fdcan.h. */
#include "fdcan.h"

#include "g4_mmio.h"

#include <stddef.h>

#define RING_MASK ((uint8_t)(HDC_FDCAN_RX_RING - 1))
#define STD_ID_MAX 0x7FFUL
#define CCCR_MODE_BITS (HDC_FDCAN_CCCR_ASM | HDC_FDCAN_CCCR_MON | HDC_FDCAN_CCCR_DAR | \
                        HDC_FDCAN_CCCR_TEST | HDC_FDCAN_CCCR_FDOE | HDC_FDCAN_CCCR_BRSE | \
                        HDC_FDCAN_CCCR_PXHD | HDC_FDCAN_CCCR_TXP | HDC_FDCAN_CCCR_NISO)
/* What the ISR looks at; the rest of IR is cleared at init and left disabled. */
#define IR_HANDLED (HDC_FDCAN_IR_RF0N | HDC_FDCAN_IR_RF0F | HDC_FDCAN_IR_RF0L | \
                    HDC_FDCAN_IR_EP | HDC_FDCAN_IR_EW | HDC_FDCAN_IR_BO)

typedef char hdc_fdcan_ring_is_power_of_two[((HDC_FDCAN_RX_RING & (HDC_FDCAN_RX_RING - 1)) == 0) ? 1 : -1];

/* PSR.LEC reads back as 7 after any PSR read (RM0440 44.4.14): whoever reads PSR keeps it */
static void note_last_error(hdc_fdcan *can, uint32_t psr)
{
    const uint32_t lec = psr & (uint32_t)HDC_FDCAN_PSR_LEC_MASK;
    if ((lec != 0U) && (lec != 7U)) { /* 0: no error; 7: no change since the last read */
        can->errors.last_error_code = (uint8_t)lec;
    }
}

static uint32_t sat_add(uint32_t a, uint32_t b)
{
    return (a > (0xFFFFFFFFUL - b)) ? 0xFFFFFFFFUL : (a + b);
}

static void count(volatile uint32_t *c)
{
    *c = sat_add(*c, 1U);
}

hdc_fdcan_status hdc_fdcan_timing_for(uint32_t kernel_hz, uint32_t bitrate,
                                      uint16_t sample_point_permille, hdc_fdcan_bit_timing *out)
{
    uint32_t prescaler;
    if ((out == NULL) || (kernel_hz == 0U) || (bitrate == 0U) || (sample_point_permille < 500U) ||
        (sample_point_permille > 950U)) {
        return HDC_FDCAN_E_ARG;
    }
    for (prescaler = 1U; prescaler <= 512U; ++prescaler) {
        const uint32_t cycles_per_bit = kernel_hz / bitrate;
        uint32_t tq;
        uint32_t before_sample;
        uint32_t tseg1;
        uint32_t tseg2;
        if (((kernel_hz % bitrate) != 0U) || ((cycles_per_bit % prescaler) != 0U)) {
            continue;
        }
        tq = cycles_per_bit / prescaler;
        if (tq > 25U) {
            continue;   /* a larger prescaler gives fewer tq */
        }
        if (tq < 8U) {
            return HDC_FDCAN_E_ARG; /* only fewer from here on */
        }
        /* sync segment (1 tq) + tseg1 end at the sample point, rounded to the nearest tq */
        before_sample = ((tq * sample_point_permille) + 500U) / 1000U;
        tseg1 = before_sample - 1U;
        tseg2 = tq - before_sample;
        if ((tseg1 < 2U) || (tseg2 < 2U)) {
            return HDC_FDCAN_E_ARG;
        }
        out->prescaler = (uint16_t)prescaler;
        out->tseg1 = (uint16_t)tseg1;
        out->tseg2 = (uint8_t)tseg2;
        out->sjw = (uint8_t)tseg2;
        return HDC_FDCAN_OK;
    }
    return HDC_FDCAN_E_ARG;
}

static bool timing_valid(const hdc_fdcan_bit_timing *t)
{
    return (t->prescaler >= 1U) && (t->prescaler <= 512U) && (t->tseg1 >= 2U) &&
           (t->tseg1 <= 256U) && (t->tseg2 >= 2U) && (t->tseg2 <= 128U) && (t->sjw >= 1U) &&
           (t->sjw <= t->tseg2);
}

static uint32_t nbtp_value(const hdc_fdcan_bit_timing *t)
{
    /* RM0440 44.4.8: NSJW, NBRP, NTSEG1, NTSEG2 all hold the value minus one */
    return ((uint32_t)(t->sjw - 1U) << HDC_FDCAN_NBTP_NSJW_POS) |
           ((uint32_t)(t->prescaler - 1U) << HDC_FDCAN_NBTP_NBRP_POS) |
           ((uint32_t)(t->tseg1 - 1U) << HDC_FDCAN_NBTP_NTSEG1_POS) |
           ((uint32_t)(t->tseg2 - 1U) << HDC_FDCAN_NBTP_NTSEG2_POS);
}

/* Wait until (CCCR & mask) == want, a bounded number of polls. */
static bool wait_cccr(hdc_g4_fdcan_regs *r, uint32_t mask, uint32_t want)
{
    uint32_t n;
    for (n = 0U; n < (uint32_t)HDC_FDCAN_WAIT_POLLS; ++n) {
        if ((HDC_G4_RD(r->CCCR) & mask) == want) {
            return true;
        }
    }
    return false;
}

/* Dual-ID standard filter elements (RM0440 44.3.11): SFT = 01, SFEC = 001 (FIFO 0), two IDs
 * per element; an odd last ID fills both halves. */
static uint32_t write_filters(volatile uint32_t *ram, const uint16_t *ids, uint32_t n)
{
    uint32_t i;
    uint32_t elements = 0U;
    for (i = 0U; i < n; i += 2U) {
        const uint32_t id1 = ids[i];
        const uint32_t id2 = ((i + 1U) < n) ? ids[i + 1U] : id1;
        ram[HDC_FDCAN_RAM_STD_FILTER + elements] = HDC_FDCAN_SFT_DUAL | HDC_FDCAN_SFEC_FIFO0 |
                                                   (id1 << HDC_FDCAN_SFID1_POS) | id2;
        ++elements;
    }
    return elements;
}

hdc_fdcan_status hdc_fdcan_init(hdc_fdcan *can, hdc_g4_fdcan_regs *regs, volatile uint32_t *ram,
                                const hdc_fdcan_config *cfg)
{
    uint32_t i;
    uint32_t cccr;
    uint32_t elements;
    uint32_t nbtp;
    uint32_t rxgfc;
    if ((can == NULL) || (regs == NULL) || (ram == NULL) || (cfg == NULL) ||
        (cfg->std_ids == NULL) || (cfg->std_id_count == 0U) ||
        (cfg->std_id_count > (uint8_t)HDC_FDCAN_MAX_IDS) || !timing_valid(&cfg->timing)) {
        return HDC_FDCAN_E_ARG;
    }
    for (i = 0U; i < cfg->std_id_count; ++i) {
        if (cfg->std_ids[i] > STD_ID_MAX) {
            return HDC_FDCAN_E_ARG;
        }
    }
    can->regs = regs;
    can->ram = ram;
    can->ring_head = 0U;
    can->ring_tail = 0U;
    can->recovering = false;
    can->counters.rx_frames = 0U;
    can->counters.rx_ring_overruns = 0U;
    can->counters.rx_fifo_lost = 0U;
    can->counters.rx_fifo_full = 0U;
    can->counters.rx_rejected = 0U;
    can->counters.bus_off_events = 0U;
    can->counters.error_passive_events = 0U;
    can->counters.warning_events = 0U;
    can->counters.bus_off_recoveries = 0U;
    can->counters.tx_frames = 0U;
    can->counters.tx_fifo_full = 0U;
    can->counters.tx_bus_off_drops = 0U;
    can->counters.protocol_errors = 0U;
    can->errors.tec = 0U;
    can->errors.rec = 0U;
    can->errors.rx_error_passive = false;
    can->errors.error_passive = false;
    can->errors.warning = false;
    can->errors.bus_off = false;
    can->errors.last_error_code = 0U;

    /* Leave clock-stop (CSR may be set by a previous run), RM0440 44.3.2 power down */
    cccr = HDC_G4_RD(regs->CCCR);
    if ((cccr & HDC_FDCAN_CCCR_CSR) != 0U) {
        HDC_G4_WR(regs->CCCR, cccr & ~HDC_FDCAN_CCCR_CSR);
    }
    if (!wait_cccr(regs, HDC_FDCAN_CCCR_CSA, 0U)) {
        return HDC_FDCAN_E_TIMEOUT;
    }
    /* INIT first, and only once it reads back (it crosses into the CAN clock domain) CCE:
     * the protected configuration registers are writable only with both set (44.4.7) */
    HDC_G4_WR(regs->CCCR, HDC_G4_RD(regs->CCCR) | HDC_FDCAN_CCCR_INIT);
    if (!wait_cccr(regs, HDC_FDCAN_CCCR_INIT, HDC_FDCAN_CCCR_INIT)) {
        return HDC_FDCAN_E_TIMEOUT;
    }
    HDC_G4_WR(regs->CCCR, HDC_FDCAN_CCCR_INIT | HDC_FDCAN_CCCR_CCE);
    /* Classic CAN: FD, bit rate switch, test, monitoring, restricted mode all off */
    cccr = (HDC_G4_RD(regs->CCCR) & ~CCCR_MODE_BITS) | HDC_FDCAN_CCCR_INIT | HDC_FDCAN_CCCR_CCE;
    if (cfg->disable_retransmission) {
        cccr |= (uint32_t)HDC_FDCAN_CCCR_DAR;
    }
    HDC_G4_WR(regs->CCCR, cccr);
    nbtp = nbtp_value(&cfg->timing);
    HDC_G4_WR(regs->NBTP, nbtp);

    /* Message RAM: clear it (no stale filters or elements after a warm reset), then the
     * filter list; RM0440 44.3.3 */
    for (i = 0U; i < (uint32_t)HDC_FDCAN_RAM_WORDS; ++i) {
        ram[i] = 0U;
    }
    elements = write_filters(ram, cfg->std_ids, cfg->std_id_count);
    /* Non-matching frames of either format rejected, remote frames rejected, FIFO 0 in
     * blocking mode (a full FIFO drops the new frame and sets RF0L), 44.4.20 */
    rxgfc = (uint32_t)((elements << HDC_FDCAN_RXGFC_LSS_POS) | (0UL << HDC_FDCAN_RXGFC_LSE_POS) |
                       (HDC_FDCAN_NONMATCH_REJECT << HDC_FDCAN_RXGFC_ANFS_POS) |
                       (HDC_FDCAN_NONMATCH_REJECT << HDC_FDCAN_RXGFC_ANFE_POS) |
                       HDC_FDCAN_RXGFC_RRFS | HDC_FDCAN_RXGFC_RRFE);
    HDC_G4_WR(regs->RXGFC, rxgfc);
    HDC_G4_WR(regs->TXBC, 0U); /* TFQM = 0: TX FIFO, frames leave in the order queued */

    /* Interrupts: every group on line 0 (ILS = 0), RM0440 44.4.18/19 */
    HDC_G4_WR(regs->IR, HDC_FDCAN_IR_ALL);
    HDC_G4_WR(regs->IE, IR_HANDLED);
    HDC_G4_WR(regs->ILS, 0U);
    HDC_G4_WR(regs->ILE, HDC_FDCAN_ILE_EINT0);

    /* Start: clearing INIT also clears CCE; the node joins after 11 recessive bits */
    HDC_G4_WR(regs->CCCR, HDC_G4_RD(regs->CCCR) & ~(HDC_FDCAN_CCCR_INIT | HDC_FDCAN_CCCR_CCE));
    if (!wait_cccr(regs, HDC_FDCAN_CCCR_INIT, 0U)) {
        return HDC_FDCAN_E_TIMEOUT;
    }
    /* A write the peripheral ignored (not in configuration mode) shows here */
    if ((HDC_G4_RD(regs->NBTP) != nbtp) || (HDC_G4_RD(regs->RXGFC) != rxgfc) ||
        ((HDC_G4_RD(regs->TXBC) & HDC_FDCAN_TXBC_TFQM) != 0U)) {
        return HDC_FDCAN_E_VERIFY;
    }
    return HDC_FDCAN_OK;
}

static void push_ring(hdc_fdcan *can, const volatile uint32_t *element)
{
    const uint32_t w0 = element[0];
    const uint32_t w1 = element[1];
    const uint32_t dlc = (w1 >> HDC_FDCAN_ELEM_DLC_POS) & 0xFU;
    const uint8_t head = can->ring_head;
    const uint8_t next = (uint8_t)((head + 1U) & RING_MASK);
    hdc_fdcan_frame *slot;
    uint32_t i;
    /* The filters only pass standard data frames; anything else is a configuration error
     * or an FD frame (which this node does not send): counted, never used */
    if (((w0 & (HDC_FDCAN_ELEM_XTD | HDC_FDCAN_ELEM_RTR)) != 0U) ||
        ((w1 & HDC_FDCAN_ELEM_FDF) != 0U) || (dlc > 8U)) {
        count(&can->counters.rx_rejected);
        return;
    }
    if (next == can->ring_tail) {
        count(&can->counters.rx_ring_overruns);
        return;
    }
    slot = &can->ring[head];
    slot->id = (w0 >> HDC_FDCAN_ELEM_STDID_POS) & STD_ID_MAX;
    slot->dlc = (uint8_t)dlc;
    for (i = 0U; i < 8U; ++i) {
        const uint32_t word = element[2U + (i / 4U)];
        slot->data[i] = (i < dlc) ? (uint8_t)(word >> (8U * (i % 4U))) : 0U;
    }
    HDC_G4_COMPILER_BARRIER(); /* the slot is complete before the main loop may see it */
    can->ring_head = next;
    count(&can->counters.rx_frames);
}

/* RXF0S.F0GI: the FIFO 0 element to read next */
static uint32_t rx_fifo_get_index(uint32_t rxf0s)
{
    return (rxf0s >> HDC_FDCAN_RXF0S_F0GI_POS) & (uint32_t)HDC_FDCAN_INDEX_MASK;
}

void hdc_fdcan_isr(hdc_fdcan *can)
{
    hdc_g4_fdcan_regs *r;
    uint32_t ir;
    uint32_t n;
    if ((can == NULL) || (can->regs == NULL)) {
        return;
    }
    r = can->regs;
    ir = HDC_G4_RD(r->IR) & IR_HANDLED;
    HDC_G4_WR(r->IR, ir); /* write 1 to clear what is handled now; a newer event re-raises */
    if ((ir & HDC_FDCAN_IR_RF0L) != 0U) {
        count(&can->counters.rx_fifo_lost);
    }
    if ((ir & HDC_FDCAN_IR_RF0F) != 0U) {
        count(&can->counters.rx_fifo_full);
    }
    if ((ir & (HDC_FDCAN_IR_BO | HDC_FDCAN_IR_EP | HDC_FDCAN_IR_EW)) != 0U) {
        /* the IR bits say "status changed"; PSR says in which direction (44.4.14) */
        const uint32_t psr = HDC_G4_RD(r->PSR);
        note_last_error(can, psr);
        if (((ir & HDC_FDCAN_IR_BO) != 0U) && ((psr & HDC_FDCAN_PSR_BO) != 0U)) {
            count(&can->counters.bus_off_events);
        }
        if (((ir & HDC_FDCAN_IR_EP) != 0U) && ((psr & HDC_FDCAN_PSR_EP) != 0U)) {
            count(&can->counters.error_passive_events);
        }
        if (((ir & HDC_FDCAN_IR_EW) != 0U) && ((psr & HDC_FDCAN_PSR_EW) != 0U)) {
            count(&can->counters.warning_events);
        }
    }
    /* At most the FIFO's depth per call: the loop cannot spin on a misbehaving peripheral */
    for (n = 0U; n < (uint32_t)HDC_FDCAN_RX_FIFO_DEPTH; ++n) {
        const uint32_t s = HDC_G4_RD(r->RXF0S);
        uint32_t gi;
        /* empty; or a get index outside the FIFO (impossible on the part): nothing to read */
        if (((s & HDC_FDCAN_RXF0S_F0FL_MASK) == 0U) ||
            (rx_fifo_get_index(s) >= (uint32_t)HDC_FDCAN_RX_FIFO_DEPTH)) {
            break;
        }
        gi = rx_fifo_get_index(s);
        push_ring(can, &can->ram[HDC_FDCAN_RAM_RX_FIFO0 + (gi * HDC_FDCAN_ELEMENT_WORDS)]);
        HDC_G4_WR(r->RXF0A, gi); /* frees the element, moves the get index (44.4.24) */
    }
}

bool hdc_fdcan_receive(hdc_fdcan *can, hdc_fdcan_frame *frame)
{
    uint8_t tail;
    if ((can == NULL) || (frame == NULL)) {
        return false;
    }
    tail = can->ring_tail;
    if (tail == can->ring_head) {
        return false;
    }
    HDC_G4_COMPILER_BARRIER(); /* read the slot only after seeing the ISR's head */
    *frame = can->ring[tail];
    HDC_G4_COMPILER_BARRIER(); /* the copy is done before the ISR may refill the slot */
    can->ring_tail = (uint8_t)((tail + 1U) & RING_MASK);
    return true;
}

uint32_t hdc_fdcan_tx_free(const hdc_fdcan *can)
{
    if ((can == NULL) || (can->regs == NULL)) {
        return 0U;
    }
    return HDC_G4_RD(can->regs->TXFQS) & HDC_FDCAN_TXFQS_TFFL_MASK;
}

hdc_fdcan_status hdc_fdcan_send(hdc_fdcan *can, const hdc_fdcan_frame *frame)
{
    hdc_g4_fdcan_regs *r;
    volatile uint32_t *element;
    uint32_t psr;
    uint32_t q;
    uint32_t pi;
    uint32_t i;
    uint32_t lo = 0U;
    uint32_t hi = 0U;
    if ((can == NULL) || (can->regs == NULL) || (frame == NULL) || (frame->id > STD_ID_MAX) ||
        (frame->dlc > 8U)) {
        return HDC_FDCAN_E_ARG;
    }
    r = can->regs;
    psr = HDC_G4_RD(r->PSR);
    note_last_error(can, psr);
    if ((psr & HDC_FDCAN_PSR_BO) != 0U) {
        can->counters.tx_bus_off_drops = sat_add(can->counters.tx_bus_off_drops, 1U);
        return HDC_FDCAN_E_BUS_OFF;
    }
    q = HDC_G4_RD(r->TXFQS);
    pi = (q >> HDC_FDCAN_TXFQS_TFQPI_POS) & (uint32_t)HDC_FDCAN_INDEX_MASK;
    if (((q & HDC_FDCAN_TXFQS_TFQF) != 0U) || (pi >= (uint32_t)HDC_FDCAN_TX_BUFFERS)) {
        can->counters.tx_fifo_full = sat_add(can->counters.tx_fifo_full, 1U);
        return HDC_FDCAN_E_FULL;
    }
    for (i = 0U; i < frame->dlc; ++i) {
        if (i < 4U) {
            lo |= (uint32_t)frame->data[i] << (8U * i);
        } else {
            hi |= (uint32_t)frame->data[i] << (8U * (i - 4U));
        }
    }
    /* TX buffer element, RM0440 44.3.10: T0 = ID[28:18] for a standard ID (XTD, RTR, ESI 0);
     * T1 = DLC[19:16], no FD format, no bit rate switch, no TX event (EFC 0) */
    element = &can->ram[HDC_FDCAN_RAM_TX_BUFFER + (pi * HDC_FDCAN_ELEMENT_WORDS)];
    element[0] = frame->id << HDC_FDCAN_ELEM_STDID_POS;
    element[1] = (uint32_t)frame->dlc << HDC_FDCAN_ELEM_DLC_POS;
    element[2] = lo;
    element[3] = hi;
    HDC_G4_WR(r->TXBAR, 1UL << pi); /* the request moves the put index (44.4.30) */
    can->counters.tx_frames = sat_add(can->counters.tx_frames, 1U);
    return HDC_FDCAN_OK;
}

void hdc_fdcan_service(hdc_fdcan *can)
{
    hdc_g4_fdcan_regs *r;
    uint32_t ecr;
    uint32_t psr;
    if ((can == NULL) || (can->regs == NULL)) {
        return;
    }
    r = can->regs;
    ecr = HDC_G4_RD(r->ECR); /* reading clears CEL: it is accumulated here */
    psr = HDC_G4_RD(r->PSR);
    can->errors.tec = (uint8_t)(ecr & HDC_FDCAN_ECR_TEC_MASK);
    can->errors.rec = (uint8_t)((ecr >> HDC_FDCAN_ECR_REC_POS) & HDC_FDCAN_ECR_REC_MASK);
    can->errors.rx_error_passive = (ecr & HDC_FDCAN_ECR_RP) != 0U;
    can->counters.protocol_errors = sat_add(can->counters.protocol_errors,
                                            (ecr >> HDC_FDCAN_ECR_CEL_POS) & HDC_FDCAN_ECR_CEL_MASK);
    can->errors.error_passive = (psr & HDC_FDCAN_PSR_EP) != 0U;
    can->errors.warning = (psr & HDC_FDCAN_PSR_EW) != 0U;
    can->errors.bus_off = (psr & HDC_FDCAN_PSR_BO) != 0U;
    note_last_error(can, psr);
    if (!can->errors.bus_off) {
        can->recovering = false;
        return;
    }
    /* Bus-off: the peripheral has set INIT itself (44.3.2). Cancel what was queued (a stale
     * torque command must not go out after the recovery), then clear INIT once per episode:
     * the node rejoins after 129 x 11 recessive bits and PSR.BO clears. */
    if (!can->recovering && (HDC_G4_RD(r->CCCR) & HDC_FDCAN_CCCR_INIT) != 0U) {
        HDC_G4_WR(r->TXBCR, (1UL << (uint32_t)HDC_FDCAN_TX_BUFFERS) - 1U);
        HDC_G4_WR(r->CCCR, HDC_G4_RD(r->CCCR) & ~(HDC_FDCAN_CCCR_INIT | HDC_FDCAN_CCCR_CCE));
        can->recovering = true;
        can->counters.bus_off_recoveries = sat_add(can->counters.bus_off_recoveries, 1U);
    }
}
