/* STM32G474 register blocks used by this port, and nothing more: no vendor header exists on
 * the build machines, so each block is written here from RM0440 (STM32G4 reference manual,
 * rev. 8) with the section it comes from. Blocks are structs laid out like the peripheral, so
 * that a driver takes a pointer to one (the real address on the target, a fake in host tests)
 * instead of reaching for a fixed address. The absolute addresses live in board.h only.
 *
 * Offsets are checked at compile time (HDC_G4_OFFSET_CHECK) against the register maps. */
#ifndef HDC_G4_REGS_H
#define HDC_G4_REGS_H

#include <stddef.h>
#include <stdint.h>

/* C99 has no static_assert: a negative array size stops the build when a check fails. */
#define HDC_G4_CHECK_CAT2(a, b) a##b
#define HDC_G4_CHECK_CAT(a, b) HDC_G4_CHECK_CAT2(a, b)
#define HDC_G4_OFFSET_CHECK(type, field, offset) \
    typedef char HDC_G4_CHECK_CAT(hdc_g4_offset_check_, __LINE__)[(offsetof(type, field) == (offset)) ? 1 : -1]

/* ---------------------------------------------------------------------------------------
 * FDCAN, RM0440 44.4 (FDCAN registers), register map 44.4.36. */
typedef struct {
    volatile uint32_t CREL;   /* 0x000 core release */
    volatile uint32_t ENDN;   /* 0x004 endian (reads 0x87654321) */
    uint32_t reserved0;       /* 0x008 */
    volatile uint32_t DBTP;   /* 0x00C data bit timing (CAN-FD data phase; unused here) */
    volatile uint32_t TEST;   /* 0x010 */
    volatile uint32_t RWD;    /* 0x014 RAM watchdog */
    volatile uint32_t CCCR;   /* 0x018 CC control */
    volatile uint32_t NBTP;   /* 0x01C nominal bit timing and prescaler */
    volatile uint32_t TSCC;   /* 0x020 */
    volatile uint32_t TSCV;   /* 0x024 */
    volatile uint32_t TOCC;   /* 0x028 */
    volatile uint32_t TOCV;   /* 0x02C */
    uint32_t reserved1[4];    /* 0x030-0x03C */
    volatile uint32_t ECR;    /* 0x040 error counters */
    volatile uint32_t PSR;    /* 0x044 protocol status */
    volatile uint32_t TDCR;   /* 0x048 */
    uint32_t reserved2;       /* 0x04C */
    volatile uint32_t IR;     /* 0x050 interrupt flags (write 1 to clear) */
    volatile uint32_t IE;     /* 0x054 interrupt enable */
    volatile uint32_t ILS;    /* 0x058 interrupt line select */
    volatile uint32_t ILE;    /* 0x05C interrupt line enable */
    uint32_t reserved3[8];    /* 0x060-0x07C */
    volatile uint32_t RXGFC;  /* 0x080 global filter configuration */
    volatile uint32_t XIDAM;  /* 0x084 */
    volatile uint32_t HPMS;   /* 0x088 */
    uint32_t reserved4;       /* 0x08C */
    volatile uint32_t RXF0S;  /* 0x090 RX FIFO 0 status */
    volatile uint32_t RXF0A;  /* 0x094 RX FIFO 0 acknowledge */
    volatile uint32_t RXF1S;  /* 0x098 */
    volatile uint32_t RXF1A;  /* 0x09C */
    uint32_t reserved5[8];    /* 0x0A0-0x0BC */
    volatile uint32_t TXBC;   /* 0x0C0 TX buffer configuration */
    volatile uint32_t TXFQS;  /* 0x0C4 TX FIFO/queue status */
    volatile uint32_t TXBRP;  /* 0x0C8 TX request pending */
    volatile uint32_t TXBAR;  /* 0x0CC TX add request */
    volatile uint32_t TXBCR;  /* 0x0D0 */
    volatile uint32_t TXBTO;  /* 0x0D4 */
    volatile uint32_t TXBCF;  /* 0x0D8 */
    volatile uint32_t TXBTIE; /* 0x0DC */
    volatile uint32_t TXBCIE; /* 0x0E0 */
    volatile uint32_t TXEFS;  /* 0x0E4 */
    volatile uint32_t TXEFA;  /* 0x0E8 */
} hdc_g4_fdcan_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, CCCR, 0x018);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, NBTP, 0x01C);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, ECR, 0x040);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, IR, 0x050);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, RXGFC, 0x080);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, RXF0S, 0x090);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, TXBC, 0x0C0);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, TXBAR, 0x0CC);
HDC_G4_OFFSET_CHECK(hdc_g4_fdcan_regs, TXEFA, 0x0E8);

/* CCCR, RM0440 44.4.7 */
#define HDC_FDCAN_CCCR_INIT (1UL << 0)  /* initialization: the bus is left while set */
#define HDC_FDCAN_CCCR_CCE (1UL << 1)   /* configuration change enable (only with INIT) */
#define HDC_FDCAN_CCCR_ASM (1UL << 2)   /* restricted operation */
#define HDC_FDCAN_CCCR_CSA (1UL << 3)   /* clock stop acknowledge */
#define HDC_FDCAN_CCCR_CSR (1UL << 4)   /* clock stop request */
#define HDC_FDCAN_CCCR_MON (1UL << 5)   /* bus monitoring */
#define HDC_FDCAN_CCCR_DAR (1UL << 6)   /* disable automatic retransmission */
#define HDC_FDCAN_CCCR_TEST (1UL << 7)
#define HDC_FDCAN_CCCR_FDOE (1UL << 8)  /* FD operation enable */
#define HDC_FDCAN_CCCR_BRSE (1UL << 9)  /* bit rate switching enable */
#define HDC_FDCAN_CCCR_PXHD (1UL << 12) /* protocol exception handling disable */
#define HDC_FDCAN_CCCR_TXP (1UL << 14)  /* transmit pause */
#define HDC_FDCAN_CCCR_NISO (1UL << 15)

/* NBTP, RM0440 44.4.8: every field holds its value minus one */
#define HDC_FDCAN_NBTP_NTSEG2_POS 0U  /* 7 bits */
#define HDC_FDCAN_NBTP_NTSEG1_POS 8U  /* 8 bits */
#define HDC_FDCAN_NBTP_NBRP_POS 16U   /* 9 bits */
#define HDC_FDCAN_NBTP_NSJW_POS 25U   /* 7 bits */

/* ECR, RM0440 44.4.13 */
#define HDC_FDCAN_ECR_TEC_MASK 0xFFUL        /* transmit error counter [7:0] */
#define HDC_FDCAN_ECR_REC_POS 8U             /* receive error counter [14:8] */
#define HDC_FDCAN_ECR_REC_MASK 0x7FUL
#define HDC_FDCAN_ECR_RP (1UL << 15)         /* receive error passive */
#define HDC_FDCAN_ECR_CEL_POS 16U            /* error logging [23:16], cleared by reading */
#define HDC_FDCAN_ECR_CEL_MASK 0xFFUL

/* PSR, RM0440 44.4.14 */
#define HDC_FDCAN_PSR_LEC_MASK 0x7UL  /* last error code (7: no change since last read) */
#define HDC_FDCAN_PSR_EP (1UL << 5)   /* error passive */
#define HDC_FDCAN_PSR_EW (1UL << 6)   /* warning (a counter >= 96) */
#define HDC_FDCAN_PSR_BO (1UL << 7)   /* bus-off */

/* IR and IE (same bit positions), RM0440 44.4.16/17 */
#define HDC_FDCAN_IR_RF0N (1UL << 0)  /* RX FIFO 0 new message */
#define HDC_FDCAN_IR_RF0F (1UL << 1)  /* RX FIFO 0 full */
#define HDC_FDCAN_IR_RF0L (1UL << 2)  /* RX FIFO 0 message lost */
#define HDC_FDCAN_IR_TC (1UL << 7)
#define HDC_FDCAN_IR_TFE (1UL << 9)
#define HDC_FDCAN_IR_ELO (1UL << 16)  /* error logging overflow */
#define HDC_FDCAN_IR_EP (1UL << 17)   /* error passive status changed */
#define HDC_FDCAN_IR_EW (1UL << 18)   /* warning status changed */
#define HDC_FDCAN_IR_BO (1UL << 19)   /* bus-off status changed */
#define HDC_FDCAN_IR_PEA (1UL << 21)  /* protocol error, arbitration phase */
#define HDC_FDCAN_IR_ARA (1UL << 23)  /* access to reserved address */
#define HDC_FDCAN_IR_ALL 0x00FFFFFFUL

/* ILE, RM0440 44.4.19 (ILS = 0: every group on line 0) */
#define HDC_FDCAN_ILE_EINT0 (1UL << 0)

/* RXGFC, RM0440 44.4.20 */
#define HDC_FDCAN_RXGFC_RRFE (1UL << 0) /* reject remote frames, extended */
#define HDC_FDCAN_RXGFC_RRFS (1UL << 1) /* reject remote frames, standard */
#define HDC_FDCAN_RXGFC_ANFE_POS 2U     /* non-matching extended: 2/3 = reject */
#define HDC_FDCAN_RXGFC_ANFS_POS 4U     /* non-matching standard: 2/3 = reject */
#define HDC_FDCAN_RXGFC_F0OM (1UL << 9) /* FIFO 0 overwrite mode (0: blocking) */
#define HDC_FDCAN_RXGFC_LSS_POS 16U     /* standard filter list size, 0..28 */
#define HDC_FDCAN_RXGFC_LSE_POS 24U     /* extended filter list size, 0..8 */
#define HDC_FDCAN_NONMATCH_REJECT 2UL

/* RXF0S and RXF0A, RM0440 44.4.23/24 */
#define HDC_FDCAN_RXF0S_F0FL_MASK 0xFUL /* fill level [3:0] */
#define HDC_FDCAN_RXF0S_F0GI_POS 8U     /* get index [9:8] */
#define HDC_FDCAN_RXF0S_F0PI_POS 16U    /* put index [17:16] */
#define HDC_FDCAN_RXF0S_F0F (1UL << 24) /* full */
#define HDC_FDCAN_RXF0S_RF0L (1UL << 25) /* message lost */
#define HDC_FDCAN_INDEX_MASK 0x3UL

/* TXBC and TXFQS, RM0440 44.4.27/28 */
#define HDC_FDCAN_TXBC_TFQM (1UL << 24)   /* 0: FIFO mode, 1: queue */
#define HDC_FDCAN_TXFQS_TFFL_MASK 0x7UL   /* free level [2:0] */
#define HDC_FDCAN_TXFQS_TFGI_POS 8U       /* get index [9:8] */
#define HDC_FDCAN_TXFQS_TFQPI_POS 16U     /* put index [17:16] */
#define HDC_FDCAN_TXFQS_TFQF (1UL << 21)  /* full */

/* Message RAM, RM0440 44.3.3: the G4's layout is fixed (no SIDFC/RXF0C start addresses as on
 * other M_CAN parts), 212 words per instance, word access only. Offsets in 32-bit words. */
enum {
    HDC_FDCAN_STD_FILTERS = 28,   /* 1 word each */
    HDC_FDCAN_EXT_FILTERS = 8,    /* 2 words each */
    HDC_FDCAN_RX_FIFO_DEPTH = 3,  /* elements per RX FIFO */
    HDC_FDCAN_TX_BUFFERS = 3,     /* TX FIFO elements */
    HDC_FDCAN_ELEMENT_WORDS = 18, /* RX and TX elements: 2 header words + 64 data bytes */
    HDC_FDCAN_RAM_STD_FILTER = 0x000 / 4,
    HDC_FDCAN_RAM_EXT_FILTER = 0x070 / 4,
    HDC_FDCAN_RAM_RX_FIFO0 = 0x0B0 / 4,
    HDC_FDCAN_RAM_RX_FIFO1 = 0x188 / 4,
    HDC_FDCAN_RAM_TX_EVENT = 0x260 / 4,
    HDC_FDCAN_RAM_TX_BUFFER = 0x278 / 4,
    HDC_FDCAN_RAM_WORDS = 0x350 / 4
};

/* Standard filter element, RM0440 44.3.11 (Figure 44.3.?: SFT, SFEC, SFID1, SFID2) */
#define HDC_FDCAN_SFT_DUAL (1UL << 30)      /* SFT = 01: match SFID1 or SFID2 */
#define HDC_FDCAN_SFEC_FIFO0 (1UL << 27)    /* SFEC = 001: store in RX FIFO 0 */
#define HDC_FDCAN_SFID1_POS 16U
/* RX/TX element header, RM0440 44.3.9/44.3.10 */
#define HDC_FDCAN_ELEM_XTD (1UL << 30)
#define HDC_FDCAN_ELEM_RTR (1UL << 29)
#define HDC_FDCAN_ELEM_STDID_POS 18U
#define HDC_FDCAN_ELEM_DLC_POS 16U
#define HDC_FDCAN_ELEM_FDF (1UL << 21)
#define HDC_FDCAN_ELEM_BRS (1UL << 20)

/* ---------------------------------------------------------------------------------------
 * Embedded flash interface, RM0440 3.7 (FLASH registers). */
typedef struct {
    volatile uint32_t ACR;      /* 0x00 access control */
    volatile uint32_t PDKEYR;   /* 0x04 */
    volatile uint32_t KEYR;     /* 0x08 key (unlocks CR) */
    volatile uint32_t OPTKEYR;  /* 0x0C */
    volatile uint32_t SR;       /* 0x10 status (error flags write 1 to clear) */
    volatile uint32_t CR;       /* 0x14 control */
    volatile uint32_t ECCR;     /* 0x18 */
    uint32_t reserved0;         /* 0x1C */
    volatile uint32_t OPTR;     /* 0x20 option bytes as loaded */
} hdc_g4_flash_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_flash_regs, KEYR, 0x08);
HDC_G4_OFFSET_CHECK(hdc_g4_flash_regs, SR, 0x10);
HDC_G4_OFFSET_CHECK(hdc_g4_flash_regs, CR, 0x14);
HDC_G4_OFFSET_CHECK(hdc_g4_flash_regs, ECCR, 0x18);
HDC_G4_OFFSET_CHECK(hdc_g4_flash_regs, OPTR, 0x20);

/* ACR, RM0440 3.7.1 */
#define HDC_FLASH_ACR_LATENCY_MASK 0xFUL
#define HDC_FLASH_ACR_PRFTEN (1UL << 8)
#define HDC_FLASH_ACR_ICEN (1UL << 9)
#define HDC_FLASH_ACR_DCEN (1UL << 10)
#define HDC_FLASH_ACR_ICRST (1UL << 11)
#define HDC_FLASH_ACR_DCRST (1UL << 12)
/* KEYR, RM0440 3.3.5 (unlocking the flash memory) */
#define HDC_FLASH_KEY1 0x45670123UL
#define HDC_FLASH_KEY2 0xCDEF89ABUL
/* SR, RM0440 3.7.5 */
#define HDC_FLASH_SR_EOP (1UL << 0)
#define HDC_FLASH_SR_OPERR (1UL << 1)
#define HDC_FLASH_SR_PROGERR (1UL << 3)  /* target double word was not erased */
#define HDC_FLASH_SR_WRPERR (1UL << 4)   /* write-protected area */
#define HDC_FLASH_SR_PGAERR (1UL << 5)   /* programming alignment */
#define HDC_FLASH_SR_SIZERR (1UL << 6)
#define HDC_FLASH_SR_PGSERR (1UL << 7)   /* programming sequence */
#define HDC_FLASH_SR_MISERR (1UL << 8)
#define HDC_FLASH_SR_FASTERR (1UL << 9)
#define HDC_FLASH_SR_RDERR (1UL << 14)
#define HDC_FLASH_SR_OPTVERR (1UL << 15)
#define HDC_FLASH_SR_BSY (1UL << 16)
#define HDC_FLASH_SR_ERRORS (HDC_FLASH_SR_OPERR | HDC_FLASH_SR_PROGERR | HDC_FLASH_SR_WRPERR | \
                             HDC_FLASH_SR_PGAERR | HDC_FLASH_SR_SIZERR | HDC_FLASH_SR_PGSERR | \
                             HDC_FLASH_SR_MISERR | HDC_FLASH_SR_FASTERR | HDC_FLASH_SR_RDERR | \
                             HDC_FLASH_SR_OPTVERR)
/* CR, RM0440 3.7.6 */
#define HDC_FLASH_CR_PG (1UL << 0)
#define HDC_FLASH_CR_PER (1UL << 1)
#define HDC_FLASH_CR_PNB_POS 3U          /* page number [9:3] within the bank */
#define HDC_FLASH_CR_PNB_MASK 0x7FUL
#define HDC_FLASH_CR_BKER (1UL << 11)    /* bank 2 (dual-bank mode only) */
#define HDC_FLASH_CR_STRT (1UL << 16)
#define HDC_FLASH_CR_LOCK (1UL << 31)
/* OPTR, RM0440 3.7.8 */
#define HDC_FLASH_OPTR_DBANK (1UL << 22) /* 1: two banks of 2 KiB pages (factory default) */
/* ECCR, RM0440 3.7.7 (bit positions cross-checked against libopencm3's stm32/g4/flash.h):
 * the address of an ECC error as a byte offset within its bank (dual bank) or the array */
#define HDC_FLASH_ECCR_ADDR_MASK 0x7FFFFUL  /* ADDR_ECC [18:0] */
#define HDC_FLASH_ECCR_BK_ECC (1UL << 21)   /* the error is in bank 2 */
#define HDC_FLASH_ECCR_SYSF_ECC (1UL << 22) /* the error is in system flash (ST's loader) */
#define HDC_FLASH_ECCR_ECCCIE (1UL << 24)   /* interrupt on a corrected error (not used) */
#define HDC_FLASH_ECCR_ECCC (1UL << 30)     /* single error corrected (rc_w1) */
#define HDC_FLASH_ECCR_ECCD (1UL << 31)     /* double error detected: the NMI (rc_w1) */

/* ---------------------------------------------------------------------------------------
 * Reset and clock control, RM0440 7.4 (RCC registers), map 7.4.33. */
typedef struct {
    volatile uint32_t CR;          /* 0x00 */
    volatile uint32_t ICSCR;       /* 0x04 */
    volatile uint32_t CFGR;        /* 0x08 */
    volatile uint32_t PLLCFGR;     /* 0x0C */
    uint32_t reserved0[2];         /* 0x10-0x14 */
    volatile uint32_t CIER;        /* 0x18 */
    volatile uint32_t CIFR;        /* 0x1C */
    volatile uint32_t CICR;        /* 0x20 */
    uint32_t reserved1;            /* 0x24 */
    volatile uint32_t AHB1RSTR;    /* 0x28 */
    volatile uint32_t AHB2RSTR;    /* 0x2C */
    volatile uint32_t AHB3RSTR;    /* 0x30 */
    uint32_t reserved2;            /* 0x34 */
    volatile uint32_t APB1RSTR1;   /* 0x38 */
    volatile uint32_t APB1RSTR2;   /* 0x3C */
    volatile uint32_t APB2RSTR;    /* 0x40 */
    uint32_t reserved3;            /* 0x44 */
    volatile uint32_t AHB1ENR;     /* 0x48 */
    volatile uint32_t AHB2ENR;     /* 0x4C */
    volatile uint32_t AHB3ENR;     /* 0x50 */
    uint32_t reserved4;            /* 0x54 */
    volatile uint32_t APB1ENR1;    /* 0x58 */
    volatile uint32_t APB1ENR2;    /* 0x5C */
    volatile uint32_t APB2ENR;     /* 0x60 */
    uint32_t reserved5[9];         /* 0x64-0x84 */
    volatile uint32_t CCIPR;       /* 0x88 peripheral independent clock configuration */
    uint32_t reserved6;            /* 0x8C */
    volatile uint32_t BDCR;        /* 0x90 */
    volatile uint32_t CSR;         /* 0x94 control/status (LSI, reset flags) */
    volatile uint32_t CRRCR;       /* 0x98 clock recovery RC (HSI48, the RNG's clock) */
} hdc_g4_rcc_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_rcc_regs, PLLCFGR, 0x0C);
HDC_G4_OFFSET_CHECK(hdc_g4_rcc_regs, AHB2ENR, 0x4C);
HDC_G4_OFFSET_CHECK(hdc_g4_rcc_regs, APB1ENR1, 0x58);
HDC_G4_OFFSET_CHECK(hdc_g4_rcc_regs, CCIPR, 0x88);
HDC_G4_OFFSET_CHECK(hdc_g4_rcc_regs, CSR, 0x94);
HDC_G4_OFFSET_CHECK(hdc_g4_rcc_regs, CRRCR, 0x98);

#define HDC_RCC_CR_HSION (1UL << 8)
#define HDC_RCC_CR_HSIRDY (1UL << 10)
#define HDC_RCC_CR_HSEON (1UL << 16)
#define HDC_RCC_CR_HSERDY (1UL << 17)
#define HDC_RCC_CR_PLLON (1UL << 24)
#define HDC_RCC_CR_PLLRDY (1UL << 25)
#define HDC_RCC_CFGR_SW_MASK 0x3UL       /* 01 HSI16, 10 HSE, 11 PLL */
#define HDC_RCC_CFGR_SW_PLL 0x3UL
#define HDC_RCC_CFGR_SWS_POS 2U
#define HDC_RCC_CFGR_HPRE_POS 4U         /* AHB prescaler: 0xxx /1, 1000 /2 */
#define HDC_RCC_CFGR_HPRE_MASK (0xFUL << 4)
#define HDC_RCC_CFGR_HPRE_DIV2 (0x8UL << 4)
#define HDC_RCC_CFGR_PPRE1_MASK (0x7UL << 8)  /* APB1 prescaler (0xx: /1) */
#define HDC_RCC_CFGR_PPRE2_MASK (0x7UL << 11) /* APB2 prescaler */
#define HDC_RCC_PLLCFGR_SRC_HSI16 0x2UL
#define HDC_RCC_PLLCFGR_SRC_HSE 0x3UL
#define HDC_RCC_PLLCFGR_PLLM_POS 4U      /* M = PLLM + 1 */
#define HDC_RCC_PLLCFGR_PLLN_POS 8U      /* N, 8..127 */
#define HDC_RCC_PLLCFGR_PLLREN (1UL << 24)
#define HDC_RCC_PLLCFGR_PLLR_POS 25U     /* 00: /2 */
#define HDC_RCC_AHB2ENR_GPIOAEN (1UL << 0)
#define HDC_RCC_AHB2ENR_RNGEN (1UL << 26)   /* RM0440 7.4.15 */
#define HDC_RCC_APB1ENR1_RTCAPBEN (1UL << 10) /* RTC and TAMP bus clock (backup registers) */
#define HDC_RCC_APB1ENR1_TIM6EN (1UL << 4)
#define HDC_RCC_APB1ENR1_WWDGEN (1UL << 11) /* RM0440 7.4.17: WWDG bus clock */
#define HDC_RCC_APB1ENR1_FDCANEN (1UL << 25)
#define HDC_RCC_APB1ENR1_PWREN (1UL << 28)
#define HDC_RCC_CCIPR_FDCANSEL_POS 24U   /* 00 HSE, 01 PLL Q, 10 PCLK1 */
#define HDC_RCC_CCIPR_FDCANSEL_MASK (0x3UL << 24)
#define HDC_RCC_CCIPR_FDCANSEL_PCLK1 (0x2UL << 24)
#define HDC_RCC_CSR_LSION (1UL << 0)
#define HDC_RCC_CSR_LSIRDY (1UL << 1)
#define HDC_RCC_CSR_RMVF (1UL << 23)
#define HDC_RCC_CSR_IWDGRSTF (1UL << 29)
#define HDC_RCC_CSR_WWDGRSTF (1UL << 30)
#define HDC_RCC_CCIPR_CLK48SEL_MASK (0x3UL << 26) /* 00: HSI48 (reset value), the RNG's clock */
#define HDC_RCC_CRRCR_HSI48ON (1UL << 0)
#define HDC_RCC_CRRCR_HSI48RDY (1UL << 1)

/* ---------------------------------------------------------------------------------------
 * Power control, RM0440 6.4 (PWR registers). */
typedef struct {
    volatile uint32_t CR1;          /* 0x00 (VOS [10:9]: 01 = range 1, the reset value) */
    volatile uint32_t CR2;          /* 0x04 */
    volatile uint32_t CR3;          /* 0x08 */
    volatile uint32_t CR4;          /* 0x0C */
    volatile uint32_t SR1;          /* 0x10 */
    volatile uint32_t SR2;          /* 0x14 (VOSF, bit 10: regulator still settling) */
    uint32_t reserved0[26];         /* 0x18-0x7C */
    volatile uint32_t CR5;          /* 0x80 (R1MODE, bit 8: 0 = range 1 boost) */
} hdc_g4_pwr_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_pwr_regs, CR5, 0x80);
#define HDC_PWR_SR2_VOSF (1UL << 10)
#define HDC_PWR_CR1_DBP (1UL << 8)   /* backup domain (TAMP backup registers) write enable */
#define HDC_PWR_CR5_R1MODE (1UL << 8)

/* ---------------------------------------------------------------------------------------
 * GPIO, RM0440 9.4 (GPIO registers). */
typedef struct {
    volatile uint32_t MODER;   /* 0x00 2 bits/pin: 10 = alternate function */
    volatile uint32_t OTYPER;  /* 0x04 */
    volatile uint32_t OSPEEDR; /* 0x08 */
    volatile uint32_t PUPDR;   /* 0x0C */
    volatile uint32_t IDR;     /* 0x10 */
    volatile uint32_t ODR;     /* 0x14 */
    volatile uint32_t BSRR;    /* 0x18 */
    volatile uint32_t LCKR;    /* 0x1C */
    volatile uint32_t AFR[2];  /* 0x20 AFRL (pins 0-7), 0x24 AFRH (pins 8-15), 4 bits/pin */
    volatile uint32_t BRR;     /* 0x28 */
} hdc_g4_gpio_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_gpio_regs, AFR, 0x20);

/* ---------------------------------------------------------------------------------------
 * Basic timer TIM6, RM0440 29.4 (TIM6/TIM7 registers). */
typedef struct {
    volatile uint32_t CR1;    /* 0x00 CEN bit 0, URS bit 2 */
    volatile uint32_t CR2;    /* 0x04 */
    uint32_t reserved0;       /* 0x08 */
    volatile uint32_t DIER;   /* 0x0C UIE bit 0 */
    volatile uint32_t SR;     /* 0x10 UIF bit 0 (write 0 to clear) */
    volatile uint32_t EGR;    /* 0x14 UG bit 0 */
    uint32_t reserved1[3];    /* 0x18-0x20 */
    volatile uint32_t CNT;    /* 0x24 */
    volatile uint32_t PSC;    /* 0x28 */
    volatile uint32_t ARR;    /* 0x2C */
} hdc_g4_basic_timer_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_basic_timer_regs, CNT, 0x24);
HDC_G4_OFFSET_CHECK(hdc_g4_basic_timer_regs, ARR, 0x2C);
#define HDC_TIM_CR1_CEN (1UL << 0)
#define HDC_TIM_CR1_URS (1UL << 2)
#define HDC_TIM_DIER_UIE (1UL << 0)
#define HDC_TIM_SR_UIF (1UL << 0)
#define HDC_TIM_EGR_UG (1UL << 0)

/* ---------------------------------------------------------------------------------------
 * Independent watchdog, RM0440 41.4 (IWDG registers). */
typedef struct {
    volatile uint32_t KR;   /* 0x00 key */
    volatile uint32_t PR;   /* 0x04 prescaler: 0 = /4 ... 6 = /256 */
    volatile uint32_t RLR;  /* 0x08 reload, 12 bits */
    volatile uint32_t SR;   /* 0x0C PVU/RVU/WVU: an update is still in progress */
    volatile uint32_t WINR; /* 0x10 */
} hdc_g4_iwdg_regs;

#define HDC_IWDG_KEY_START 0xCCCCUL
#define HDC_IWDG_KEY_REFRESH 0xAAAAUL
#define HDC_IWDG_KEY_UNLOCK 0x5555UL

/* ---------------------------------------------------------------------------------------
 * System window watchdog, RM0440 chapter 43 (section numbers as in RM0440 rev. 4), registers
 * 43.5. Clocked from PCLK1: the 7-bit down-counter steps once every 4096 x 2^WDGTB PCLK1
 * cycles (43.3.4). It free-runs even while the watchdog is off; WDGA, once set, is cleared
 * only by a reset (43.3.2). With WDGA = 1 a reset follows when
 *   - the counter steps from 0x40 to 0x3F (T6 clears: too late), or
 *   - WWDG_CR is written while the counter is above W (CMP, figure "watchdog block
 *     diagram": too early), or
 *   - software writes T6 = 0 (43.3.3 note: a software reset).
 * The early-wakeup interrupt (EWI, counter = 0x40) is not used by this port. */
typedef struct {
    volatile uint32_t CR;   /* 0x00 control: T[6:0] counter, WDGA (reset value 0x7F) */
    volatile uint32_t CFR;  /* 0x04 configuration: W[6:0], EWI, WDGTB[2:0] (reset 0x7F) */
    volatile uint32_t SR;   /* 0x08 status: EWIF (rc_w0) */
} hdc_g4_wwdg_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_wwdg_regs, CR, 0x00);
HDC_G4_OFFSET_CHECK(hdc_g4_wwdg_regs, CFR, 0x04);
HDC_G4_OFFSET_CHECK(hdc_g4_wwdg_regs, SR, 0x08);

/* WWDG_CR, RM0440 43.5.1 */
#define HDC_WWDG_CR_T_MASK 0x7FUL      /* T[6:0]: the counter (read: its current value) */
#define HDC_WWDG_CR_T6 (1UL << 6)      /* written 0 with WDGA = 1: immediate reset */
#define HDC_WWDG_CR_WDGA (1UL << 7)    /* activation: set by software, cleared by reset only */
#define HDC_WWDG_COUNTER_RESET 0x3FUL  /* reached from 0x40: the reset */
/* WWDG_CFR, RM0440 43.5.2 */
#define HDC_WWDG_CFR_W_MASK 0x7FUL     /* W[6:0]: refresh allowed once the counter is <= W */
#define HDC_WWDG_CFR_EWI (1UL << 9)
#define HDC_WWDG_CFR_WDGTB_POS 11U     /* WDGTB[2:0]: prescaler 2^WDGTB after the fixed 4096 */
#define HDC_WWDG_CFR_WDGTB_MASK (0x7UL << 11)
#define HDC_WWDG_PRESCALER_BASE 4096UL
#define HDC_WWDG_WDGTB_MAX 7U
/* WWDG_SR, RM0440 43.5.3 */
#define HDC_WWDG_SR_EWIF (1UL << 0)

/* ---------------------------------------------------------------------------------------
 * True random number generator, RM0440 (RNG chapter; base 0x50060800 cross-checked against
 * libopencm3's g4/memorymap.h). Clocked from HSI48 (RCC_CCIPR.CLK48SEL = 00, the reset
 * value), bus clock RCC_AHB2ENR.RNGEN. */
typedef struct {
    volatile uint32_t CR;   /* 0x00 control: RNGEN, IE, CED */
    volatile uint32_t SR;   /* 0x04 status: DRDY, CECS, SECS, CEIS, SEIS */
    volatile uint32_t DR;   /* 0x08 data: one 32-bit random word per DRDY */
} hdc_g4_rng_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_rng_regs, DR, 0x08);
#define HDC_RNG_CR_RNGEN (1UL << 2)
#define HDC_RNG_CR_IE (1UL << 3)
#define HDC_RNG_CR_CED (1UL << 5)   /* 1 disables the clock error detection: kept 0 */
#define HDC_RNG_SR_DRDY (1UL << 0)
#define HDC_RNG_SR_CECS (1UL << 1)  /* clock error now */
#define HDC_RNG_SR_SECS (1UL << 2)  /* seed error now (the noise source failed its check) */
#define HDC_RNG_SR_CEIS (1UL << 5)  /* a clock error occurred (rc_w0) */
#define HDC_RNG_SR_SEIS (1UL << 6)  /* a seed error occurred (rc_w0) */

/* ---------------------------------------------------------------------------------------
 * Tamper and backup registers, RM0440 (TAMP chapter; base 0x40002400 cross-checked against
 * libopencm3's g4/memorymap.h): 32 backup registers
 * in the backup domain. They keep their value across a system reset (SYSRESETREQ, a
 * watchdog, NRST) and are cleared by a backup-domain reset or a tamper event; writes need
 * PWR_CR1.DBP, reads and writes the RTCAPB bus clock. */
typedef struct {
    volatile uint32_t CR1;       /* 0x000 */
    volatile uint32_t CR2;       /* 0x004 */
    volatile uint32_t CR3;       /* 0x008 */
    volatile uint32_t FLTCR;     /* 0x00C */
    uint32_t reserved0[7];       /* 0x010-0x028 */
    volatile uint32_t IER;       /* 0x02C */
    volatile uint32_t SR;        /* 0x030 */
    volatile uint32_t MISR;      /* 0x034 */
    uint32_t reserved1;          /* 0x038 */
    volatile uint32_t SCR;       /* 0x03C */
    uint32_t reserved2[48];      /* 0x040-0x0FC */
    volatile uint32_t BKPR[32];  /* 0x100 TAMP_BKP0R .. 0x17C TAMP_BKP31R */
} hdc_g4_tamp_regs;

HDC_G4_OFFSET_CHECK(hdc_g4_tamp_regs, SCR, 0x03C);
HDC_G4_OFFSET_CHECK(hdc_g4_tamp_regs, BKPR, 0x100);

#endif
