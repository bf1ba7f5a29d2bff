/* The drive's trace signal vector (protocol/trace.toml): what the trace buffer can record. */
#ifndef HDC_DRIVE_SIGNALS_H
#define HDC_DRIVE_SIGNALS_H

#include "drive.h"

/* Every signal of this joint tick, indexed by hdc_trace_signal_id; cmd is the tick's output. */
void hdc_drive_signals(const hdc_drive *drive, const hdc_command *cmd,
                       float out[HDC_TRACE_SIGNAL_COUNT]);

#endif
