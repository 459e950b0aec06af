"""--foxglove: the SDK's WebSocket server, spoken to by a plain client (tests/ws_client.py):
subprotocol foxglove.sdk.v1, serverInfo and advertise as JSON, subscribe, binary frames."""

import dataclasses
import json
import struct
import threading

from emulator_harness import wait_for
from foxglove.messages import FrameTransform
from ws_client import WsClient

from osl_lite.cli import main
from osl_lite.record import topics
from osl_lite.record.recorder import RunInfo, Site
from osl_lite.record.sim import SimRecorder
from osl_lite.sim.scenarios import get_scenario
from osl_lite.trials import controller_config_for, run_trial

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01  # the server's binary opcode for a message on a subscription
SECONDS = 20.0


def _advertised(client: WsClient) -> tuple[dict, dict[str, dict]]:
    """serverInfo, then the advertised channels by topic (every topic the recorder has)."""
    opcode, payload = client.receive()
    info = json.loads(payload)
    assert opcode == 1 and info["op"] == "serverInfo"
    channels: dict[str, dict] = {}
    wanted = {t.name for t in topics.TOPICS}
    while not wanted <= set(channels):
        opcode, payload = client.receive()
        if opcode == 1 and json.loads(payload)["op"] == "advertise":
            channels.update({c["topic"]: c for c in json.loads(payload)["channels"]})
    return info, channels


def test_the_live_server_serves_the_pose_at_the_loops_rate():
    scenario = get_scenario("fusion-turbulent-v1")
    scenario = dataclasses.replace(scenario, time_limit_s=SECONDS)
    config = controller_config_for(scenario, {})
    info = RunInfo("sim", "fusion", config, scenario.id, seed=3, start=1)
    recorder = SimRecorder(info, Site.of(scenario), live=("127.0.0.1", 0), record=False)
    client = WsClient("127.0.0.1", recorder.live_port, SUBPROTOCOL)
    try:
        assert client.subprotocol == SUBPROTOCOL
        server_info, channels = _advertised(client)
        assert server_info["name"] == "osl-lite"
        pose = channels[topics.POSE]
        assert (pose["encoding"], pose["schemaName"]) == ("protobuf", "foxglove.FrameTransform")
        assert channels[topics.STEP]["schemaName"] == "osl.Step"
        client.send_json({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": pose["id"]}]})
        received: list[int] = []  # log times [ns]
        probes: list[int] = []

        def read() -> None:
            try:
                while True:
                    opcode, payload = client.receive()
                    if opcode == 2 and payload[0] == MESSAGE_DATA:
                        subscription, log_time = struct.unpack_from("<IQ", payload, 1)
                        assert subscription == 7
                        (probes if log_time == 2**62 else received).append(log_time)
            except (ConnectionError, OSError):
                pass

        reader = threading.Thread(target=read, daemon=True)
        reader.start()

        def probe_arrived() -> bool:  # the subscription is live once a probe comes through
            recorder.pose.log(FrameTransform(child_frame_id="probe"), log_time=2**62)
            return bool(probes)

        wait_for(probe_arrived, 10.0, "the subscription to take effect")
        result, report = run_trial(scenario, "fusion", config, 3, 1, watch=recorder.watch)
        steps = report.steps + 1  # and the final frame
        scenes = sum(1 for t in range(0, int(result.time_s) + 1, 5))
        wait_for(lambda: len(received) >= steps, 10.0, "the run's poses")
    finally:
        recorder.close(None, "done", "test over", fault=False)
        client.close()
    # one pose per step (and the laser's frame with each scene), ten per simulated second
    assert steps <= len(received) <= steps + scenes
    span_s = (max(received) - min(received)) / 1e9
    distinct = len(set(received))
    assert 0.9 * 10 <= (distinct - 1) / span_s <= 1.1 * 10


def test_sim_foxglove_names_its_address(tmp_path, capsys):
    config = tmp_path / "short.toml"
    config.write_text("[scenario]\ntime_limit_s = 2.0\n")
    argv = ["sim", "--foxglove", "0", "--config", str(config), "--out", str(tmp_path)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "foxglove: ws://127.0.0.1:" in printed and not (tmp_path / "run.mcap").exists()


def test_a_port_in_use_is_a_one_line_usage_error(tmp_path, capsys):
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["sim", "--foxglove", str(port), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"--foxglove 127.0.0.1:{port}: cannot serve there" in err and err.count("\n") == 1
    assert not (tmp_path / "steps.csv").exists()
