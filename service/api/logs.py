"""Logging of the server: one JSON object per line, request ids, and a rate limit.

- :class:`JsonFormatter`: ``{"ts", "level", "logger", "msg", "rid", ...}`` on one line; an
  exception's traceback goes into the ``exc`` string (still one line).
- :data:`REQUEST_ID`: the id of the request being served (set by
  :class:`service.api.middleware.RequestContext`), added to every record logged while serving it,
  in whichever thread.
- :class:`RateLimit`: at most ``burst`` records of one kind (logger and message template) per
  ``window`` seconds; the next one that passes says how many were suppressed. A flood of bad
  connections therefore costs a few lines, not a traceback each.
- :func:`log_config`: the ``logging.config.dictConfig`` of uvicorn and the service.
"""

from __future__ import annotations

import json
import logging
import threading
import time
import traceback
from contextvars import ContextVar

__all__ = ["REQUEST_ID", "JsonFormatter", "TextFormatter", "RateLimit", "log_config", "ACCESS"]

REQUEST_ID: ContextVar[str | None] = ContextVar("clothstrata_request_id", default=None)

#: the access logger: one record per request, fields in ``extra``
ACCESS = "clothstrata.access"

_FIELDS = ("method", "path", "status", "ms", "bytes", "client", "reason", "kind", "cost", "limit")


def _timestamp(created: float) -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(created)) + f".{int(created % 1 * 1000):03d}Z"


class JsonFormatter(logging.Formatter):
    """One JSON object per record."""

    def format(self, record: logging.LogRecord) -> str:
        out = {
            "ts": _timestamp(record.created),
            "level": record.levelname.lower(),
            "logger": record.name,
            "msg": record.getMessage(),
        }
        rid = getattr(record, "rid", None) or REQUEST_ID.get()
        if rid:
            out["rid"] = rid
        for key in _FIELDS:
            value = record.__dict__.get(key)
            if value is not None:
                out[key] = value
        if record.exc_info and record.exc_info[0] is not None:
            out["exc"] = "".join(traceback.format_exception(*record.exc_info)).rstrip()
        return json.dumps(out, separators=(",", ":"), default=str)


class TextFormatter(logging.Formatter):
    """``ts level logger [rid] message key=value...`` on one line (tracebacks indented below)."""

    def format(self, record: logging.LogRecord) -> str:
        rid = getattr(record, "rid", None) or REQUEST_ID.get()
        extra = " ".join(f"{k}={record.__dict__[k]}" for k in _FIELDS if record.__dict__.get(k) is not None)
        line = f"{_timestamp(record.created)} {record.levelname.lower()} {record.name}"
        line += f" [{rid}]" if rid else ""
        line += f" {record.getMessage()}" + (f" {extra}" if extra else "")
        if record.exc_info and record.exc_info[0] is not None:
            line += "\n" + "".join(traceback.format_exception(*record.exc_info)).rstrip()
        return line


class RateLimit(logging.Filter):
    """At most ``burst`` records per (logger, message template) in each ``window`` seconds."""

    def __init__(self, burst: int = 10, window: float = 10.0, exempt: tuple[str, ...] = (ACCESS,)):
        super().__init__()
        self.burst = burst
        self.window = window
        self.exempt = exempt
        self._lock = threading.Lock()
        self._seen: dict[tuple[str, str], list] = {}  # key -> [window start, count, suppressed]

    def filter(self, record: logging.LogRecord) -> bool:
        if record.name in self.exempt:
            return True
        key = (record.name, str(record.msg))
        now = time.monotonic()
        with self._lock:
            slot = self._seen.get(key)
            if slot is None or now - slot[0] >= self.window:
                suppressed = slot[2] if slot else 0
                if len(self._seen) > 1000:
                    self._seen.clear()
                self._seen[key] = [now, 1, 0]
            elif slot[1] < self.burst:
                slot[1] += 1
                suppressed = 0
            else:
                slot[2] += 1
                return False
        if suppressed:
            record.msg = f"{record.msg} ({suppressed} similar messages suppressed)"
        return True


def log_config(level: str = "info", fmt: str = "json") -> dict:
    """dictConfig for uvicorn's loggers, asyncio's and the service's, on stderr."""
    level = level.upper()
    formatter = "json" if fmt == "json" else "text"
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "formatters": {
            "json": {"()": "service.api.logs.JsonFormatter"},
            "text": {"()": "service.api.logs.TextFormatter"},
        },
        "filters": {"ratelimit": {"()": "service.api.logs.RateLimit"}},
        "handlers": {
            "stderr": {
                "class": "logging.StreamHandler",
                "stream": "ext://sys.stderr",
                "formatter": formatter,
                "filters": ["ratelimit"],
            }
        },
        "loggers": {
            "uvicorn": {"handlers": ["stderr"], "level": level, "propagate": False},
            "uvicorn.error": {"level": level},
            "uvicorn.access": {"handlers": [], "level": "WARNING", "propagate": False},
            "asyncio": {"handlers": ["stderr"], "level": "WARNING", "propagate": False},
            "clothstrata": {"handlers": ["stderr"], "level": level, "propagate": False},
        },
    }
