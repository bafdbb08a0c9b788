"""The ``studio`` command's conventions: exit statuses, a port in use, a closed pipe, the lists in --help."""

from __future__ import annotations

import socket
import subprocess
import sys
from pathlib import Path

from studio.cli import EXIT_CLOSED_PIPE, EXIT_INPUT, main
from studio.demos.files import load_demonstration
from studio.lab.experiments import EXPERIMENTS
from studio.tasks import TASKS

ROOT = Path(__file__).resolve().parents[1]


def studio(*args: str, **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "studio", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
        **kwargs,
    )


def test_experiment_help_lists_every_experiment() -> None:
    answer = studio("experiment", "--help")
    assert answer.returncode == 0
    listed = [line.split()[0] for line in answer.stdout.split("experiments:\n")[1].splitlines()]
    assert listed == [*EXPERIMENTS, "all"]


def test_teach_offers_every_task() -> None:
    answer = studio("teach", "--help")
    assert answer.returncode == 0 and len(TASKS) == 6
    assert [line.split()[0] for line in answer.stdout.split("tasks:\n")[1].splitlines()] == list(TASKS)
    wrong = studio("teach", "juggling")
    assert (
        wrong.returncode == EXIT_INPUT
        and "expected one of" in wrong.stderr
        and "Traceback" not in wrong.stderr
    )


def test_teach_writes_a_task_s_demonstrations(tmp_path: Path) -> None:
    assert main(["teach", "dots", "--demos", "2", "--seed", "3", "--out", str(tmp_path)]) == 0
    demos = [load_demonstration(tmp_path / f"dots_{i:03d}.npz") for i in range(2)]
    assert all(d.joint_angles.shape[0] > 10 for d in demos)
    assert not (
        demos[0].joint_angles.shape == demos[1].joint_angles.shape
        and (demos[0].joint_angles == demos[1].joint_angles).all()
    )


def test_a_closed_pipe_ends_quietly() -> None:
    command = f"{sys.executable} -m studio robots | head -c 10 >/dev/null; echo ${{PIPESTATUS[0]}}"
    answer = subprocess.run(["bash", "-c", command], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert answer.stdout.strip() == str(EXIT_CLOSED_PIPE) and "Traceback" not in answer.stderr, answer.stderr


def test_a_port_in_use_is_a_clear_error() -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        answer = studio("--log-level", "info", "serve", "--port", str(port), "--access-log")
    assert answer.returncode == EXIT_INPUT
    assert f"port {port} is in use" in answer.stderr and "Traceback" not in answer.stderr


def test_the_overall_progress_is_a_line_per_step_in_a_log(capsys) -> None:
    from studio.cli import _Overall

    with _Overall("LASA", "shape") as bar:  # pytest's stderr is not a terminal: plain lines
        for done, shape in enumerate(["Sshape", "Angle", "GShape"], 1):
            bar.show(done, 3, shape)
    assert capsys.readouterr().err.splitlines() == ["[1/3] Sshape", "[2/3] Angle", "[3/3] GShape"]
