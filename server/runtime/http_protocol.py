"""uvicorn's HTTP/1.1 protocols (httptools, h11) held to the request limits while a head is read:
the request line and the header block are counted before they reach the parser (a longer line is
a 414, a longer block a 431, never more than the limit buffered), and the head must arrive within
the read timeout (else a 408), each answered with the contract's error body and the connection
closed. What passes is a request like any other, for the app and its `RequestLimits`."""

from __future__ import annotations

import functools
import http
from typing import Any

import h11
from uvicorn.protocols.http.h11_impl import H11Protocol
from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

from server.errors import error_response
from server.runtime.limits import Limits, Refused, headers_too_large, too_slow, url_too_long

LINE_SLACK = 32  # the request line beside its URL: method, two spaces, `HTTP/1.1`, CRLF
LINGER_S = 1.0  # after a refusal, what the client still sends is read and dropped this long


class HeadMeter:
    """Counts one request head's bytes as they arrive: the request line, then the header block."""

    def __init__(self, limits: Limits) -> None:
        self.limits = limits
        self.reset()

    def reset(self) -> None:
        self.size, self.line_size = 0, None  # line_size: the request line's, once its LF came

    def room(self) -> int:
        """How many more bytes the head may take."""
        if self.line_size is None:
            return self.limits.url_bytes + LINE_SLACK - self.size
        return self.limits.header_bytes - (self.size - self.line_size)

    def refusal(self) -> Refused:
        """Why the head is refused once it has no room left."""
        return (
            url_too_long(self.limits) if self.line_size is None else headers_too_large(self.limits)
        )

    def count(self, part: bytes) -> None:
        if self.line_size is None and (end := part.find(b"\n")) >= 0:
            self.line_size = self.size + end + 1
        self.size += len(part)


class HeadBounds:
    """What either uvicorn protocol (h11, httptools) gains: the head bounded in size and time.
    Mixed in before the protocol class; `_reading_head` says whether a request's head is due."""

    def _bound(self, limits: Limits) -> None:
        self.limits, self.head = limits, HeadMeter(limits)
        self.head_started: float | None = None  # when the head due began (loop time)
        self.head_timer: Any = None  # one per connection, re-armed as heads come
        self.refused = False

    def _reading_head(self) -> bool:
        raise NotImplementedError

    def connection_made(self, transport: Any) -> None:
        super().connection_made(transport)
        self._start_head_clock()  # a connection that never sends a request is not kept

    def data_received(self, data: bytes) -> None:
        if self.refused:
            return  # lingering after a refusal: dropped, never buffered
        while data and self._reading_head():
            room = self.head.room()
            if room <= 0:
                return self._refuse(self.head.refusal())
            self._start_head_clock()
            part, data = (data, b"") if len(data) <= room else (data[:room], data[room:])
            self.head.count(part)
            super().data_received(part)
            if self.refused or self.transport.is_closing():
                return
            if not self._reading_head():
                self._head_done()
        if data:
            super().data_received(data)

    def _head_done(self) -> None:
        """The head is complete: the app's turn, and the next head counts afresh."""
        self.head.reset()
        self._stop_head_clock()

    def send_400_response(self, msg: str) -> None:
        """What the parser refuses is a 400 in the contract's body, like the other refusals."""
        self._refuse(Refused(400, "bad_request", "the request is not valid HTTP/1.1"))

    def connection_lost(self, exc: Exception | None) -> None:
        self._cancel_head_clock()
        super().connection_lost(exc)

    def _start_head_clock(self) -> None:
        if self.head_started is None:
            self.head_started = self.loop.time()
            if self.head_timer is None:
                due = self.head_started + self.limits.read_timeout_s
                self.head_timer = self.loop.call_at(due, self._head_late)

    def _stop_head_clock(self) -> None:
        """The head came: its clock stops (the timer, if set, finds nothing due and lapses)."""
        self.head_started = None

    def _cancel_head_clock(self) -> None:
        self.head_started = None
        if self.head_timer is not None:
            self.head_timer.cancel()
            self.head_timer = None

    def _head_late(self) -> None:
        """The read timeout passed with a head incomplete: a 408, or silence if none began."""
        self.head_timer = None
        if self.head_started is None or self.transport.is_closing() or not self._reading_head():
            return
        due = self.head_started + self.limits.read_timeout_s
        if self.loop.time() < due:  # a later head than the one this timer was set for
            self.head_timer = self.loop.call_at(due, self._head_late)
        elif self.head.size == 0:
            self.transport.close()
        else:
            self._refuse(too_slow("request line and headers"))

    def _refuse(self, refused: Refused) -> None:
        """Answers the error body, stops reading requests, and closes once the client has had
        the time to read the answer (closing at once could reset the connection under it)."""
        self.refused = True
        self._cancel_head_clock()
        if self.cycle is not None and not self.cycle.response_complete:
            # a pipelined head out of bounds while a response is written: no answer may go
            # between that response's bytes, so the connection is only closed
            self.transport.close()
            return
        self.logger.info(
            "%s refused before the app: %d %s", self.client, refused.status, refused.code
        )
        self.transport.write(self._answer(refused))
        if self.transport.can_write_eof():
            self.transport.write_eof()
        self.loop.call_later(LINGER_S, self.transport.close)

    def _answer(self, refused: Refused) -> bytes:
        body = error_response(refused.status, refused.code, refused.message).body
        phrase = http.HTTPStatus(refused.status).phrase
        lines = [f"HTTP/1.1 {refused.status} {phrase}".encode()]
        for name, value in [*self.server_state.default_headers, *_headers(body)]:
            lines.append(name + b": " + value)
        return b"\r\n".join([*lines, b"", body])


class BoundedH11Protocol(HeadBounds, H11Protocol):
    """uvicorn's h11 protocol, bounded: a head is due while h11 awaits a request."""

    def __init__(self, *args: Any, limits: Limits, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._bound(limits)

    def _reading_head(self) -> bool:
        return self.conn.their_state is h11.IDLE


class BoundedHttpToolsProtocol(HeadBounds, HttpToolsProtocol):
    """uvicorn's httptools protocol, bounded: a head is due from a message's end (or the
    connection's start) to its next headers' end."""

    def __init__(self, *args: Any, limits: Limits, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._bound(limits)
        self.head_open = True

    def _reading_head(self) -> bool:
        return self.head_open

    def on_headers_complete(self) -> None:
        self.head_open = False
        self._head_done()
        super().on_headers_complete()

    def on_message_complete(self) -> None:
        self.head_open = True
        super().on_message_complete()


def _headers(body: bytes) -> list[tuple[bytes, bytes]]:
    return [
        (b"content-type", b"application/json"),
        (b"content-length", str(len(body)).encode()),
        (b"connection", b"close"),
    ]


def uvicorn_options(limits: Limits, parser: str = "httptools") -> dict[str, Any]:
    """What `uvicorn.run` is given so every request is read within `limits`, parsed by
    httptools (the faster) or h11."""
    head_bytes = limits.url_bytes + LINE_SLACK + limits.header_bytes
    protocol = BoundedHttpToolsProtocol if parser == "httptools" else BoundedH11Protocol
    return {
        "http": functools.partial(protocol, limits=limits),
        "h11_max_incomplete_event_size": head_bytes,  # the parser's own bound, never reached
        "timeout_keep_alive": 5,  # an idle keep-alive connection is closed after 5 s
    }
