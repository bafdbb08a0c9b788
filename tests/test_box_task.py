"""The box task with an obstacle (thesis 4.6, 4.8, 5.3): registry, teacher, and relearning by each method.

Budgets (rollouts of 400 steps): NAC 150 (parameter-space exploration, an update every 30 episodes at the
latest), Taguchi 120 (two iterations of L54 + confirmation), CMA-ES 120 (about 9 generations of 14).
"""

import numpy as np
import pytest

from studio.arm.ds_model import fit_ds_model
from studio.arm.rollout import relearning_problem
from studio.exceptions import InvalidInput
from studio.learn.improve.registry import run
from studio.sim.robot import load_robot
from studio.sim.scene import Scene, SceneObject
from studio.tasks import TASKS, get_task
from studio.tasks.box import START_LINE, start_line
from studio.tasks.teacher import BOX_SIZE

ROBOT, ARM = "hoap3", "right"
TASK = get_task("box")
SETTINGS = {
    "nac": (150, {"exploration": "parameter", "max_episodes": 30}),
    "taguchi": (120, {}),
    "cmaes": (120, {}),
}


@pytest.fixture(scope="module")
def demos():
    return TASK.demonstrate(ROBOT, ARM, 6, 1)


@pytest.fixture(scope="module")
def model(demos):
    return fit_ds_model(demos)


def test_registry_lists_the_box_task() -> None:
    assert "box" in TASKS and TASK.name == "box"
    assert TASK.method == "potential-field" and sum(TASK.alphas) == pytest.approx(1.0)
    with pytest.raises(InvalidInput, match="box"):
        get_task("juggling")


def test_default_scene_puts_the_obstacle_between_the_start_and_the_box() -> None:
    scene = TASK.default_scene(ROBOT, ARM)
    box, obstacle = scene["box"], scene["obstacle"]
    robot = load_robot(ROBOT)
    assert box.position[2] == pytest.approx(robot.table_height + BOX_SIZE[2] / 2)
    (_, y_start), _ = START_LINE
    assert y_start < obstacle.position[1] - obstacle.half_size[1]
    assert obstacle.position[1] + obstacle.half_size[1] < box.position[1] - box.half_size[1]
    left = TASK.default_scene(ROBOT, "left")
    assert left["box"].position[1] == pytest.approx(-box.position[1])


def test_teacher_demonstrations_satisfy_the_success_test(demos) -> None:
    assert len(demos) == 6
    for demo in demos:
        scene = Scene((SceneObject("box", "box", demo.objects["box"][-1], BOX_SIZE),))
        assert TASK.success(demo.hand_path, scene, False)
        assert not TASK.success(demo.hand_path, scene, True)
        assert not TASK.success(demo.hand_path[:1], scene, False)  # the start is not over the box


def test_start_line_is_vertical() -> None:
    arm = load_robot(ROBOT).arm(ARM)
    hands = np.array([arm.hand_position(q) for q in start_line(ROBOT, ARM, 23)])
    (x, y), (z0, z1) = START_LINE
    np.testing.assert_allclose(hands[:, :2], np.tile([x, y], (23, 1)), atol=1e-3)
    np.testing.assert_allclose(hands[:, 2], np.linspace(z0, z1, 23), atol=1e-3)


@pytest.mark.parametrize("method", ["nac", "taguchi", "cmaes"])
def test_each_method_reaches_the_box_around_the_obstacle(model, method) -> None:
    scene = TASK.default_scene(ROBOT, ARM)
    problem = relearning_problem(ROBOT, ARM, scene, model=model)
    first = problem.rollout(problem.initial_parameters(), np.random.default_rng(0))
    assert not first.success and "obstacle" in first.info["contact"]  # the plain DS is blocked
    budget, settings = SETTINGS[method]
    result = run(method, problem, budget, seed=0, **settings)
    assert result.success and result.reason == "success", (method, result.reason, len(result.history))
    assert len(result.history) <= budget
    assert all(np.isfinite(t.reward) for t in result.history)
    best = problem.rollout(result.best_params, np.random.default_rng(0))
    assert best.success and not best.info["collided"]
    hand, box = best.trajectory, scene["box"]
    over = np.all(np.abs(hand[:, :2] - box.position[:2]) <= box.half_size[:2], axis=1)
    assert np.all(hand[over, 2] > box.position[2] + box.half_size[2])  # over the box only from above
    assert TASK.success(hand, scene, best.info["collided"])
    physics = relearning_problem(ROBOT, ARM, scene, model=model, physics=True)
    played = physics.rollout(result.best_params, np.random.default_rng(0))
    assert played.success, played.info["reason"]  # the simulated arm confirms it
