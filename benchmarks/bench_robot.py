"""Time the arm kinematics of studio.sim.robot: one forward() call (hand position + Jacobian) per arm, and one
damped-least-squares IK step (forward() + the damped pseudo-inverse, rate limit and joint-limit clip).

Run: ``.venv/bin/python benchmarks/bench_robot.py``
"""

import timeit

import numpy as np

from studio.sim.robot import ROBOTS, load_robot

REPEATS = 20_000
DAMPING = 0.01  # lambda of the damped pseudo-inverse [m]
DT = 0.01  # IK step [s]


def dls_step(arm, q: np.ndarray, target: np.ndarray) -> np.ndarray:
    """One damped-least-squares step toward ``target``, rate-limited and clipped to the joint limits."""
    position, jacobian = arm.forward(q)
    error = target - position
    dq = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + DAMPING**2 * np.eye(3), error)
    dq = np.clip(dq, -arm.velocity_limit * DT, arm.velocity_limit * DT)
    return np.clip(q + dq, arm.lower, arm.upper)


def per_call_us(function, repeats: int = REPEATS) -> float:
    return min(timeit.repeat(function, number=repeats, repeat=3)) / repeats * 1e6


def main() -> None:
    print(f"{'robot':8s} {'arm':6s} {'forward() [us]':>15s} {'DLS IK step [us]':>17s}")
    for name in ROBOTS:
        robot = load_robot(name)
        for side, arm in robot.arms.items():
            q = arm.rest.copy()
            target = arm.hand_position(q) + np.array([0.02, 0.0, -0.02])
            forward = per_call_us(lambda arm=arm, q=q: arm.forward(q))
            step = per_call_us(lambda arm=arm, q=q, target=target: dls_step(arm, q, target))
            print(f"{name:8s} {side:6s} {forward:15.2f} {step:17.2f}")


if __name__ == "__main__":
    main()
