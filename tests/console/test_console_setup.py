"""How the console is set up and left, typed into tmux (issue 15): rates the bus cannot carry
are refused with the figures (defect 6), python-can's own configuration picks the bus
(defect 9), and leaving with unsaved parameter changes warns first (defect 10)."""
from __future__ import annotations

from pathlib import Path

from .tmux_console import TmuxConsole, loopback_console


def test_rates_beyond_the_bus_budget_are_refused_with_the_figures(tmp_path: Path) -> None:
    """1 Mbit/s carries the cyclic frames up to a 1110 Hz joint cycle within the 60 % budget
    (`python -m protocol.bus_budget`); ts = 1 ms at joint_ratio 10 is 10 kHz."""
    fast = tmp_path / "fast.toml"
    fast.write_text("[parameters]\nts = 0.002\nrho1 = 80\n")
    c = loopback_console(tmp_path)
    try:
        out = c.command("set ts 0.001", r"error: .*", 30)
        assert "10000 Hz joint cycle" in out and "540.5 % of the 1 Mbit/s bus" in out, out
        assert "budget of 60 %" in out and "ts must be at least 0.0090083 s" in out, out
        c.command("get ts", r"ts = 0\.01 s", 30)                  # nothing written
        out = c.command("set joint_ratio 100", r"error: .*", 30)  # 10 kHz the other way
        assert "10000 Hz joint cycle" in out, out
        c.command("get joint_ratio", r"joint_ratio = 10\b", 30)
        out = c.command(f"load {fast}", r"error: .*", 30)         # checked whole, first
        assert "ts = 0.002 s with joint_ratio = 10 is a 5000 Hz joint cycle" in out, out
        c.command("get rho1 ts", r"ts = 0\.01 s", 30)
        assert "rho1 = 100 N m" in c.screen()
        c.command("set ts 0.02", r"ts = 0\.02 s", 30)             # 500 Hz: 27 % of the bus
        c.command("set joint_ratio 5", r"joint_ratio = 5\b", 30)  # 250 Hz
    finally:
        c.close()


def _says(c: TmuxConsole, *patterns: str) -> str:
    text = ""
    for p in patterns:
        text = c.wait_for(p, 60)
    return text


def test_python_can_s_configuration_picks_the_bus(tmp_path: Path) -> None:
    """With no --interface hdcon takes python-can's configuration, as can.Bus() does: the
    [default] section of ~/.canrc, or CAN_INTERFACE / CAN_CHANNEL (no drive listens on these
    virtual channels: the console says which bus it tried, and what to check)."""
    home = tmp_path / "home"
    home.mkdir()
    (home / ".canrc").write_text("[default]\ninterface = virtual\nchannel = hdcon-canrc\n")
    c = TmuxConsole(["--store", str(tmp_path / "store.bin")], home)
    try:
        _says(c, r"connected to virtual hdcon-canrc \(python-can's configuration: ~/\.canrc\)"
              r", but: .*check that the drive is powered")
        assert "loopback bench" not in c.screen()
    finally:
        c.close()
    c = TmuxConsole(["--store", str(tmp_path / "store.bin")], tmp_path / "env-home",
                    env={"CAN_INTERFACE": "virtual", "CAN_CHANNEL": "hdcon-env"})
    try:
        _says(c, r"connected to virtual hdcon-env \(python-can's configuration: CAN_INTERFACE\)")
    finally:
        c.close()
    # --interface still wins over the configuration
    c = TmuxConsole(["--interface", "loopback", "--store", str(tmp_path / "store.bin")], home)
    try:
        _says(c, r"connected: loopback bench .*drive IDLE")
    finally:
        c.close()


def test_the_loopback_bench_with_a_channel_says_what_is_wrong(tmp_path: Path) -> None:
    c = TmuxConsole(["-i", "loopback", "-c", "vcan0"], tmp_path / "home")
    try:
        text = _says(c, r"CONSOLE-EXITED 2")
        assert "the loopback bench has no channel" in text, text
        assert "drop --channel vcan0, or name the bus's interface (e.g. --interface socketcan " \
               "--channel vcan0)" in text, text
        assert "needs --interface" not in text, text
    finally:
        c.close()


def test_leaving_with_unsaved_changes_warns_once(tmp_path: Path) -> None:
    c = loopback_console(tmp_path)
    try:
        c.command("set rho1 80", r"rho1 = 80 N m")
        c.command("set rho2 90", r"rho2 = 90 N m")
        out = c.command("quit", r"not saved: .*", 30)        # the prompt comes back
        assert "rho1, rho2 changed since the last save" in out, out
        assert "the loopback bench's drive ends with this console, so they are lost" in out
        assert "`save` keeps them; `quit` again leaves without saving" in out, out
        c.command("save", r"saved: store #1", 30)
        c.send("quit")                                         # saved: it leaves at once
        c.wait_for(r"CONSOLE-EXITED 0", 30)
    finally:
        c.close()
    c = loopback_console(tmp_path)
    try:
        c.command("set rho1 70", r"rho1 = 70 N m")
        c.command("quit", r"not saved: rho1 changed", 30)
        c.send("quit")                                         # the second one leaves
        c.wait_for(r"CONSOLE-EXITED 0", 30)
    finally:
        c.close()
    c = loopback_console(tmp_path)                                    # and rho1 70 is gone
    try:
        c.command("get rho1", r"rho1 = 80 N m", 30)
        c.key("C-d")                                           # Ctrl-D leaves (nothing unsaved)
        c.wait_for(r"CONSOLE-EXITED 0", 30)
    finally:
        c.close()
