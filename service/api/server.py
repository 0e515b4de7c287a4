"""Serve the API with uvicorn: ``run(settings)`` (what ``clothstrata serve`` calls).

The listening socket is bound first (:func:`bind`), so a port in use is one clear
:class:`ServeError` before anything is loaded. Then uvicorn serves on it with httptools and
uvloop, the header deadline of :mod:`service.api.protocol`, keep-alive and connection limits
from the settings, JSON logs (:mod:`service.api.logs`), and ``settings.workers`` processes: with
more than one, each worker process builds its app from the settings passed in the environment
(:func:`app_from_environment`) and they share the socket and the read-only store.

Also runnable as ``python -m service.api.server [--host H] [--port P] [--database-url URL] [--workers N]``.
"""

from __future__ import annotations

import argparse
import errno
import inspect
import logging
import os
import socket
import sys

import uvicorn

from .logs import log_config
from .settings import Settings

__all__ = ["run", "bind", "settings_for", "app_from_environment", "ServeError", "main"]

#: the settings of a multi-worker server, as JSON, for its worker processes
SETTINGS_ENV = "CLOTHSTRATA_SERVE_SETTINGS"


class ServeError(Exception):
    """The server cannot start (the port is in use, the address cannot be bound)."""


def settings_for(host: str | None = None, port: int | None = None, database_url: str | None = None, **overrides) -> Settings:
    """Settings from the arguments given; unset ones from ``CLOTHSTRATA_*`` variables, then defaults."""
    values = dict(host=host, port=port, database_url=database_url, **overrides)
    return Settings(**{k: v for k, v in values.items() if v is not None})


def bind(host: str, port: int) -> socket.socket:
    """A listening-ready TCP socket on host:port, or ServeError saying why not."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise ServeError(f"port {port} on {host} is already in use (stop the other server or choose --port)") from None
        raise ServeError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    sock.set_inheritable(True)
    return sock


def _raise_open_files_limit() -> None:
    """Many idle connections must not exhaust file descriptors before timeouts close them."""
    try:
        import resource

        soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
        if soft != resource.RLIM_INFINITY and (hard == resource.RLIM_INFINITY or soft < hard):
            resource.setrlimit(resource.RLIMIT_NOFILE, (hard if hard != resource.RLIM_INFINITY else 65536, hard))
    except (ImportError, ValueError, OSError):
        pass


def app_from_environment():
    """The app of one worker process of a multi-worker server (uvicorn ``factory``)."""
    from .app import create_app

    raw = os.environ.get(SETTINGS_ENV)
    return create_app(Settings.model_validate_json(raw) if raw else Settings())


def _protocol():
    try:
        from .protocol import GuardedHttpToolsProtocol
    except ImportError:  # no httptools: uvicorn's h11 protocol, without the header deadline
        return "auto"
    return GuardedHttpToolsProtocol


def _supervisor():
    """uvicorn's Multiprocess, closing its copy of the listening socket when it stops the
    workers: else the kernel keeps queueing new connections that nobody will accept (they hang
    instead of being refused)."""
    from uvicorn.supervisors import Multiprocess

    class Supervisor(Multiprocess):
        def terminate_all(self) -> None:
            for sock in self.sockets or ():
                sock.close()
            super().terminate_all()

    return Supervisor


def bytecode_warning() -> str | None:
    """What to say when this start compiles every module anew: no ``.pyc`` beside the code and
    ``PYTHONDONTWRITEBYTECODE`` set, so none will be written (each start then costs seconds more)."""
    if not sys.dont_write_bytecode:
        return None
    import importlib.util

    source = os.path.join(os.path.dirname(os.path.abspath(__file__)), "app.py")
    if os.path.exists(importlib.util.cache_from_source(source)):
        return None
    return ("no compiled .pyc files and PYTHONDONTWRITEBYTECODE is set: every start compiles the code again "
            "(about 10 s a worker); run `python -m compileall -q` over the installation once, or unset it")


def _announce(host: str, port: int) -> None:
    """The address in the log (uvicorn's own line is not printed for a socket passed to it)."""
    log = logging.getLogger("uvicorn.error")
    shown = f"[{host}]" if ":" in host else host
    log.info("listening on http://%s:%d", shown, port)
    warning = bytecode_warning()
    if warning:
        log.warning(warning)


def run(settings: Settings | None = None, sock: socket.socket | None = None, app=None, **overrides) -> None:
    """Serve until interrupted (``overrides`` as for :func:`settings_for` when no settings are given).

    ``app``: an app already built (tests); one worker process only."""
    settings = settings or settings_for(**overrides)
    sock = sock or bind(settings.host, settings.port)
    _raise_open_files_limit()
    common = dict(
        host=settings.host,
        port=sock.getsockname()[1],
        http=_protocol(),
        loop="auto",
        log_config=log_config(settings.log_level, settings.log_format),
        log_level=settings.log_level,
        access_log=False,  # the app logs one structured line per request instead
        proxy_headers=False,
        server_header=False,
        timeout_keep_alive=settings.keep_alive_timeout,
        # the drain (service.api.drain) answers what shutdown_timeout cuts; uvicorn never cancels
        timeout_graceful_shutdown=settings.shutdown_timeout + 3,
        limit_concurrency=settings.max_connections,
        backlog=2048,
    )
    if settings.workers == 1 or app is not None:
        from .app import create_app  # not before: the supervisor of several workers never builds an app

        config = uvicorn.Config(app if app is not None else create_app(settings), **common)
        config.header_timeout = settings.header_timeout
        config.max_client_connections = settings.max_client_connections
        _announce(settings.host, common["port"])
        server = uvicorn.Server(config)
        server.run(sockets=[sock])
        return
    os.environ[SETTINGS_ENV] = settings.model_dump_json()
    if "timeout_worker_healthcheck" in inspect.signature(uvicorn.Config).parameters:
        common["timeout_worker_healthcheck"] = 30  # a worker loading the store on a busy machine is not dead
    config = uvicorn.Config("service.api.server:app_from_environment", factory=True, workers=settings.workers, **common)
    config.header_timeout = settings.header_timeout
    config.max_client_connections = settings.max_client_connections
    Supervisor = _supervisor()

    _announce(settings.host, common["port"])
    logging.getLogger("uvicorn.error").info("serving with %d worker processes", settings.workers)
    if "target" in inspect.signature(Supervisor).parameters:  # uvicorn < 0.30
        Supervisor(config, target=uvicorn.Server(config).run, sockets=[sock]).run()
    else:
        Supervisor(config, sockets=[sock]).run()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m service.api.server", description=__doc__.splitlines()[0])
    parser.add_argument("--host")
    parser.add_argument("--port", type=int)
    parser.add_argument("--database-url")
    parser.add_argument("--workers", type=int)
    args = parser.parse_args(argv)
    try:
        run(settings_for(args.host, args.port, args.database_url, workers=args.workers))
    except ServeError as exc:
        raise SystemExit(f"clothstrata: error: {exc}") from None


if __name__ == "__main__":
    main()
