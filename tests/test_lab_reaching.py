"""The reaching experiment (figs. 3.7-3.8) on the dots teacher's reaches from the body's middle."""

import numpy as np
import pytest

from studio.lab.ch3_jobs import reaching_job
from studio.tasks import dots


@pytest.mark.parametrize("robot", ["hoap2", "hoap3"])
def test_the_teachers_reaches_give_the_ipsilateral_substitution(robot: str) -> None:
    with_dot = reaching_job(robot, True, 8, 3, setting="thesis")
    without = reaching_job(robot, False, 8, 3, setting="thesis")
    np.testing.assert_allclose(with_dot["target"], dots.default_scene(robot, "right")["dot"].position)
    assert with_dot["chosen"] == "left"  # the dot beyond the right arm's reach: the other arm, ipsilaterally
    assert without["chosen"] == "right"  # without it the demonstrated gesture is copied ...
    assert without["arms"]["right"]["gamma_star"] < 0.5  # ... by following the joint angles
