"""Demonstration: validation naming the field, frames, resample, mirror, rescale, save/load."""

from pathlib import Path

import numpy as np
import pytest

from studio.demos.demonstration import Demonstration
from studio.demos.files import load_demonstration, save_demonstration
from studio.exceptions import DemonstrationError

NAMES = ("r_shoulder_pitch", "r_shoulder_roll", "r_shoulder_yaw", "r_elbow")


def make(T: int = 50, **changes) -> Demonstration:
    rng = np.random.default_rng(0)
    t = np.arange(T) * 0.01
    fields = dict(
        t=t,
        joint_names=NAMES,
        joint_angles=np.column_stack([0.5 + t, -0.3 + 0 * t, -0.2 - t, -1.0 + 0.5 * t]),
        joint_velocities=np.tile([1.0, 0.0, -1.0, 0.5], (T, 1)),
        hand_path=np.column_stack([0.2 + 0.1 * t, -0.1 - 0.05 * t, 0.4 - 0.1 * t])
        + 1e-3 * rng.normal(size=(T, 3)),
        gripper=(t >= 0.25).astype(float),
        objects={"box": np.tile([0.18, -0.15, 0.325], (T, 1))},
        robot="hoap3",
        arm="right",
        meta={"seed": 1, "index": 0},
    )
    fields.update(changes)
    return Demonstration(**fields)


def test_valid_demonstration_is_read_only():
    demo = make()
    assert demo.duration == pytest.approx(0.49)
    for array in (demo.t, demo.joint_angles, demo.hand_path, demo.gripper, demo.objects["box"]):
        assert not array.flags.writeable
    with pytest.raises(TypeError):
        demo.objects["other"] = np.zeros((50, 3))


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"joint_angles": np.full((50, 4), np.nan)}, "joint_angles"),
        ({"hand_path": np.full((50, 3), np.inf)}, "hand_path"),
        ({"t": np.r_[np.arange(25), np.arange(25)] * 0.01}, "t"),
        ({"t": np.zeros(50)}, "t"),
        ({"joint_velocities": np.zeros((49, 4))}, "joint_velocities"),
        ({"hand_path": np.zeros((50, 2))}, "hand_path"),
        ({"gripper": np.full(50, 0.5)}, "gripper"),
        ({"objects": {"box": np.zeros((50, 2))}}, "objects[box]"),
        ({"objects": {"bad name!": np.zeros((50, 3))}}, "objects"),
        ({"arm": "middle"}, "arm"),
        ({"joint_names": ("a", "a", "b", "c")}, "joint_names"),
        ({"meta": {"x": object()}}, "meta"),
    ],
)
def test_invalid_demonstration_names_the_field(changes, field):
    with pytest.raises(DemonstrationError) as error:
        make(**changes)
    assert error.value.field == field
    assert str(error.value).startswith(f"{field}:")


def test_fewer_than_ten_samples_rejected():
    with pytest.raises(DemonstrationError, match=r"^t: 9 samples, at least 10"):
        make(T=9)


def test_check_limits_names_joint_and_sample():
    demo = make()
    lower, upper = np.full(4, -2.0), np.full(4, 2.0)
    demo.check_limits(lower, upper, np.full(4, 1.5))
    upper[0] = 0.7  # pitch goes 0.5 -> 0.99
    with pytest.raises(
        DemonstrationError, match=r"joint_angles: joint r_shoulder_pitch above its upper limit"
    ):
        demo.check_limits(lower, upper)
    with pytest.raises(DemonstrationError, match=r"joint_velocities: joint r_shoulder_pitch too fast"):
        demo.check_limits(np.full(4, -2.0), np.full(4, 2.0), np.full(4, 0.9))


def test_frames_hold_hand_relative_to_objects():
    demo = make()
    frames = demo.frames()
    assert set(frames) == {"joints", "hand", "object:box"}
    np.testing.assert_allclose(frames["object:box"], demo.hand_path - demo.objects["box"])
    with pytest.raises(DemonstrationError, match="object"):
        demo.hand_object("cup")


def test_resample_interpolates_linearly_and_gripper_by_nearest():
    demo = make()
    r = demo.resample(100)
    assert r.t.shape == (100,) and r.t[0] == demo.t[0] and r.t[-1] == demo.t[-1]
    np.testing.assert_allclose(r.joint_angles[:, 0], 0.5 + r.t, atol=1e-12)  # linear data is exact
    np.testing.assert_array_equal(r.gripper, (r.t >= 0.245).astype(float))
    assert set(np.unique(r.gripper)) <= {0.0, 1.0}
    assert r.meta["transforms"] == [{"resample": 100}]
    with pytest.raises(DemonstrationError, match="^T:"):
        demo.resample(5)


def test_mirror_flips_y_and_joint_signs_and_is_an_involution():
    demo = make()
    m = demo.mirror()
    assert m.arm == "left"
    assert m.joint_names == ("l_shoulder_pitch", "l_shoulder_roll", "l_shoulder_yaw", "l_elbow")
    np.testing.assert_allclose(m.hand_path[:, 1], -demo.hand_path[:, 1])
    np.testing.assert_allclose(m.hand_path[:, [0, 2]], demo.hand_path[:, [0, 2]])
    np.testing.assert_allclose(m.joint_angles, demo.joint_angles * [1, -1, -1, 1])
    np.testing.assert_allclose(m.objects["box"][:, 1], -demo.objects["box"][:, 1])
    back = m.mirror()
    np.testing.assert_allclose(back.joint_angles, demo.joint_angles)
    assert back.arm == "right" and back.joint_names == NAMES
    custom = demo.mirror(signs=[1, 1, 1, 1])
    np.testing.assert_allclose(custom.joint_angles, demo.joint_angles)
    with pytest.raises(DemonstrationError, match="^signs:"):
        demo.mirror(signs=[1, 2, 1, 1])


def test_rescale_scales_hand_and_objects_about_origin():
    demo = make()
    origin = np.array([0.0, -0.111, 0.43])
    r = demo.rescale(0.5, origin)
    np.testing.assert_allclose(r.hand_path - origin, 0.5 * (demo.hand_path - origin))
    np.testing.assert_allclose(r.hand_object("box"), 0.5 * demo.hand_object("box"))
    np.testing.assert_allclose(r.joint_angles, demo.joint_angles)
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(DemonstrationError, match="^factor:"):
            demo.rescale(bad, origin)
    with pytest.raises(DemonstrationError, match="^origin:"):
        demo.rescale(2.0, [0.0, np.nan, 0.0])


def test_save_load_round_trip_is_exact_and_deterministic(tmp_path: Path):
    demo = make()
    path = save_demonstration(demo, tmp_path / "demo")
    assert path == tmp_path / "demo.npz" and (tmp_path / "demo.json").is_file()
    first = path.read_bytes(), (tmp_path / "demo.json").read_bytes()
    loaded = load_demonstration(path)
    for name in ("t", "joint_angles", "joint_velocities", "hand_path", "gripper"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(demo, name))
    np.testing.assert_array_equal(loaded.objects["box"], demo.objects["box"])
    assert loaded.joint_names == NAMES and dict(loaded.meta) == {"seed": 1, "index": 0}
    save_demonstration(demo, tmp_path / "demo")
    assert (path.read_bytes(), (tmp_path / "demo.json").read_bytes()) == first
    with np.load(path, allow_pickle=False) as data:  # a plain npz, no pickle
        assert set(data.files) == {"t", "joint_angles", "joint_velocities", "hand_path", "gripper", "objects"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.json", "demo.npz"]  # no temporary files left


@pytest.mark.parametrize(
    "damage", ["truncate_npz", "garbage_npz", "garbage_json", "missing_npz", "bad_array"]
)
def test_corrupted_file_raises_naming_it_and_overwrites_nothing(tmp_path: Path, damage: str):
    demo = make()
    npz = save_demonstration(demo, tmp_path / "demo")
    json_path = tmp_path / "demo.json"
    if damage == "truncate_npz":
        npz.write_bytes(npz.read_bytes()[:100])
    elif damage == "garbage_npz":
        npz.write_bytes(b"not a zip file at all")
    elif damage == "garbage_json":
        json_path.write_text("{not json")
    elif damage == "missing_npz":
        npz.unlink()
    else:  # a consistent pair whose arrays fail validation: non-binary gripper
        import hashlib
        import io
        import json
        import zipfile

        buffer = io.BytesIO()
        with np.load(npz, allow_pickle=False) as data, zipfile.ZipFile(buffer, "w") as archive:
            for key in data.files:
                value = np.full(50, 0.5) if key == "gripper" else data[key]
                with archive.open(f"{key}.npy", "w") as member:
                    np.lib.format.write_array(member, value, allow_pickle=False)
        npz.write_bytes(buffer.getvalue())
        header = json.loads(json_path.read_text())
        header["npz_sha256"] = hashlib.sha256(buffer.getvalue()).hexdigest()
        json_path.write_text(json.dumps(header))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    with pytest.raises(DemonstrationError, match=r"file .*demo"):
        load_demonstration(npz)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
