"""What the routes share: the error responses they document."""

from __future__ import annotations

from server.protocol import ErrorBody

ERRORS = {code: {"model": ErrorBody} for code in (401, 403, 404, 409, 422, 503)}

