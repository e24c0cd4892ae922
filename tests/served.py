"""A real `hermes serve` process for tests: the server picks its own port (`--port 0`) and the
test learns it from the line uvicorn prints once it listens, so no port is guessed in advance."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

LISTENING = re.compile(r"Uvicorn running on (http://\S+:\d+)")
START_TIMEOUT_S = 60.0


class Served:
    """One `hermes serve` process and everything it printed."""

    def __init__(self, args: list[str], cwd: Path, env: dict[str, str] | None = None) -> None:
        command = [sys.executable, "-m", "hermes_cli", "serve", "--port", "0", *args]
        self.proc = subprocess.Popen(
            command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env={**os.environ, **(env or {})},
        )  # fmt: skip
        self.lines: list[str] = []
        self.url: str | None = None
        self.listening = threading.Event()
        self.reader = threading.Thread(target=self.read, daemon=True)
        self.reader.start()

    def read(self) -> None:
        """Keeps the output (the pipe never fills) and notes the address once it is printed."""
        for line in self.proc.stdout:
            self.lines.append(line)
            if self.url is None and (found := LISTENING.search(line)):
                self.url = found.group(1)
                self.listening.set()
        self.listening.set()  # the process ended, listening or not

    @property
    def output(self) -> str:
        return "".join(self.lines)

    def wait_listening(self) -> str:
        """The server's base URL once it accepts connections (fails with its output if not)."""
        self.listening.wait(START_TIMEOUT_S)
        assert self.url is not None, f"hermes serve did not start:\n{self.output}"
        return self.url

    def stop(self) -> str:
        """Stops the server and returns all it printed."""
        self.proc.terminate()
        self.proc.wait(15)
        self.reader.join(15)
        self.proc.stdout.close()
        return self.output


@contextmanager
def serve(*args: str, cwd: Path, env: dict[str, str] | None = None) -> Iterator[Served]:
    """Runs `hermes serve --port 0 ARGS...` (with `env` added to the environment) until the
    block ends."""
    served = Served(list(args), cwd, env)
    try:
        served.wait_listening()
        yield served
    finally:
        served.stop()
