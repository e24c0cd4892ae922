"""What the routes share: the error responses they document."""

from __future__ import annotations

from typing import Any

from server.protocol import ErrorBody

ERRORS = {code: {"model": ErrorBody} for code in (401, 403, 404, 409, 422, 503)}


def sweep_on_read(*_args: Any) -> None:
    """Does nothing: reads no longer write (the offline and dwell checks run in the background
    sweep only, `server.app.run_sweep`). Kept until the web pages' reads stop calling it."""
