"""Acceptance 5 at process level: without the unlock nothing is erased or downloaded (NRC
0x33); a wrong key is 0x35, the third in a row 0x36 and then every seed 0x37 for the delay; a
key recorded in an earlier session is worthless (0x35: every seed is new); after a valid unlock
the update goes through; S3 (5 s without a request) relocks. The keys are the development
service key and a throwaway one; the drive is hdc-boot with the probe image."""
from __future__ import annotations

import time
from pathlib import Path

import pytest
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from udsoncan.exceptions import NegativeResponseException

from host.flash import dids, keys, security

from .process_bench import BootBench, FlashError, client_for, flasher_for, images, write_factory
from .uds_pump import refusal_code

S3_S = 5.0                      # the server's S3 (uds_server.h): waited out, never asserted



def test_security_access_guards_erase_and_download(tmp_path: Path) -> None:
    flash = tmp_path / "flash.bin"
    write_factory(flash, "probe_n")
    service = keys.load_private(keys.DEV_KEYS / "service.pem")
    rogue = Ed25519PrivateKey.generate()
    new = images("probe_n1")[1]
    with BootBench(flash, log=tmp_path / "boot.log") as bench:
        bench.power_on()
        with client_for(bench) as client:
            f = flasher_for(client, bench)
            state = f.enter_programming()
            base = state.target_base
            # no unlock: erase and download refused, and nothing is written
            with pytest.raises(FlashError) as e:
                f.erase(base, len(new))
            assert e.value.nrc == 0x33
            with pytest.raises(FlashError) as e:
                f.request_download(base, len(new))
            assert e.value.nrc == 0x33
            assert bench.decide()["slots"]["B"]["class"] == "empty"

            # a valid unlock (after the power-on delay), its key recorded
            deadline = time.monotonic() + 30
            while True:
                try:
                    seed1 = bytes(client.request_seed(1).service_data.seed)
                    break
                except NegativeResponseException as x:
                    assert x.response.code == 0x37 and time.monotonic() < deadline
                    time.sleep(0.2)
            key1 = security.unlock_key(service, 1, seed1)
            client.send_key(2, key1)
            f.erase(base, len(new))                    # unlocked: allowed

            # a new session relocks; the recorded key does not open it again
            f.enter_programming()
            seed2 = bytes(client.request_seed(1).service_data.seed)
            assert seed2 != seed1
            assert refusal_code(lambda: client.send_key(2, key1)) == 0x35
            # three wrong keys in a row: 0x35, 0x35, 0x36, then no seed (0x37)
            client.send_key(2, security.unlock_key(service, 1, bytes(client.request_seed(1).service_data.seed)))
            f.enter_programming()                      # relock, counter back to zero
            for expected in (0x35, 0x35, 0x36):
                seed = bytes(client.request_seed(1).service_data.seed)
                forged = security.unlock_key(rogue, 1, seed)
                assert refusal_code(lambda: client.send_key(2, forged)) == expected
            assert refusal_code(lambda: client.request_seed(1)) == 0x37
            with pytest.raises(FlashError) as e:
                f.request_download(base, len(new))
            assert e.value.nrc == 0x33

        # a power cycle clears the RAM counters; the unlocked update then goes through
        bench.power_cut()
        bench.power_on()
        with client_for(bench) as client:
            f = flasher_for(client, bench)
            result = f.update(images("probe_n1"), wait_confirmed_s=60)
            assert (result.version_after, result.confirmed) == ("1.1.0+probe", True)


def test_s3_relocks_an_unlocked_bootloader(tmp_path: Path) -> None:
    """A bootloader with no image stays in it: unlocked in the programming session, then
    silence longer than S3: it is back in the default session, where nothing is erased (0x7F),
    and the programming session has to be entered and unlocked again."""
    flash = tmp_path / "flash.bin"          # created erased by hdc-boot: no image at all
    with BootBench(flash, log=tmp_path / "boot.log") as bench:
        bench.power_on()
        with client_for(bench) as client:
            f = flasher_for(client, bench)
            state = f.enter_programming()
            assert state.running is None and state.target == "A"
            f.unlock()
            f.erase(state.target_base, 4096)           # unlocked
            time.sleep(S3_S + 1.0)                     # no request for longer than S3
            session = client.read_data_by_identifier([dids.ACTIVE_SESSION]).service_data.values
            assert session[dids.ACTIVE_SESSION] == 1
            with pytest.raises(FlashError) as e:
                f.erase(state.target_base, 4096)
            assert e.value.nrc == 0x7F
        assert bench.alive               # no image: it stayed in the bootloader all along
