"""Shared fixtures of the HIL plant tests: the paper's arm, sensor, circle and start state."""
from __future__ import annotations

import numpy as np
import pytest

from hil.plant.arm_dynamics import ArmParams
from hil.plant.contact_plant import (
    ContactPlant,
    FrictionParams,
    PlantState,
    SensorParams,
    initial_state_on_surface,
)
from hil.plant.surface import CircleSurface


@pytest.fixture
def arm() -> ArmParams:
    return ArmParams()


@pytest.fixture
def sensor() -> SensorParams:
    return SensorParams()


@pytest.fixture
def circle() -> CircleSurface:
    return CircleSurface(centre=(0.5, 0.0), radius=0.3, side="outside")


@pytest.fixture
def start_state(arm: ArmParams, sensor: SensorParams, circle: CircleSurface) -> PlantState:
    return initial_state_on_surface(arm, sensor, circle, (0.5, 0.3), 10.0, "up")


@pytest.fixture
def plant(arm: ArmParams, sensor: SensorParams, circle: CircleSurface, start_state: PlantState) -> ContactPlant:
    return ContactPlant(arm, sensor, circle, state=start_state, friction=FrictionParams(), dt=1e-4)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20240611)
