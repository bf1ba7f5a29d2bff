/* Entry points the vector table (startup.c) names; defined in startup.c and main.c. */
#ifndef HDC_G4_STARTUP_H
#define HDC_G4_STARTUP_H

void hdc_g4_reset_handler(void);
void hdc_g4_default_handler(void);
void hdc_g4_fdcan1_it0_handler(void);
void hdc_g4_tim6_handler(void);
int main(void);

#endif
