"""Server-Sent Events read line by line (the WHATWG event-stream format, as the server sends it)."""

from __future__ import annotations

from collections.abc import AsyncIterable, AsyncIterator


class SseDecoder:
    """Turns event-stream lines into (event name, data) pairs; a blank line ends an event."""

    def __init__(self) -> None:
        self._event = ""
        self._data: list[str] = []

    def feed(self, line: str) -> tuple[str, str] | None:
        """Takes one line (without its newline); returns the event it completes, if any."""
        if not line:
            return self._dispatch()
        if line.startswith(":"):  # a comment: the server's keep-alive ping
            return None
        name, _, value = line.partition(":")
        value = value[1:] if value.startswith(" ") else value
        if name == "event":
            self._event = value
        elif name == "data":
            self._data.append(value)
        return None

    def _dispatch(self) -> tuple[str, str] | None:
        event, data = self._event or "message", "\n".join(self._data)
        had_data = bool(self._data)
        self._event, self._data = "", []
        return (event, data) if had_data else None


async def decode_stream(lines: AsyncIterable[str]) -> AsyncIterator[tuple[str, str]]:
    """The (event, data) pairs of a stream of lines as they arrive."""
    decoder = SseDecoder()
    async for line in lines:
        if (event := decoder.feed(line)) is not None:
            yield event
