"""Rollouts on the simulated arm: DS reproductions, the MuJoCo collision test, physics playback, bad input."""

import dataclasses
import json

import numpy as np
import pytest

from studio.arm.ds_model import DSModel, fit_ds_model
from studio.arm.posture import goal_posture
from studio.arm.reaching import N_STEPS, RUN_ON
from studio.arm.rollout import relearning_problem, reproduce_ds
from studio.exceptions import InvalidInput
from studio.learn.improve.base import BatchProblem, ExploringProblem, RelearningProblem
from studio.learn.improve.registry import run
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject
from studio.tasks.box import default_scene, demonstrate, start_line
from studio.tasks.teacher import BOX_SIZE

ROBOT, ARM = "hoap3", "right"


@pytest.fixture(scope="module")
def demos():
    return demonstrate(ROBOT, ARM, count=6, seed=1)


@pytest.fixture(scope="module")
def model(demos):
    return fit_ds_model(demos)


@pytest.fixture(scope="module")
def scene():
    return default_scene(ROBOT, ARM)


def _start(z: float, model: DSModel) -> np.ndarray:
    """Posture whose hand is at height z on the thesis's vertical line (x 0.155, y -0.26)."""
    return goal_posture(load_robot(ROBOT).arm(ARM), np.array([0.155, -0.26, z]), model.start_posture)[0]


def test_ds_without_obstacle_reaches_the_box_from_the_demonstrations_starts(demos, model) -> None:
    for demo in demos:
        box = SceneObject("box", "box", demo.objects["box"][0], BOX_SIZE)
        result = reproduce_ds(ROBOT, ARM, Scene((box,)), start=demo.joint_angles[0], method="ds", model=model)
        assert result.success, result.reason
        assert not result.collided
        assert result.distance < 0.02
        assert result.joint_angles.shape == (401, 4) and result.hand_path.shape == (401, 3)


def test_potential_field_avoids_the_obstacle_the_plain_ds_hits(model, scene) -> None:
    starts = start_line(ROBOT, ARM, count=10)
    field = [reproduce_ds(ROBOT, ARM, scene, start=q, method="potential-field", model=model) for q in starts]
    plain = [reproduce_ds(ROBOT, ARM, scene, start=q, method="ds", model=model) for q in starts]
    no_repulsor = [
        reproduce_ds(ROBOT, ARM, scene, start=q, method="potential-field", model=model, repulsors=[])
        for q in starts
    ]
    assert sum(r.success for r in field) >= 6  # fig. 5.4: the field alone avoids the obstacle for most starts
    assert sum(r.success for r in plain) <= 3
    assert sum(r.success for r in no_repulsor) <= 3
    default = reproduce_ds(ROBOT, ARM, scene, start=None, method="ds", model=model)
    assert default.collided and "obstacle" in default.contact and not default.success
    assert all(np.isfinite(r.reward) for r in field + plain + no_repulsor)


def test_learned_ds_reproduction_is_finite(model) -> None:
    result = reproduce_ds(
        ROBOT, ARM, default_scene(ROBOT, ARM, obstacle=False), method="learned-ds", model=model
    )
    assert np.all(np.isfinite(result.hand_path)) and np.isfinite(result.reward)
    assert result.distance < 0.1


@pytest.mark.parametrize(
    ("obstacle", "space", "heights"),
    [(True, "joint", (0.40, 0.45, 0.52)), (False, "joint", (0.42, 0.48)), (True, "cartesian", (0.42, 0.52))],
)
def test_kinematic_and_physics_verdicts_agree(model, obstacle, space, heights) -> None:
    scene = default_scene(ROBOT, ARM, obstacle=obstacle)
    verdicts = []
    for z in heights:
        q0 = _start(z, model)
        kinematic, physics = (
            relearning_problem(ROBOT, ARM, scene, start=q0, model=model, space=space, physics=p)
            for p in (False, True)
        )
        a = kinematic.rollout(kinematic.initial_parameters(), np.random.default_rng(0))
        b = physics.rollout(physics.initial_parameters(), np.random.default_rng(0))
        assert (a.success, a.info["collided"]) == (b.success, b.info["collided"]), z
        verdicts.append(a.success)
        if a.success:
            np.testing.assert_allclose(a.trajectory[-1], b.trajectory[-1], atol=0.01)
    if obstacle and space == "joint":
        assert verdicts == [False, False, True]  # blocked low, free above the obstacle (4.6.1)


def test_problem_protocols_batches_and_determinism(model, scene) -> None:
    problem = relearning_problem(ROBOT, ARM, scene, model=model)
    assert isinstance(problem, RelearningProblem | ExploringProblem | BatchProblem)
    assert isinstance(problem, ExploringProblem) and isinstance(problem, BatchProblem)
    lower, upper = problem.bounds()
    assert lower.shape == upper.shape == (20,) and np.all(lower < upper)  # K = 5 components x 4 joints
    rng = np.random.default_rng(3)
    rows = problem.initial_parameters() + rng.uniform(-0.5, 0.5, size=(4, 20))
    batch = problem.rollout_batch(rows, np.random.default_rng(0))
    single = [problem.rollout(row, np.random.default_rng(0)) for row in rows]
    assert [b.reward for b in batch] == pytest.approx([s.reward for s in single], rel=1e-9)
    assert [b.success for b in batch] == [s.success for s in single]
    assert batch[0].trajectory.shape == (401, 3)
    first = run("nac", problem, 20, 5, exploration="parameter", max_episodes=10)
    again = run("nac", problem, 20, 5, exploration="parameter", max_episodes=10)
    other = run("nac", problem, 20, 6, exploration="parameter", max_episodes=10)
    assert [t.reward for t in first.history] == [t.reward for t in again.history]
    assert [t.reward for t in first.history] != [t.reward for t in other.history]


def test_model_round_trips_through_json(model, scene) -> None:
    restored = DSModel.from_dict(json.loads(json.dumps(model.to_dict())))
    a = reproduce_ds(ROBOT, ARM, scene, method="potential-field", model=model)
    b = reproduce_ds(ROBOT, ARM, scene, method="potential-field", model=restored.to_dict())
    np.testing.assert_allclose(a.hand_path, b.hand_path)
    with pytest.raises(InvalidInput, match="schema_version"):
        DSModel.from_dict({"schema_version": 99})


def test_a_moving_goal_or_obstacle_changes_the_motion_at_once(model) -> None:
    scene = default_scene(ROBOT, ARM, obstacle=False)
    still = reproduce_ds(ROBOT, ARM, scene, method="potential-field", model=model)

    def move_goal(k, state, context, collision) -> None:
        if k == 100:
            context.goal = context.goal + np.array([0.0, 0.03, 0.0])

    moved = reproduce_ds(ROBOT, ARM, scene, method="potential-field", model=model, before_step=move_goal)
    np.testing.assert_allclose(moved.hand_path[:101], still.hand_path[:101])
    assert np.linalg.norm(moved.hand_path[102] - still.hand_path[102]) > 1e-5  # the arm reacts next step
    assert moved.hand_path[-1][1] - still.hand_path[-1][1] == pytest.approx(0.03, abs=0.005)

    blocked = default_scene(ROBOT, ARM)
    free = reproduce_ds(ROBOT, ARM, blocked, method="ds", model=model)

    def remove_obstacle(k, state, context, collision) -> None:
        if k == 0:
            collision.move("obstacle", np.array([0.4, -0.4, 0.36]))

    cleared = reproduce_ds(ROBOT, ARM, blocked, method="ds", model=model, before_step=remove_obstacle)
    assert free.collided and not cleared.collided and cleared.success


def test_bad_input_gives_clear_errors_or_a_reason(model, scene) -> None:
    problem = relearning_problem(ROBOT, ARM, scene, model=model)
    for budget in (0, -3):
        with pytest.raises(InvalidInput, match="budget"):
            run("taguchi", problem, budget, 0)

    class Swapped:
        def initial_parameters(self):
            return problem.initial_parameters()

        def bounds(self):
            lower, upper = problem.bounds()
            return upper, lower

        def rollout(self, params, rng):
            return problem.rollout(params, rng)

    with pytest.raises(InvalidInput, match="min < max"):
        run("cmaes", Swapped(), 10, 0)
    far = Scene((SceneObject("box", "box", [0.40, -0.28, 0.0], BOX_SIZE),))
    with pytest.raises(InvalidInput, match="out of reach"):
        relearning_problem(ROBOT, ARM, far, model=model)
    result = reproduce_ds(ROBOT, ARM, far, method="ds", model=model)
    assert not result.success and "out of reach" in result.reason and np.isfinite(result.reward)
    box = scene["box"]
    enclosing = scene.with_object(SceneObject("obstacle", "obstacle", box.position, (0.14, 0.14, 0.08)))
    with pytest.raises(InvalidInput, match="enclose the goal"):
        relearning_problem(ROBOT, ARM, enclosing, model=model)
    q0 = model.start_posture
    hand = load_robot(ROBOT).arm(ARM).hand_position(q0)
    around_start = scene.with_object(
        SceneObject("obstacle", "obstacle", [*hand[:2], 0.0], (0.06, 0.06, 0.29))
    )
    with pytest.raises(InvalidInput, match="start"):
        relearning_problem(ROBOT, ARM, around_start, start=q0, model=model)
    with pytest.raises(InvalidInput, match="start"):
        reproduce_ds(ROBOT, ARM, scene, start=np.full(4, np.nan), model=model)
    with pytest.raises(InvalidInput, match="method"):
        reproduce_ds(ROBOT, ARM, scene, method="teleport", model=model)
    with pytest.raises(InvalidInput, match="space"):
        relearning_problem(ROBOT, ARM, scene, model=model, space="polar")


def test_slow_demonstrations_give_rollouts_that_outlast_their_profile(demos) -> None:
    """Demonstrations twice as slow (6 s) make a speed profile longer than the default 400 steps: the DS
    reproductions and the relearning problem run past it (4.4.1) instead of refusing."""
    slow = [dataclasses.replace(d, t=2.0 * d.t, joint_velocities=d.joint_velocities / 2.0) for d in demos]
    model = fit_ds_model(slow)
    assert model.n_steps > N_STEPS - RUN_ON
    free = default_scene(ROBOT, ARM, obstacle=False)
    for method in ("ds", "potential-field"):
        result = reproduce_ds(ROBOT, ARM, free, start=demos[0].joint_angles[0], method=method, model=model)
        assert len(result.t) == model.n_steps + RUN_ON + 1
        assert result.success, (method, result.reason)
    problem = relearning_problem(ROBOT, ARM, free, start=demos[0].joint_angles[0], model=model)
    assert problem.n_steps == model.n_steps + RUN_ON
    with pytest.raises(InvalidInput, match="n_steps"):
        relearning_problem(ROBOT, ARM, free, model=model, n_steps=N_STEPS)
