"""`hermes demo` as a newcomer runs it: the printed sign-in works on the pages, deliveries are
submitted and their progress printed, the simulated fleet reports to the server and takes them,
the 3D view answers where the pages link to it, Ctrl-C stops it cleanly, and a second run starts
afresh."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx

REPO = Path(__file__).resolve().parents[2]
SIGN_IN = re.compile(r"pages:\s+(http://\S+)/\s+sign in as '(\w+)', password '([^']+)'")
CSRF = re.compile(r'name="csrf_token" value="([0-9a-f]+)"')


class Demo:
    """A `hermes demo` process and the lines it has printed so far."""

    def __init__(self, db: Path, port: int) -> None:
        command = [sys.executable, "-m", "hermes_cli", "demo", "--db", str(db), "--port", str(port),
                   "--every", "0.5", "--dwell", "1", "--speed", "4",
                   "--view-url", "http://127.0.0.1:0/", "--light-view"]
        self.process = subprocess.Popen(
            command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env={**os.environ, "PYTHONUNBUFFERED": "1"},
        )
        self.lines: list[str] = []
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.append(line)

    def wait_for(self, pattern: re.Pattern | str, timeout_s: float = 60) -> re.Match:
        """The first printed line matching, waiting for it up to a deadline."""
        pattern = re.compile(pattern) if isinstance(pattern, str) else pattern
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if found := pattern.search(line):
                    return found
            assert self.process.poll() is None, "the demo stopped:\n" + "".join(self.lines)
            time.sleep(0.05)
        raise AssertionError(f"no line matched {pattern.pattern}:\n" + "".join(self.lines))

    def interrupt(self) -> int:
        """Ctrl-C; the exit status."""
        self.process.send_signal(signal.SIGINT)
        status = self.process.wait(timeout=30)
        self.reader.join(timeout=10)
        self.process.stdout.close()
        return status


def sign_in(client: httpx.Client, name: str, password: str) -> None:
    token = CSRF.search(client.get("/signin").text).group(1)
    answer = client.post("/signin", data={"csrf_token": token, "name": name,
                                          "password": password, "next": "/deliveries"})
    assert answer.status_code == 303, answer.text


def test_the_demo_serves_the_pages_submits_deliveries_and_stops_on_ctrl_c(tmp_path):
    db, port = tmp_path / "demo.db", 0
    for _run in range(2):  # the second run, on the first one's port, starts afresh again
        demo = Demo(db, port)
        try:
            base_url, name, password = demo.wait_for(SIGN_IN).groups()
            port = int(base_url.rsplit(":", 1)[1])
            view_url = demo.wait_for(r"3D view:\s+(http://\S+)").group(1)
            demo.wait_for(r"delivery #1 .+ → .+: (queued|assigned|picking up)")
            demo.wait_for(r"delivery #1 .+ → .+: picking up")  # a robot of the fleet took it
            with httpx.Client(base_url=base_url, timeout=10) as browser:
                sign_in(browser, name, password)
                listing = browser.get("/deliveries").text
                assert 'data-delivery-id="1"' in listing
                assert f'href="{view_url}"' in listing
                assert browser.get("/map").status_code == 200
                fleet = browser.get("/api/v1/robots").json()
            assert sorted(r["name"] for r in fleet) == ["demo-1", "demo-2", "demo-3"]
            assert all(r["online"] and r["last_beacon"] for r in fleet), fleet
            assert httpx.get(view_url, timeout=10).status_code == 200
        finally:
            status = demo.interrupt()
        assert status == 0, "".join(demo.lines)
        assert "demo stopped" in demo.lines[-1]
        assert not any("Traceback" in line for line in demo.lines), "".join(demo.lines)
