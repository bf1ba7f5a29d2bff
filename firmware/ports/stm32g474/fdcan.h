/* FDCAN driver of the STM32G474 port: classic CAN (11-bit identifiers, up to 8 data bytes)
 * on one FDCAN instance, RM0440 chapter 44.
 *
 * The driver touches only the register block and the message RAM it is given (hdc_fdcan_init),
 * and keeps all its state in the hdc_fdcan struct the port owns: on the target those are the
 * FDCAN1 addresses; in the host tests a register-level fake (tests/stm32/fake_g4.c).
 *
 * Receive: acceptance filters pass exactly the configured standard IDs into RX FIFO 0
 * (3 elements, blocking mode); everything else, extended IDs and remote frames are rejected
 * by the hardware. hdc_fdcan_isr (FDCAN1_IT0) empties the FIFO into a software ring of
 * HDC_FDCAN_RX_RING frames; the main loop takes them with hdc_fdcan_receive. The ring is
 * single-producer (ISR: head) single-consumer (main: tail), so no lock is needed.
 *
 * Transmit: hdc_fdcan_send puts a frame in the hardware TX FIFO (3 buffers, sent in order).
 *
 * Errors: the ISR counts FIFO overruns (IR.RF0L), bus-off, error-passive and warning entries;
 * hdc_fdcan_service (main loop) reads the error counters (ECR) and, after a bus-off, clears
 * CCCR.INIT to start the recovery the protocol prescribes (the node rejoins after 129
 * occurrences of 11 recessive bits, RM0440 44.3.2 / ISO 11898-1). */
#ifndef HDC_FDCAN_H
#define HDC_FDCAN_H

#include <stdbool.h>
#include <stdint.h>

#include "g4_regs.h"

enum {
    HDC_FDCAN_RX_RING = 16,        /* software RX ring, power of two */
    HDC_FDCAN_MAX_IDS = 2 * HDC_FDCAN_STD_FILTERS, /* two IDs per dual-ID filter element */
    HDC_FDCAN_WAIT_POLLS = 100000  /* bound on every wait for the peripheral */
};

typedef enum {
    HDC_FDCAN_OK = 0,
    HDC_FDCAN_E_ARG = -1,      /* NULL pointer, bad ID/DLC, timing out of range, no IDs */
    HDC_FDCAN_E_TIMEOUT = -2,  /* the peripheral did not acknowledge INIT / clock stop */
    HDC_FDCAN_E_FULL = -3,     /* TX FIFO full: the frame was not queued */
    HDC_FDCAN_E_BUS_OFF = -4,  /* bus-off: the frame was not queued */
    HDC_FDCAN_E_VERIFY = -5    /* a configuration register did not read back as written */
} hdc_fdcan_status;

typedef struct {
    uint32_t id;      /* 11-bit standard identifier */
    uint8_t dlc;      /* 0..8 */
    uint8_t data[8];
} hdc_fdcan_frame;

/* Nominal bit timing in time quanta (tq); the register holds each value minus one. */
typedef struct {
    uint16_t prescaler; /* 1..512: kernel clock cycles per tq */
    uint16_t tseg1;     /* 2..256: propagation + phase segment 1 */
    uint8_t tseg2;      /* 2..128: phase segment 2 */
    uint8_t sjw;        /* 1..tseg2: resynchronisation jump width */
} hdc_fdcan_bit_timing;

typedef struct {
    hdc_fdcan_bit_timing timing;
    const uint16_t *std_ids;   /* identifiers to accept, each <= 0x7FF */
    uint8_t std_id_count;      /* 1..HDC_FDCAN_MAX_IDS */
    bool disable_retransmission; /* CCCR.DAR: a frame that loses or is not acked is dropped */
} hdc_fdcan_config;

/* Counters (saturating). Written by the ISR unless marked (main). */
typedef struct {
    volatile uint32_t rx_frames;        /* frames moved from RX FIFO 0 into the ring */
    volatile uint32_t rx_ring_overruns; /* frames dropped: the software ring was full */
    volatile uint32_t rx_fifo_lost;     /* IR.RF0L events: FIFO full, >= 1 frame lost each */
    volatile uint32_t rx_fifo_full;     /* IR.RF0F events */
    volatile uint32_t rx_rejected;      /* FIFO elements that were not classic data frames */
    volatile uint32_t bus_off_events;   /* entries into bus-off (IR.BO with PSR.BO) */
    volatile uint32_t error_passive_events;
    volatile uint32_t warning_events;
    uint32_t bus_off_recoveries;        /* (main) recoveries started: CCCR.INIT cleared */
    uint32_t tx_frames;                 /* (main) frames queued in the TX FIFO */
    uint32_t tx_fifo_full;              /* (main) send refused, TX FIFO full */
    uint32_t tx_bus_off_drops;          /* (main) send refused during bus-off */
    uint32_t protocol_errors;           /* (main) sum of ECR.CEL readings */
} hdc_fdcan_counters;

/* Error state as last read by hdc_fdcan_service (main). */
typedef struct {
    uint8_t tec;            /* transmit error counter */
    uint8_t rec;            /* receive error counter (0..127) */
    bool rx_error_passive;  /* ECR.RP */
    bool error_passive;     /* PSR.EP */
    bool warning;           /* PSR.EW */
    bool bus_off;           /* PSR.BO */
    volatile uint8_t last_error_code; /* PSR.LEC of the last error seen (0 = none yet); set
                                       * by the ISR too: reading PSR resets LEC to 7 */
} hdc_fdcan_errors;

typedef struct {
    hdc_g4_fdcan_regs *regs;
    volatile uint32_t *ram;       /* this instance's HDC_FDCAN_RAM_WORDS message RAM words */
    hdc_fdcan_frame ring[HDC_FDCAN_RX_RING];
    volatile uint8_t ring_head;   /* next slot the ISR fills */
    volatile uint8_t ring_tail;   /* next slot the main loop takes */
    bool recovering;              /* (main) recovery started, PSR.BO not yet clear */
    hdc_fdcan_counters counters;
    hdc_fdcan_errors errors;
} hdc_fdcan;

/* Bit timing for bitrate from kernel_hz: the smallest prescaler that gives an integer
 * number of 8..25 tq per bit (ISO 11898-1's range), the sample point nearest to
 * sample_point_permille (500..950), SJW = phase segment 2. */
hdc_fdcan_status hdc_fdcan_timing_for(uint32_t kernel_hz, uint32_t bitrate,
                                      uint16_t sample_point_permille, hdc_fdcan_bit_timing *out);

/* Full initialisation (RM0440 44.3.2 "Software initialization"); the peripheral clock must
 * be on. Returns with the node on the bus (CCCR.INIT clear) or an error. */
hdc_fdcan_status hdc_fdcan_init(hdc_fdcan *can, hdc_g4_fdcan_regs *regs, volatile uint32_t *ram,
                                const hdc_fdcan_config *cfg);

/* Interrupt line 0 handler body: flags, counters, RX FIFO 0 into the ring. */
void hdc_fdcan_isr(hdc_fdcan *can);

/* Next received frame from the ring (main loop); false when there is none. */
bool hdc_fdcan_receive(hdc_fdcan *can, hdc_fdcan_frame *frame);

/* Queue one frame in the TX FIFO. */
hdc_fdcan_status hdc_fdcan_send(hdc_fdcan *can, const hdc_fdcan_frame *frame);

/* Free TX FIFO elements (0..3). */
uint32_t hdc_fdcan_tx_free(const hdc_fdcan *can);

/* Main-loop housekeeping: error counters into can->errors; bus-off recovery. */
void hdc_fdcan_service(hdc_fdcan *can);

#endif
