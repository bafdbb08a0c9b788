"""Answers serialized once: JSON bytes built from data already in the shape of the route's response model.

A route that declares ``response_model`` and returns a plain object pays pydantic's validation and FastAPI's
encoding on every request; one that returns a :class:`fastapi.Response` skips both (the model still
documents the answer in the OpenAPI document). Use it only where the data is built to the model's fields
(tests compare the two). A read that needs the session's lock takes it only when it is free: otherwise it
waits in the worker pool, never on the event loop.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any, TypeVar

from fastapi import Response
from starlette.concurrency import run_in_threadpool

from studio.session.session import Session

T = TypeVar("T")


def json_answer(data: Any, status_code: int = 200) -> Response:
    """``data`` as the compact UTF-8 JSON FastAPI's own ``JSONResponse`` writes (no NaN)."""
    body = json.dumps(data, ensure_ascii=False, allow_nan=False, separators=(",", ":")).encode()
    return Response(body, status_code=status_code, media_type="application/json")


async def without_waiting(session: Session, read: Callable[[], T]) -> T:
    """``read()`` on the event loop when the session's lock is free (a read of memory: no hand-off to a
    worker thread), else in the worker pool, where it waits for the running command."""
    if session.lock.acquire(blocking=False):
        try:
            return read()
        finally:
            session.lock.release()
    return await run_in_threadpool(read)
