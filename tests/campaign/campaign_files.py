"""Small campaign files for the runner tests, written next to the test's results."""
from __future__ import annotations

from pathlib import Path

from hil.campaign.spec import Campaign, load_campaign
from hil.scenario import DEFAULT_SCENARIO

PLANTS = """
[[vary]]
name = "arm.m2"
scale = [0.7, 1.3]

[[vary]]
name = "arm.payload_mass"
uniform = [0.0, 3.0]

[[vary]]
name = "friction.coefficient"
uniform = [0.0, 0.4]
"""


def campaign_file(tmp: Path, name: str, samples: int, extra: str = "", seed: int = 3) -> Campaign:
    path = tmp / f"{name}.toml"
    path.write_text(f"""
[campaign]
name = "{name}"
scenario = "{DEFAULT_SCENARIO}"
samples = {samples}
seed = {seed}
{PLANTS}
{extra}
""")
    return load_campaign(path)


def comparable(row: dict) -> dict:
    """A row without what says where and how fast it ran."""
    return {k: v for k, v in row.items() if k not in ("wall_s", "worker")}
