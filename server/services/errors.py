"""Domain errors: each carries the HTTP status, code and field of the contract's error body."""

from __future__ import annotations


class DomainError(Exception):
    """A request the server refuses, with a code, a message and the field concerned."""

    status = 400
    code = "bad_request"

    def __init__(self, message: str, *, field: str | None = None, code: str | None = None):
        super().__init__(message)
        self.message = message
        self.field = field
        if code is not None:
            self.code = code


class NotFound(DomainError):
    """The thing named does not exist."""

    status = 404
    code = "not_found"


class Invalid(DomainError):
    """The request is well-formed but names something unknown or impossible."""

    status = 422
    code = "invalid"


class Conflict(DomainError):
    """The request does not fit the current state (e.g. cancelling a delivered delivery)."""

    status = 409
    code = "conflict"


class Unauthenticated(DomainError):
    """No credentials, or credentials nobody issued."""

    status = 401
    code = "unauthenticated"


class Forbidden(DomainError):
    """Credentials that do not allow this call."""

    status = 403
    code = "forbidden"


class Busy(DomainError):
    """The server is briefly overloaded: the client may retry after a moment (503)."""

    status = 503
    code = "busy"


class TooManyAttempts(DomainError):
    """Too many attempts for now: the client may retry after `retry_after_s` seconds (429)."""

    status = 429
    code = "too_many_attempts"

    def __init__(self, message: str, retry_after_s: float) -> None:
        super().__init__(message)
        self.retry_after_s = retry_after_s
