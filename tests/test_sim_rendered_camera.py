"""The simulator's rendered camera (camera.mode = "rendered", `--camera rendered`): frames
drawn and put through the detector on the oracle's schedule; the options' refusals."""

from __future__ import annotations

import dataclasses

import numpy as np
from onnx_models import constant_model

from osl_lite.cli import main
from osl_lite.sim.camera_render import RenderedCamera
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.types import STOP, PlumeBox


def box_model(tmp_path):
    """Reports one box (x 20..60 of a 320-wide input, i.e. 40..120 in a 640 frame)."""
    out = np.array([[0, 20, 100, 60, 140, 0, 0.8]], dtype=np.float32)
    return constant_model(tmp_path / "box.onnx", {"output": out})


def rendered(scenario, model) -> object:
    camera = dataclasses.replace(
        scenario.sensors.camera, mode="rendered", detector_model=str(model), frame_stride=3
    )
    return dataclasses.replace(
        scenario, sensors=dataclasses.replace(scenario.sensors, camera=camera)
    )


def test_rendered_frames_go_through_the_detector_on_the_oracle_schedule(tmp_path):
    scenario = rendered(get_scenario("fusion-laminar-v1"), box_model(tmp_path))
    runs = []
    for _ in range(2):
        env = OslEnv(scenario)
        assert isinstance(env.camera, RenderedCamera)
        env.reset(seed=3)
        seen = [env.step(STOP).frame.vision for _ in range(12)]
        runs.append(seen)
        # stride 3 at 30 Hz: a frame every 0.1 s, each delivered 0.3 s later
        assert env.camera.frames_rendered == 13
    samples = [v for v in runs[0] if v is not None]
    assert len(samples) == 10
    assert all(v.box == PlumeBox(80.0, 80.0, 640) for v in samples)
    assert [v.t_s for v in samples] == [v.t_s for v in runs[1] if v is not None]


def test_sim_camera_options(tmp_path, capsys):
    model = box_model(tmp_path)
    out = tmp_path / "sim"
    short = tmp_path / "short.toml"  # 20 s of search: 20 rendered frames
    short.write_text("[scenario]\ntime_limit_s = 20.0\n")
    argv = [
        "sim",
        "--scenario",
        "fusion-laminar-v1",
        "--camera",
        "rendered",
        "--config",
        str(short),
    ]
    assert main([*argv, "--detector", str(model), "--out", str(out)]) == 0
    steps = (out / "steps.csv").read_text().splitlines()
    column = steps[0].split(",").index("behaviour")
    assert any(row.split(",")[column] == "vision" for row in steps[1:])
    capsys.readouterr()
    assert main([*argv, "--detector", str(tmp_path / "none.onnx")]) == 2
    assert "no ONNX model at" in capsys.readouterr().err
    assert main(["trials", "--trials", "1", "--detector", str(model)]) == 2
    assert "--detector needs --camera rendered" in capsys.readouterr().err
    assert main(["experiment", "--trials", "1", "--camera", "fisheye"]) == 2
    assert "invalid choice: 'fisheye'" in capsys.readouterr().err
