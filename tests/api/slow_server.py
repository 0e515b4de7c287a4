"""Real servers (uvicorn, one worker each) whose classify batches take ``seconds`` each,
checking their deadline as the ops do: for the drain tests.

One process imports everything and loads the store once, prints ``ready``, then for each
line ``serve PORT SECONDS SHUTDOWN_TIMEOUT REQUEST_TIMEOUT`` on stdin forks a server (its
main thread owns the signals, as in production) and prints ``pid PID``; when a server
exits it prints ``exit PID STATUS``; each classify batch prints ``started``. Usage: slow_server.py STORE."""

from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np

from service.api import Settings, create_app
from service.api.server import bind, run
from service.ops import Service
from service.ops.deadline import checkpoint


class Slow(Service):
    seconds = 1.0

    def classify_keys(self, configurations, *a, **k):
        os.write(1, b"started\n")  # one write: atomic on a pipe, whichever thread
        end = time.monotonic() + self.seconds
        while time.monotonic() < end:
            checkpoint()
            time.sleep(0.01)
        return super().classify_keys(configurations, *a, **k)

    def stratum_indices(self, configurations, *a, **k):
        return np.full(len(configurations), -1)


def _serve(service: Slow, port: int, seconds: float, shutdown: float, deadline: float) -> None:
    Slow.seconds = seconds
    settings = Settings(port=port, workers=1, shutdown_timeout=shutdown, request_timeout=deadline,
                        inline_body_bytes=0, access_log=False)
    run(settings, sock=bind("127.0.0.1", port), app=create_app(settings, service=service))


def _reap() -> None:
    while True:
        try:
            pid, status = os.waitpid(-1, 0)
        except ChildProcessError:
            time.sleep(0.05)
            continue
        print(f"exit {pid} {status}", flush=True)


def main() -> None:
    service = Slow.from_store(sys.argv[1])
    threading.Thread(target=_reap, daemon=True).start()
    print("ready", flush=True)
    for line in sys.stdin:
        words = line.split()
        if not words or words[0] != "serve":
            continue
        port, seconds, shutdown, deadline = int(words[1]), *map(float, words[2:5])
        pid = os.fork()
        if pid == 0:
            try:
                _serve(service, port, seconds, shutdown, deadline)
            finally:
                os._exit(0)
        print(f"pid {pid}", flush=True)


if __name__ == "__main__":
    main()
