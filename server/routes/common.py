"""What the routes share: the error responses they document, and the ids in their paths."""

from __future__ import annotations

from typing import Annotated

from pydantic import BeforeValidator, Field

from server.protocol import MAX_ID, ErrorBody

ERRORS = {code: {"model": ErrorBody} for code in (401, 403, 404, 409, 422, 503)}


def _digits(value: object) -> object:
    """Refuses an id written other than in decimal digits (`1.0`, `+1`, ` 1`)."""
    if isinstance(value, str) and not (value.isascii() and value.isdigit()):
        raise ValueError("must be a whole number written in digits")
    return value


RowId = Annotated[int, BeforeValidator(_digits), Field(ge=1, le=MAX_ID)]  # an {id} in a path
