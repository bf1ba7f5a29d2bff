/* The vector table's type and the entry points the two images' tables name (startup.c for
 * the application, boot_startup.c for the bootloader). */
#ifndef HDC_G4_STARTUP_H
#define HDC_G4_STARTUP_H

#include <stdint.h>

#include "board.h"

typedef void (*hdc_g4_handler)(void);

/* The table as a struct, so that the stack pointer (an object address) and the handlers
 * (function addresses) keep their own types: no pointer casts in ISO C. 16 system entries
 * (the first is the stack), then the 102 interrupts of RM0440 table 97. */
typedef struct {
    uint32_t *initial_sp;
    hdc_g4_handler system[15];
    hdc_g4_handler irq[HDC_G4_IRQ_COUNT];
} hdc_g4_vector_table;

/* sections.ld: the start of this image's .vectors, what each reset handler writes to VTOR
 * (only its address is used). */
extern const uint32_t __hdc_vectors_start;

/* The application's (startup.c, main.c). */
void hdc_g4_reset_handler(void);
void hdc_g4_fdcan1_it0_handler(void);
void hdc_g4_tim6_handler(void);
int main(void);

#endif
