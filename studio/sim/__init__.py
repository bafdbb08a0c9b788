"""The simulated robot and its table: robot models (MJCF -> MuJoCo + Pinocchio), scene objects, the MuJoCo
world.

:mod:`~studio.sim.world` owns the session's ``MjData`` (kinesthetic drag through :mod:`~studio.sim.drag`,
recording, playback through :mod:`~studio.sim.playback`); :mod:`~studio.sim.arm_collision` tests the arm's
contacts on a private copy of the model cut to the arm, and :mod:`~studio.sim.arm_physics` plays batches
on a copy with the other limbs welded. May import :mod:`studio.demos` and
:mod:`studio.learn`.
"""
