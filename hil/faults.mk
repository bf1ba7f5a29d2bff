# The fault-injection bench of issue 14 (hil/faults): the paper task under each fault kind of
# hil/bench/wire_faults.py at several rates, with a twin drive on the wire without the faults.
# Prints the table, writes out/faults/faults.json (and faults.md); fails when a faulty frame was
# acted on or taken, or fewer than 100,000 faults were injected. Included by the Makefile.
# FAULTS_JOBS: processes (default: one per CPU).

FAULTS_JOBS ?= $(shell nproc 2>/dev/null || echo 2)

.PHONY: faults

faults: native venv
	$(VPY) -m hil.faults --out out/faults --jobs $(FAULTS_JOBS)
