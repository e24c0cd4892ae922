"""The simulator's configuration: the clock, the robot body, the sensors, the backend."""

from __future__ import annotations

from dataclasses import dataclass, field

from sim import sensors
from sim.body import Create3Config
from sim.raycast import DEFAULT_BACKEND


@dataclass(frozen=True)
class SimConfig:
    """The clock, the robot body, the sensors and the ray-casting backend."""

    tick_us: int = 20_000  # [us] one simulation step (50 Hz)
    body: Create3Config = field(default_factory=Create3Config)
    sensors: sensors.SensorConfig = field(default_factory=sensors.SensorConfig)
    backend: str = DEFAULT_BACKEND  # "numba", or "numpy" (the default without numba)

    @property
    def dt_s(self) -> float:
        """One tick in seconds."""
        return self.tick_us / 1_000_000
