from __future__ import annotations

import pytest

from .tmux_console import console_env_ok


@pytest.fixture(autouse=True)
def _needs_tmux() -> None:
    why = console_env_ok()
    if why:
        pytest.skip(why)
