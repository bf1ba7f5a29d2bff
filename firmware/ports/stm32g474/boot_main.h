/* The bootloader's entry after its reset handler (boot_startup.c). */
#ifndef HDC_G4_BOOT_MAIN_H
#define HDC_G4_BOOT_MAIN_H

#include <stdbool.h>

/* programming: the mailbox said "programming requested" (the application answered DSC 02):
 * start the UDS server in the programming session, with no listen window. Does not return. */
void hdc_g4_boot_main(bool programming);

/* FDCAN1_IT0 of the bootloader's table (boot_startup.c). */
void hdc_g4_boot_fdcan1_it0_handler(void);

#endif
