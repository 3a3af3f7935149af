"""LocalServer: runs an atomd binary as a child process on a free loopback port.

    with LocalServer("build/release/bin/atomd") as server:
        env = AtomEnv(server.address, "exchange")

It starts ``atomd --listen 127.0.0.1:0 [extra args]``, reads the port from the line
"atomd listening on HOST:PORT" that atomd prints once serving, waits until the health service
answers SERVING, and on stop() sends SIGTERM (SIGKILL after a grace period). Used by the tests;
handy in notebooks.
"""

import os
import re
import select
import signal
import subprocess
import time

from atom_gym import connection as _connection
from atom_gym import errors

_LISTENING = re.compile(r"^atomd listening on (\S+):(\d+)\s*$")


class LocalServer:
    """An atomd child process. Args: path of the binary, extra command-line args, seconds to
    wait for it to serve, and an optional file object for its stderr (JSON logs; default
    discarded)."""

    def __init__(self, atomd, args=(), *, start_timeout=30.0, stderr=None, token=None):
        self.atomd = os.fspath(atomd)
        if not os.access(self.atomd, os.X_OK):
            raise FileNotFoundError(f"atomd: {self.atomd!r} is not an executable (build the atomd target)")
        self.args = [str(a) for a in args]
        self.start_timeout = float(start_timeout)
        self._stderr = stderr
        self._token = token
        self.process = None
        self.address = None
        self.port = None

    def start(self):
        """Starts atomd and waits until it serves; returns self."""
        self.process = subprocess.Popen(
            [self.atomd, "--listen", "127.0.0.1:0", *self.args], stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE, stderr=self._stderr if self._stderr is not None else subprocess.DEVNULL)
        deadline = time.monotonic() + self.start_timeout
        line = b""
        while not line.endswith(b"\n"):
            remaining = deadline - time.monotonic()
            if remaining <= 0 or self.process.poll() is not None:
                self.stop()
                raise RuntimeError(f"atomd did not report its port within {self.start_timeout} s "
                                   f"(exit status {self.process.returncode}, output {line!r})")
            ready, _, _ = select.select([self.process.stdout], [], [], remaining)
            if ready:
                chunk = os.read(self.process.stdout.fileno(), 1)
                if not chunk:
                    continue
                line += chunk
        match = _LISTENING.match(line.decode("utf-8", "replace"))
        if not match:
            self.stop()
            raise RuntimeError(f"unexpected first line from atomd: {line!r}")
        self.port = int(match.group(2))
        self.address = f"127.0.0.1:{self.port}"
        self.wait_healthy(deadline - time.monotonic())
        return self

    def wait_healthy(self, timeout):
        """Polls grpc.health.v1 Check until SERVING (RuntimeError after timeout seconds)."""
        deadline = time.monotonic() + max(timeout, 0.1)
        with _connection.Connection(self.address, token=self._token, timeout=1.0) as conn:
            while True:
                try:
                    if conn.health() == "SERVING":
                        return
                except errors.AtomError:
                    pass
                if time.monotonic() > deadline:
                    self.stop()
                    raise RuntimeError(f"atomd at {self.address} did not become healthy")
                time.sleep(0.05)

    def stop(self, grace=10.0):
        """SIGTERM, wait up to grace seconds, then SIGKILL; returns the exit status."""
        if self.process is None:
            return None
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            try:
                self.process.wait(grace)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process.stdout:
            self.process.stdout.close()
        return self.process.returncode

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
