"""Relearning jobs: start (202), status, Server-Sent Events (one per trial, then ``done``), cancel."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from typing import Annotated, Any

from fastapi import APIRouter, Depends, Header, Request
from fastapi.sse import EventSourceResponse, ServerSentEvent
from starlette.concurrency import run_in_threadpool

from studio.api.answers import without_waiting
from studio.api.commands import run_command
from studio.api.deps import SessionDep
from studio.api.schemas import JobPublic, RelearningIn
from studio.session.job import Event

router = APIRouter(prefix="/sessions/{session_id}/relearning", tags=["relearning"])


@router.post("", response_model=JobPublic, status_code=202)
async def start_relearning(body: RelearningIn, session: SessionDep, request: Request) -> dict[str, Any]:
    """Start relearning in the background (NAC, Taguchi or CMA-ES); 409 while another job runs."""
    start = None if body.start is None else body.start.model_dump()
    return await run_command(
        request, session, session.start_relearning,
        body.method, body.budget, body.seed, start, body.stop_on_success, body.reward_threshold,
        stop=body.stop, threshold=body.threshold,
    )  # fmt: skip


@router.get("", response_model=list[JobPublic])
async def list_jobs(session: SessionDep) -> list[dict[str, Any]]:
    """Every relearning job of the session."""
    return await without_waiting(session, session.list_jobs)


@router.get("/{job_id}", response_model=JobPublic)
def read_job(job_id: str, session: SessionDep) -> dict[str, Any]:
    """Status, trials done, best reward and success of a job."""
    return session.job(job_id)


@router.delete("/{job_id}", response_model=JobPublic)
def cancel_job(job_id: str, session: SessionDep) -> dict[str, Any]:
    """Cancel a job: it stops before its next trial and keeps the best result so far."""
    return session.cancel_job(job_id)


RETRY_MS = 2000
"""How long a disconnected ``EventSource`` waits before it reconnects [ms] (the stream's ``retry``)."""


async def _job_state(job_id: str, session: SessionDep) -> dict[str, Any]:
    """The job's state, read before the stream starts: an unknown job is a 404, not a broken stream."""
    return await run_in_threadpool(session.job, job_id)


def _trial(trial: dict[str, Any]) -> ServerSentEvent:
    return ServerSentEvent(event="trial", data=trial, id=str(trial["index"]), retry=RETRY_MS)


def _resume_after(last_event_id: str | None) -> int:
    """The last trial a reconnecting client saw (its ``Last-Event-ID``), -1 for none."""
    return int(last_event_id) if last_event_id is not None and last_event_id.isdigit() else -1


@router.get(
    "/{job_id}/events",
    response_class=EventSourceResponse,
    responses={
        200: {
            "description": 'Server-Sent Events: "trial" (id: its index) per trial, then "done" (id: '
            '"done") with the job\'s state; "retry" on each, and ": ping" comments while idle'
        }
    },
)
async def job_events(
    job_id: str,
    session: SessionDep,
    state: Annotated[dict[str, Any], Depends(_job_state)],
    last_event_id: Annotated[str | None, Header(description="resume after this trial index")] = None,
) -> AsyncIterator[ServerSentEvent]:
    """Server-Sent Events of a job: ``event: trial`` per trial (also the ones before connecting; after
    ``Last-Event-ID`` on a reconnection), then ``event: done`` with the job's final state."""
    loop = asyncio.get_running_loop()
    queue: asyncio.Queue[Event] = asyncio.Queue()

    def forward(event: Event) -> None:
        mine = event.data.get("job") if event.kind == "trial" else event.data.get("id")
        if event.kind in ("trial", "job_done") and mine == job_id:
            loop.call_soon_threadsafe(queue.put_nowait, event)

    unsubscribe = session.subscribe(forward)
    try:
        state = await run_in_threadpool(session.job, job_id)  # after subscribing: nothing is missed
        sent = _resume_after(last_event_id)
        for trial in state["trials"]:
            if trial["index"] > sent:
                sent = trial["index"]
                yield _trial(trial)
        if state["status"] != "running":
            yield ServerSentEvent(event="done", data=state, id="done", retry=RETRY_MS)
            return
        while True:
            event = await queue.get()
            if event.kind == "job_done":
                yield ServerSentEvent(event="done", data=event.data, id="done", retry=RETRY_MS)
                return
            if event.data["index"] > sent:
                sent = event.data["index"]
                yield _trial({k: v for k, v in event.data.items() if k != "job"})
    finally:
        unsubscribe()
