"""The thesis's dynamical systems run on the simulated arm: DS models, arm paths, rollouts, relearning
problems.

:mod:`~studio.arm.ds_model` builds the chapter 4-5 systems from a trained task model,
:mod:`~studio.arm.setup` resolves a reaching problem (world, goal, start; IK postures by
:mod:`~studio.arm.posture`), :mod:`~studio.arm.path` rolls them out on the arm with MuJoCo's collision test,
:mod:`~studio.arm.rollout` turns them into reproductions and relearning problems, and
:mod:`~studio.arm.imitation` reproduces on another robot through the correspondence map (3.4.1). May import
:mod:`studio.sim`, :mod:`studio.demos` and :mod:`studio.learn`.
"""
