/* ISO-TP for one peer (isotp.h). */
#include "isotp.h"

#include <stddef.h>
#include <string.h>

enum {
    PCI_SF = 0,
    PCI_FF = 1,
    PCI_CF = 2,
    PCI_FC = 3,
    FS_CTS = 0,
    FS_WAIT = 1,
    FS_OVERFLOW = 2,
    RX_IDLE = 0,
    RX_RECEIVING = 1,
    RX_READY = 2,
    TX_IDLE = 0,
    TX_FIRST = 1,      /* the SF or FF is due */
    TX_WAIT_FC = 2,
    TX_CF = 3,
    SF_MAX = 7,        /* data bytes of a single frame */
    FF_DATA = 6,       /* data bytes of a first frame */
    CF_DATA = 7,       /* data bytes of a consecutive frame */
    STMIN_MAX_MS = 0x7F,
    ID_11BIT_MAX = 0x7FF
};

static uint32_t tp_count_up(uint32_t v)
{
    return (v == 0xFFFFFFFFU) ? v : (v + 1U);
}

static uint32_t elapsed(uint32_t now_ms, uint32_t since_ms)
{
    return now_ms - since_ms;   /* modulo 2^32: the counter may wrap */
}

/* The peer's STmin in whole ms, rounded up (a 100-900 us value is 1 ms); reserved values
 * mean the longest, 127 ms (ISO 15765-2 9.6.5.4). */
static uint8_t st_min_ms(uint8_t raw)
{
    uint8_t ms;
    if (raw <= (uint8_t)STMIN_MAX_MS) {
        ms = raw;
    } else if ((raw >= 0xF1U) && (raw <= 0xF9U)) {
        ms = 1U;
    } else {
        ms = (uint8_t)STMIN_MAX_MS;
    }
    return ms;
}

static void frame_start(const hdc_isotp *tp, hdc_isotp_frame *out, uint8_t pci)
{
    out->id = tp->cfg.tx_id;
    out->dlc = (uint8_t)HDC_ISOTP_FRAME_BYTES;
    (void)memset(out->data, (int)tp->cfg.padding, sizeof out->data);
    out->data[0] = pci;
}

bool hdc_isotp_init(hdc_isotp *tp, const hdc_isotp_config *cfg)
{
    if ((tp == NULL) || (cfg == NULL)) {
        return false;
    }
    (void)memset(tp, 0, sizeof *tp);
    if ((cfg->rx_buf == NULL) || (cfg->rx_cap == 0U) || (cfg->rx_cap > (uint16_t)HDC_ISOTP_MAX_MESSAGE)) {
        return false;
    }
    if ((cfg->rx_id > (uint32_t)ID_11BIT_MAX) || (cfg->tx_id > (uint32_t)ID_11BIT_MAX) ||
        (cfg->rx_id == cfg->tx_id)) {
        return false;
    }
    if ((cfg->func_id != (uint32_t)HDC_ISOTP_ID_NONE) &&
        ((cfg->func_id > (uint32_t)ID_11BIT_MAX) || (cfg->func_id == cfg->tx_id) ||
         (cfg->func_id == cfg->rx_id))) {
        return false;
    }
    tp->cfg = *cfg;
    return true;
}

static void rx_abort(hdc_isotp *tp)
{
    tp->rx_state = (uint8_t)RX_IDLE;
    tp->fc_pending = false;
}

static void tx_abort(hdc_isotp *tp)
{
    tp->tx_state = (uint8_t)TX_IDLE;
    tp->tx_data = NULL;
    tp->counters.tx_aborted = tp_count_up(tp->counters.tx_aborted);
}

static void rx_single(hdc_isotp *tp, const hdc_isotp_frame *f)
{
    uint8_t len = (uint8_t)(f->data[0] & 0x0FU);
    if ((len == 0U) || (len > (uint8_t)SF_MAX) || (len > (uint8_t)(f->dlc - 1U))) {
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        return;
    }
    if (tp->rx_state == (uint8_t)RX_READY) {
        tp->counters.rx_dropped = tp_count_up(tp->counters.rx_dropped);
        return;
    }
    if ((uint16_t)len > tp->cfg.rx_cap) {
        tp->counters.rx_overflows = tp_count_up(tp->counters.rx_overflows);
        return;
    }
    /* A single frame in the middle of a reception ends it and starts anew (ISO 15765-2
     * 9.8.3, unexpected N_PDU). */
    rx_abort(tp);
    (void)memcpy(tp->cfg.rx_buf, &f->data[1], (size_t)len);
    tp->rx_len = (uint16_t)len;
    tp->rx_got = (uint16_t)len;
    tp->rx_state = (uint8_t)RX_READY;
    tp->counters.rx_messages = tp_count_up(tp->counters.rx_messages);
}

static void rx_first(hdc_isotp *tp, const hdc_isotp_frame *f, uint32_t now_ms)
{
    uint32_t len = ((uint32_t)(f->data[0] & 0x0FU) << 8) | (uint32_t)f->data[1];
    bool escape = false;
    if (f->dlc != (uint8_t)HDC_ISOTP_FRAME_BYTES) {
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        return;
    }
    if (len == 0U) {
        /* FF_DL escape: a 32-bit length, only valid above 4095 (ISO 15765-2 9.6.3.2) */
        len = ((uint32_t)f->data[2] << 24) | ((uint32_t)f->data[3] << 16) |
              ((uint32_t)f->data[4] << 8) | (uint32_t)f->data[5];
        escape = true;
    }
    if ((escape && (len <= (uint32_t)HDC_ISOTP_MAX_MESSAGE)) ||
        ((!escape) && (len <= (uint32_t)SF_MAX))) {
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        return;
    }
    if (tp->rx_state == (uint8_t)RX_READY) {
        tp->counters.rx_dropped = tp_count_up(tp->counters.rx_dropped);
        return;
    }
    rx_abort(tp);
    if (len > (uint32_t)tp->cfg.rx_cap) {
        tp->fc_pending = true;
        tp->fc_status = (uint8_t)FS_OVERFLOW;
        tp->counters.rx_overflows = tp_count_up(tp->counters.rx_overflows);
        return;
    }
    (void)memcpy(tp->cfg.rx_buf, &f->data[2], (size_t)FF_DATA);
    tp->rx_len = (uint16_t)len;
    tp->rx_got = (uint16_t)FF_DATA;
    tp->rx_next_sn = 1U;
    tp->rx_block_left = tp->cfg.block_size;
    tp->rx_last_ms = now_ms;
    tp->rx_state = (uint8_t)RX_RECEIVING;
    tp->fc_pending = true;
    tp->fc_status = (uint8_t)FS_CTS;
}

static void rx_consecutive(hdc_isotp *tp, const hdc_isotp_frame *f, uint32_t now_ms)
{
    uint8_t sn = (uint8_t)(f->data[0] & 0x0FU);
    uint16_t left;
    uint16_t take;
    if (tp->rx_state != (uint8_t)RX_RECEIVING) {
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        return;
    }
    left = (uint16_t)(tp->rx_len - tp->rx_got);
    take = (left < (uint16_t)CF_DATA) ? left : (uint16_t)CF_DATA;
    if ((uint16_t)(f->dlc - 1U) < take) {
        /* too short for the bytes it must hold: not a CF of this message */
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        return;
    }
    if (sn != tp->rx_next_sn) {
        rx_abort(tp);
        tp->counters.rx_wrong_sn = tp_count_up(tp->counters.rx_wrong_sn);
        return;
    }
    (void)memcpy(&tp->cfg.rx_buf[tp->rx_got], &f->data[1], (size_t)take);
    tp->rx_got = (uint16_t)(tp->rx_got + take);
    tp->rx_next_sn = (uint8_t)((uint8_t)(sn + 1U) & 0x0FU);
    tp->rx_last_ms = now_ms;
    if (tp->rx_got == tp->rx_len) {
        tp->rx_state = (uint8_t)RX_READY;
        tp->counters.rx_messages = tp_count_up(tp->counters.rx_messages);
    } else if (tp->cfg.block_size != 0U) {
        tp->rx_block_left = (uint8_t)(tp->rx_block_left - 1U);
        if (tp->rx_block_left == 0U) {
            tp->rx_block_left = tp->cfg.block_size;
            tp->fc_pending = true;
            tp->fc_status = (uint8_t)FS_CTS;
        }
    } else {
        /* BS 0: the whole message follows without another FC */
    }
}

static void rx_flow_control(hdc_isotp *tp, const hdc_isotp_frame *f, uint32_t now_ms)
{
    uint8_t fs = (uint8_t)(f->data[0] & 0x0FU);
    if ((tp->tx_state != (uint8_t)TX_WAIT_FC) || (f->dlc < 3U)) {
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        return;
    }
    if (fs == (uint8_t)FS_CTS) {
        tp->tx_block_size = f->data[1];
        tp->tx_block_left = f->data[1];
        tp->tx_st_ms = st_min_ms(f->data[2]);
        tp->tx_waits = 0U;
        tp->tx_cf_due = true;     /* the first CF of a block may follow at once */
        tp->tx_timer_ms = now_ms;
        tp->tx_state = (uint8_t)TX_CF;
    } else if (fs == (uint8_t)FS_WAIT) {
        tp->tx_waits = (uint8_t)(tp->tx_waits + 1U);
        if (tp->tx_waits > (uint8_t)HDC_ISOTP_MAX_WAIT_FRAMES) {
            tx_abort(tp);
        } else {
            tp->tx_timer_ms = now_ms;   /* N_Bs starts again */
        }
    } else {
        /* overflow (the peer cannot take it) or an invalid flow status: abandon */
        tx_abort(tp);
    }
}

bool hdc_isotp_receive(hdc_isotp *tp, const hdc_isotp_frame *frame, uint32_t now_ms)
{
    uint8_t pci;
    if ((tp == NULL) || (frame == NULL)) {
        return false;
    }
    if ((frame->id != tp->cfg.rx_id) &&
        ((tp->cfg.func_id == (uint32_t)HDC_ISOTP_ID_NONE) || (frame->id != tp->cfg.func_id))) {
        return false;
    }
    if ((frame->dlc == 0U) || (frame->dlc > (uint8_t)HDC_ISOTP_FRAME_BYTES)) {
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        return true;
    }
    pci = (uint8_t)(frame->data[0] >> 4);
    if (frame->id != tp->cfg.rx_id) {
        /* functional: single frames only, into their own buffer */
        uint8_t len = (uint8_t)(frame->data[0] & 0x0FU);
        if ((pci != (uint8_t)PCI_SF) || (len == 0U) || (len > (uint8_t)SF_MAX) ||
            (len > (uint8_t)(frame->dlc - 1U))) {
            tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        } else if (tp->func_ready) {
            tp->counters.rx_dropped = tp_count_up(tp->counters.rx_dropped);
        } else {
            (void)memcpy(tp->func_buf, &frame->data[1], (size_t)len);
            tp->func_len = len;
            tp->func_ready = true;
            tp->counters.rx_messages = tp_count_up(tp->counters.rx_messages);
        }
        return true;
    }
    switch (pci) {
    case PCI_SF:
        rx_single(tp, frame);
        break;
    case PCI_FF:
        rx_first(tp, frame, now_ms);
        break;
    case PCI_CF:
        rx_consecutive(tp, frame, now_ms);
        break;
    case PCI_FC:
        rx_flow_control(tp, frame, now_ms);
        break;
    default:
        tp->counters.rx_ignored = tp_count_up(tp->counters.rx_ignored);
        break;
    }
    return true;
}

void hdc_isotp_tick(hdc_isotp *tp, uint32_t now_ms)
{
    if (tp == NULL) {
        return;
    }
    if ((tp->rx_state == (uint8_t)RX_RECEIVING) && (!tp->fc_pending) &&
        (elapsed(now_ms, tp->rx_last_ms) >= (uint32_t)tp->cfg.n_cr_ms)) {
        rx_abort(tp);
        tp->counters.rx_timeouts = tp_count_up(tp->counters.rx_timeouts);
    }
    if ((tp->tx_state == (uint8_t)TX_WAIT_FC) &&
        (elapsed(now_ms, tp->tx_timer_ms) >= (uint32_t)tp->cfg.n_bs_ms)) {
        tx_abort(tp);
    }
}

bool hdc_isotp_message(const hdc_isotp *tp, const uint8_t **data, uint16_t *len,
                       bool *functional)
{
    if ((tp == NULL) || (data == NULL) || (len == NULL) || (functional == NULL)) {
        return false;
    }
    if (tp->rx_state == (uint8_t)RX_READY) {
        *data = tp->cfg.rx_buf;
        *len = tp->rx_len;
        *functional = false;
        return true;
    }
    if (tp->func_ready) {
        *data = tp->func_buf;
        *len = (uint16_t)tp->func_len;
        *functional = true;
        return true;
    }
    return false;
}

void hdc_isotp_release(hdc_isotp *tp, bool functional)
{
    if (tp == NULL) {
        return;
    }
    if (functional) {
        tp->func_ready = false;
    } else if (tp->rx_state == (uint8_t)RX_READY) {
        tp->rx_state = (uint8_t)RX_IDLE;
    } else {
        /* nothing held: a reception in progress goes on */
    }
}

bool hdc_isotp_send(hdc_isotp *tp, const uint8_t *data, uint16_t len, uint32_t now_ms)
{
    if ((tp == NULL) || (data == NULL) || (len == 0U) || (len > (uint16_t)HDC_ISOTP_MAX_MESSAGE) ||
        (tp->tx_state != (uint8_t)TX_IDLE)) {
        return false;
    }
    tp->tx_data = data;
    tp->tx_len = len;
    tp->tx_sent = 0U;
    tp->tx_sn = 1U;
    tp->tx_waits = 0U;
    tp->tx_cf_due = false;
    tp->tx_timer_ms = now_ms;
    tp->tx_state = (uint8_t)TX_FIRST;
    return true;
}

bool hdc_isotp_rx_idle(const hdc_isotp *tp)
{
    return (tp == NULL) || ((tp->rx_state == (uint8_t)RX_IDLE) && (!tp->fc_pending) &&
                            (!tp->func_ready));
}

bool hdc_isotp_tx_busy(const hdc_isotp *tp)
{
    return (tp != NULL) && (tp->tx_state != (uint8_t)TX_IDLE);
}

static void pop_flow_control(hdc_isotp *tp, uint32_t now_ms, hdc_isotp_frame *out)
{
    frame_start(tp, out, (uint8_t)(((uint8_t)PCI_FC << 4) | tp->fc_status));
    out->data[1] = tp->cfg.block_size;
    out->data[2] = tp->cfg.st_min;
    tp->fc_pending = false;
    if (tp->fc_status == (uint8_t)FS_CTS) {
        tp->rx_last_ms = now_ms;   /* N_Cr runs from our FC */
    }
}

static void pop_first(hdc_isotp *tp, uint32_t now_ms, hdc_isotp_frame *out)
{
    if (tp->tx_len <= (uint16_t)SF_MAX) {
        frame_start(tp, out, (uint8_t)tp->tx_len);
        (void)memcpy(&out->data[1], tp->tx_data, (size_t)tp->tx_len);
        tp->tx_sent = tp->tx_len;
        tp->tx_state = (uint8_t)TX_IDLE;
        tp->tx_data = NULL;
        tp->counters.tx_messages = tp_count_up(tp->counters.tx_messages);
    } else {
        frame_start(tp, out, (uint8_t)(((uint8_t)PCI_FF << 4) | (uint8_t)(tp->tx_len >> 8)));
        out->data[1] = (uint8_t)(tp->tx_len & 0xFFU);
        (void)memcpy(&out->data[2], tp->tx_data, (size_t)FF_DATA);
        tp->tx_sent = (uint16_t)FF_DATA;
        tp->tx_sn = 1U;
        tp->tx_timer_ms = now_ms;   /* N_Bs runs from the FF */
        tp->tx_state = (uint8_t)TX_WAIT_FC;
    }
}

static bool pop_consecutive(hdc_isotp *tp, uint32_t now_ms, hdc_isotp_frame *out)
{
    uint16_t left = (uint16_t)(tp->tx_len - tp->tx_sent);
    uint16_t take = (left < (uint16_t)CF_DATA) ? left : (uint16_t)CF_DATA;
    /* STmin is a minimum: with a ms counter, "more than st ticks" guarantees it */
    if ((!tp->tx_cf_due) && (tp->tx_st_ms != 0U) &&
        (elapsed(now_ms, tp->tx_timer_ms) <= (uint32_t)tp->tx_st_ms)) {
        return false;
    }
    frame_start(tp, out, (uint8_t)(((uint8_t)PCI_CF << 4) | tp->tx_sn));
    (void)memcpy(&out->data[1], &tp->tx_data[tp->tx_sent], (size_t)take);
    tp->tx_sent = (uint16_t)(tp->tx_sent + take);
    tp->tx_sn = (uint8_t)((uint8_t)(tp->tx_sn + 1U) & 0x0FU);
    tp->tx_timer_ms = now_ms;
    tp->tx_cf_due = false;
    if (tp->tx_sent == tp->tx_len) {
        tp->tx_state = (uint8_t)TX_IDLE;
        tp->tx_data = NULL;
        tp->counters.tx_messages = tp_count_up(tp->counters.tx_messages);
    } else if (tp->tx_block_size != 0U) {
        tp->tx_block_left = (uint8_t)(tp->tx_block_left - 1U);
        if (tp->tx_block_left == 0U) {
            tp->tx_waits = 0U;
            tp->tx_state = (uint8_t)TX_WAIT_FC;   /* N_Bs runs from the block's last CF */
        }
    } else {
        /* BS 0: no further flow control */
    }
    return true;
}

bool hdc_isotp_pop_frame(hdc_isotp *tp, uint32_t now_ms, hdc_isotp_frame *out)
{
    bool popped = false;
    if ((tp == NULL) || (out == NULL)) {
        return false;
    }
    hdc_isotp_tick(tp, now_ms);
    if (tp->fc_pending) {
        pop_flow_control(tp, now_ms, out);
        popped = true;
    } else if (tp->tx_state == (uint8_t)TX_FIRST) {
        pop_first(tp, now_ms, out);
        popped = true;
    } else if (tp->tx_state == (uint8_t)TX_CF) {
        popped = pop_consecutive(tp, now_ms, out);
    } else {
        /* idle, or waiting for the peer's flow control */
    }
    return popped;
}
