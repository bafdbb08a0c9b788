"""Relearning jobs: start (202), status, Server-Sent Events (one per trial, then ``done``), cancel."""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator
from typing import Any

from fastapi import APIRouter
from fastapi.responses import StreamingResponse
from starlette.concurrency import run_in_threadpool

from studio.api.deps import SessionDep
from studio.api.schemas import JobPublic, RelearningIn
from studio.session.job import Event

router = APIRouter(prefix="/sessions/{session_id}/relearning", tags=["relearning"])
KEEPALIVE = 15.0
"""Seconds between comment lines that keep an idle event stream open through proxies."""


@router.post("", response_model=JobPublic, status_code=202)
def start_relearning(body: RelearningIn, session: SessionDep) -> dict[str, Any]:
    """Start relearning in the background (NAC, Taguchi or CMA-ES); 409 while another job runs."""
    start = None if body.start is None else body.start.model_dump()
    return session.start_relearning(
        body.method, body.budget, body.seed, start, body.stop_on_success, body.reward_threshold,
        stop=body.stop, threshold=body.threshold,
    )  # fmt: skip


@router.get("", response_model=list[JobPublic])
def list_jobs(session: SessionDep) -> list[dict[str, Any]]:
    """Every relearning job of the session."""
    return session.list_jobs()


@router.get("/{job_id}", response_model=JobPublic)
def read_job(job_id: str, session: SessionDep) -> dict[str, Any]:
    """Status, trials done, best reward and success of a job."""
    return session.job(job_id)


@router.delete("/{job_id}", response_model=JobPublic)
def cancel_job(job_id: str, session: SessionDep) -> dict[str, Any]:
    """Cancel a job: it stops before its next trial and keeps the best result so far."""
    return session.cancel_job(job_id)


def _sse(kind: str, data: dict[str, Any]) -> str:
    return f"event: {kind}\ndata: {json.dumps(data, allow_nan=False)}\n\n"


@router.get(
    "/{job_id}/events",
    response_class=StreamingResponse,
    responses={200: {"content": {"text/event-stream": {}}, "description": "trial events, then done"}},
)
async def job_events(job_id: str, session: SessionDep) -> StreamingResponse:
    """Server-Sent Events of a job: ``event: trial`` per trial (also the ones before connecting), then
    ``event: done`` with the job's final state."""
    await run_in_threadpool(session.job, job_id)  # 404 before the stream starts
    loop = asyncio.get_running_loop()
    queue: asyncio.Queue[Event] = asyncio.Queue()

    def forward(event: Event) -> None:
        mine = event.data.get("job") if event.kind == "trial" else event.data.get("id")
        if event.kind in ("trial", "job_done") and mine == job_id:
            loop.call_soon_threadsafe(queue.put_nowait, event)

    unsubscribe = session.subscribe(forward)
    state = await run_in_threadpool(session.job, job_id)  # after subscribing: nothing is missed

    async def stream() -> AsyncIterator[str]:
        try:
            sent = -1
            for trial in state["trials"]:
                sent = trial["index"]
                yield _sse("trial", trial)
            if state["status"] != "running":
                yield _sse("done", state)
                return
            while True:
                try:
                    event = await asyncio.wait_for(queue.get(), KEEPALIVE)
                except TimeoutError:
                    yield ": keepalive\n\n"
                    continue
                if event.kind == "job_done":
                    yield _sse("done", event.data)
                    return
                if event.data["index"] > sent:
                    sent = event.data["index"]
                    yield _sse("trial", {k: v for k, v in event.data.items() if k != "job"})
        finally:
            unsubscribe()

    return StreamingResponse(stream(), media_type="text/event-stream", headers={"Cache-Control": "no-cache"})
