import json

import mujoco
import numpy as np
import pytest

from ehgrn.cli import main
from ehgrn.errors import SimulationError
from ehgrn.scene import load_scene

from .conftest import MINIMAL_SCENE, SCENES


def test_export_writes_an_mjcf_with_every_robot_target_and_obstacle(tmp_path):
    scene_path = SCENES / "fig4_two_targets_moving_obstacle.toml"
    out = tmp_path / "fig4.xml"
    assert main(["export", str(scene_path), "-o", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    scene = load_scene(scene_path)
    yaw = mujoco.mjtObj.mjOBJ_JOINT
    assert all(mujoco.mj_name2id(model, yaw, f"robot{i}/root_yaw") >= 0 for i in range(20))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(
        model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "spawn")
    )
    mujoco.mj_forward(model, data)
    robot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "robot0/epuck")
    assert np.hypot(*data.xpos[robot, :2]) > 1.0, "the spawn keyframe places the robots"
    assert model.nu == 2 * scene.robot_count
    assert model.nmocap == len(scene.targets) + len(scene.obstacles)
    assert model.opt.timestep == pytest.approx(1 / scene.rates.physics)


def test_snapshot_size_is_settable(write_scene, tmp_path):
    scene = write_scene(MINIMAL_SCENE.replace("duration = 2.0", "duration = 0.5"))
    folder = tmp_path / "shots"
    assert (
        main(
            [
                "run",
                str(scene),
                "--snapshots",
                "0.5",
                "--snapshot-dir",
                str(folder),
                "--snapshot-size",
                "320x200",
            ]
        )
        == 0
    )
    import matplotlib.image

    assert matplotlib.image.imread(folder / "t000.50.png").shape == (200, 320, 3)


@pytest.mark.parametrize("bad", ["320", "0x200", "axb"])
def test_bad_snapshot_size_is_refused_with_exit_2(write_scene, bad, capsys):
    with pytest.raises(SystemExit) as caught:
        main(["run", str(write_scene(MINIMAL_SCENE)), "--snapshot-size", bad])
    assert caught.value.code == 2
    assert "--snapshot-size" in capsys.readouterr().err


def test_snapshot_time_past_the_end_is_refused(write_scene, tmp_path, capsys):
    folder = tmp_path / "shots"
    assert (
        main(
            [
                "run",
                str(write_scene(MINIMAL_SCENE)),
                "--snapshots",
                "99",
                "--snapshot-dir",
                str(folder),
            ]
        )
        == 2
    )
    assert "--snapshots" in capsys.readouterr().err and not folder.exists()


def test_a_physics_blow_up_exits_1_keeps_the_log_unfinished_and_writes_no_metrics(
    write_scene, tmp_path, monkeypatch, capsys
):
    def diverge(self):
        raise SimulationError(f"{self.scene.source}: physics diverged at t = 0.100 s")

    monkeypatch.setattr("ehgrn.sim.simulation.Simulation._check_physics", diverge)
    log, metrics = tmp_path / "run.mcap", tmp_path / "metrics.json"
    code = main(
        ["run", str(write_scene(MINIMAL_SCENE)), "--log", str(log), "--metrics", str(metrics)]
    )
    assert code == 1
    assert "diverged" in capsys.readouterr().err
    assert not metrics.exists()
    assert main(["metrics", str(log)]) == 0
    recomputed = json.loads(capsys.readouterr().out)
    assert recomputed["complete"] is False and recomputed["duration"] < 2.0
