"""Rerun streams that give back what they hold: Rerun 0.41 (pinned to 0.41.x) keeps a disconnected
:class:`rerun.RecordingStream`'s two native threads (``RecordingStream``, ``ChunkBatcher``) and buffers until
a sweep of orphaned streams, and builds every default blueprint in a stream of its own that is never freed.
"""

from __future__ import annotations

import threading
from typing import Any

import rerun as rr
import rerun_bindings

from studio.store.record_entities import default_blueprint

LIFECYCLE = threading.RLock()
"""Held around every start, copy, end and sweep of a Rerun stream in this process. Rerun 0.41's sweep of
orphaned streams, the creation of a stream and the flush a dropped stream makes can deadlock when two threads
run them at once (seen in the classroom soak: concurrent downloads of several sessions' recordings hung the
server; ``tests/test_hardening_record.py`` reproduces it), so they run one at a time."""


def release() -> None:
    """Free the native threads and buffers of every :class:`rerun.RecordingStream` no longer referenced.

    A disconnected stream keeps its two native threads (``RecordingStream``, ``ChunkBatcher``) and its
    buffers until this sweep, which ``rr.init`` also runs; without it every recorder closed (or every
    snapshot, copied by a stream of its own) left its threads and ~4 MB behind. Drop the reference first.
    """
    with LIFECYCLE:
        rerun_bindings.flush_and_cleanup_orphaned_recordings()


class Blueprints:
    """The default blueprint of every file, logged by one blueprint stream for the whole process.

    ``rec.save(path, default_blueprint=...)`` builds the blueprint in a new stream every time, and Rerun
    0.41 (pinned to 0.41.x) never frees that stream's two native threads. One stream, given a fresh memory
    sink per file, costs them once.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._streams: dict[str, rr.RecordingStream] = {}

    def storage(self, application_id: str) -> Any:
        """A memory sink holding the default blueprint, for one ``rerun_bindings.save``."""
        with self._lock, LIFECYCLE:
            stream = self._streams.get(application_id)
            if stream is None:
                native = rerun_bindings.new_blueprint(
                    application_id=application_id,
                    make_default=False,
                    make_thread_default=False,
                    default_enabled=True,
                )
                stream = self._streams[application_id] = rr.RecordingStream._from_native(native)  # noqa: SLF001
            memory = stream.memory_recording()
            stream.set_time("blueprint", sequence=0)
            default_blueprint().to_blueprint()._log_to_stream(stream)  # noqa: SLF001
            stream.flush(timeout_sec=5.0)
            return memory.storage


BLUEPRINTS = Blueprints()
"""The blueprint stream of this process."""
