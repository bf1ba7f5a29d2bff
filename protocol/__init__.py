"""The drive's CAN protocol on the Python side, written once and used by the bench (hil) and
the host tools (host): hdc.dbc (dbc), the AUTOSAR E2E profile 2 (e2e), the frame codec
(codec, on layouts generated from the DBC by frame_layout; codec_benchmark measures it), the
bus budget (bus_budget) and the parameter, trace and fault tables
(parameter_table). It imports neither hil nor host."""
