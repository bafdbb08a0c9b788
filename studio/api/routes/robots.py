"""GET /api/robots: the robots, their arms, joint names and limits."""

from functools import cache
from typing import Any

from fastapi import APIRouter, Response
from pydantic import TypeAdapter

from studio.api.schemas import RobotPublic
from studio.sim.robot import ROBOTS, load_robot

router = APIRouter(tags=["robots"])


@router.get("/robots", response_model=list[RobotPublic])
async def list_robots() -> Response:
    """Every robot with its arms' joints, limits [rad, rad/s], shoulder and table [m]."""
    return Response(_answer(), media_type="application/json")


@cache
def _answer() -> bytes:
    """The answer, validated by its model and serialized once: the robots do not change while serving."""
    adapter = TypeAdapter(list[RobotPublic])
    return adapter.dump_json(adapter.validate_python(_robots()))


@cache
def _robots() -> list[dict[str, Any]]:
    out = []
    for name in ROBOTS:
        robot = load_robot(name)
        arms = {
            side: {
                "joint_names": list(arm.joint_names),
                "lower": arm.lower.tolist(),
                "upper": arm.upper.tolist(),
                "velocity_limit": arm.velocity_limit.tolist(),
                "shoulder": arm.shoulder.tolist(),
            }
            for side, arm in robot.arms.items()
        }
        out.append(
            {
                "name": name,
                "arms": arms,
                "table_height": robot.table_height,
                "table_bounds": [list(b) for b in robot.table_bounds],
            }
        )
    return out
