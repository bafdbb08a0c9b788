"""A session's relearning jobs reuse the previous job's problem while nothing it was built from changed
(#15: building one costs ~0.15 s a job); a new scene, start, seed or training builds a new one."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from test_session import synthetic_demo, toy_rollout, wait_for

from studio.session.manager import SessionManager
from studio.store.folder import Store


def test_jobs_reuse_the_problem_until_what_it_is_built_from_changes(tmp_path: Path) -> None:
    rollout = toy_rollout()
    built: list[dict[str, Any]] = []
    make = rollout.relearning_problem

    def counting(**kwargs: Any) -> Any:
        built.append(kwargs)
        return make(**kwargs)

    rollout.relearning_problem = counting
    manager = SessionManager(Store(tmp_path), recording=False, rollout=rollout)
    try:
        s = manager.create()
        for offset in (0.1, 0.2):
            s.upload_demonstration(synthetic_demo(offset))
        s.train(components=1)

        def job(**options: Any) -> dict[str, Any]:
            started = s.start_relearning("taguchi", budget=20, **options)
            wait_for(lambda: s.job(started["id"])["status"] != "running")
            return s.job(started["id"])

        first, again = job(seed=3), job(seed=3)
        assert len(built) == 1
        assert [t["reward"] for t in again["trials"]] == [t["reward"] for t in first["trials"]]
        job(seed=4)
        assert len(built) == 2
        box = s.scene_view()["objects"][0]
        s.set_scene([{**box, "position": [box["position"][0] + 0.01, *box["position"][1:]]}])
        job(seed=4)
        assert len(built) == 3 and built[-1]["scene"] == s.scene
        s.train(components=1)
        job(seed=4)
        assert len(built) == 4
    finally:
        manager.close()
