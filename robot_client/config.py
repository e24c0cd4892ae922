"""The robot's configuration: one TOML file for simulated and real robots.

`[agent]` holds the agent program's parameters, given to it as beliefs (`speed = 0.4` becomes
`speed(0.4)`); `[perception]` and `[link]` configure the robot client itself.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

DEFAULT_CONFIG = Path(__file__).with_name("robot.toml")
PROGRAM = Path(__file__).resolve().parent.parent / "agent" / "programs" / "hermes.asl"


class ConfigError(ValueError):
    """A configuration file that cannot be used, with the key at fault."""


@dataclass(frozen=True)
class PerceptionConfig:
    """Thresholds of perception (see robot.toml for what each means)."""

    period_s: float = 0.1
    queue_size: int = 10
    robot_width_m: float = 0.34
    tunnel_width_m: float = 3.0
    open_fraction: float = 0.6
    wall_sector_deg: tuple[float, float] = (-120.0, -30.0)
    corridor_side_deg: tuple[float, float] = (45.0, 135.0)
    beacon_min_rssi_dbm: float = -75.0
    beacon_window: int = 6
    beacon_min_samples: int = 4
    beacon_max_age_s: float = 3.0
    beacon_switch_margin_db: float = 3.0
    beacon_closest_min_dbm: float = -72.0
    lane_bearings_deg: tuple[float, float, float] = (0.0, 60.0, 120.0)


@dataclass(frozen=True)
class LinkConfig:
    """How the robot talks to the dispatch server."""

    heartbeat_s: float = 1.0
    timeout_s: float = 5.0
    backoff_first_s: float = 0.5
    backoff_max_s: float = 8.0
    backoff_jitter: float = 0.25


@dataclass(frozen=True)
class RobotConfig:
    """The whole configuration: the agent's beliefs, perception, the server link."""

    beliefs: dict[str, float]
    perception: PerceptionConfig
    link: LinkConfig


def load_config(path: str | Path = DEFAULT_CONFIG) -> RobotConfig:
    """Reads a robot configuration file; a bad key or value is named in the error."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    beliefs = {}
    for name, value in data.get("agent", {}).items():
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{path}: [agent] {name} must be a number, not {value!r}")
        beliefs[name] = float(value)
    return RobotConfig(beliefs, _section(path, data, "perception", PerceptionConfig),
                       _section(path, data, "link", LinkConfig))


def _section(path: Path, data: dict, name: str, cls):
    """One dataclass section, refusing unknown keys."""
    values = dict(data.get(name, {}))
    known = {f.name for f in fields(cls)}
    for key in values:
        if key not in known:
            raise ConfigError(f"{path}: [{name}] {key} is not a known setting")
        if isinstance(values[key], list):
            values[key] = tuple(float(v) for v in values[key])
    return cls(**values)


def belief_literals(beliefs: dict[str, float]) -> list:
    """The `[agent]` settings as belief literals, `name(value)`."""
    from agent.terms import Literal

    return [Literal(name, (float(value),)) for name, value in beliefs.items()]
