"""Sessions: one learner's world (robot, scene, demonstrations, model, reproductions, relearning jobs).

:class:`~studio.session.session.Session` holds the commands, :class:`~studio.session.manager.SessionManager`
the set of sessions on one sessions folder. The front-ends (API, studio, CLI) reach everything through here;
a session may import :mod:`studio.tasks`, :mod:`studio.arm`, :mod:`studio.demos`, :mod:`studio.sim`,
:mod:`studio.store` and :mod:`studio.learn`, and nothing imports it but the front-ends.
"""
