"""The hardware-in-the-loop bench: the emulated arm, force sensor and surface (hil.plant), the
runners that put them and a drive on one CAN bus (hil.bench), the experiments run on it
(hil.experiments), and the scenario files that configure all three (hil.scenario).

hil imports the wire from protocol, never from host: host (console, drive client) may start a
bench, the bench never needs the console."""
