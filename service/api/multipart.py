"""Multipart bodies parsed in memory.

Starlette spools every uploaded file part beyond 1 MiB to a temporary file, so a full
``TMPDIR`` turns an ordinary upload into ENOSPC and a 500. The body is already in memory
(:class:`~service.api.offload.BodyGate` read it whole, within ``max_body_bytes``), so its parts
stay there: :func:`read_form` spools to disk only beyond the body limit, which BodyGate has
refused already. A malformed multipart body is a 400 with what Starlette says of it.
"""

from __future__ import annotations

from contextlib import aclosing

from fastapi import Request
from starlette.datastructures import FormData
from starlette.exceptions import HTTPException
from starlette.formparsers import MultiPartException, MultiPartParser

__all__ = ["read_form", "MAX_FILES", "MAX_FIELDS"]

#: the most file parts, and other fields, a mesh upload may have
MAX_FILES = 4
MAX_FIELDS = 32


async def read_form(request: Request, max_bytes: int) -> FormData:
    """The multipart form of ``request``, its parts kept in memory up to ``max_bytes`` each."""

    class InMemory(MultiPartParser):
        spool_max_size = max_bytes

    try:
        async with aclosing(request.stream()) as stream:
            parser = InMemory(request.headers, stream, max_files=MAX_FILES, max_fields=MAX_FIELDS, max_part_size=64 * 1024)
            return await parser.parse()
    except MultiPartException as exc:
        raise HTTPException(status_code=400, detail=exc.message) from None
