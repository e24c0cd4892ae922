"""The dispatch server's settings: typed fields read from `HERMES_*` environment variables."""

from __future__ import annotations

from functools import lru_cache
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class Settings(BaseSettings):
    """Everything the server reads from its environment; tests pass their own instance."""

    model_config = SettingsConfigDict(env_prefix="HERMES_", extra="ignore")

    database_url: str = "sqlite:///./hermes.db"
    map_file: str | None = None
    heartbeat_timeout_s: float = Field(15.0, gt=0)  # a robot silent this long is offline
    sweep_interval_s: float = Field(1.0, gt=0)  # how often the background sweep runs
    retry_after_s: float = Field(2.0, gt=0)  # what `request_trip` tells a robot with no work
    load_dwell_s: float | None = None  # auto-confirm loading after this long (simulation)
    receipt_dwell_s: float | None = None  # auto-confirm receipt after this long (simulation)
    return_to_dock: bool = False  # after a delivery, send the robot back to its home dock
    session_ttl_s: float = 8 * 3600.0
    cookie_secure: bool | None = None  # None: `Secure` unless serving on a loopback address
    db_pool_size: int = 20
    robot_calls_waiting: int = Field(5_000, ge=1)  # queued robot calls at most, then 503
    sqlite_busy_timeout_ms: int = 30_000
    background_sweep: bool = True
    max_body_bytes: int = Field(64 * 1024, ge=1024)  # a larger body is refused while read (413)
    max_header_bytes: int = Field(16 * 1024, ge=1024)  # all headers together, else 431
    max_url_bytes: int = Field(8 * 1024, ge=256)  # path and query, else 414
    read_timeout_s: float = Field(10.0, gt=0)  # a head or body stalled this long: 408
    http_parser: Literal["httptools", "h11"] = "httptools"  # what `hermes serve` parses with
    # share the live stream with the other server processes on this PostgreSQL database
    stream_fanout: bool = False


@lru_cache
def get_settings() -> Settings:
    """The settings read once from the environment."""
    return Settings()
