"""Issue 11 on the -v2 plume: the demonstrations' scenario version and arenas, DAgger's
shadow expert, and the mirror augmentation of S and C."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from osl_lite.behaviours import HeadingIntent
from osl_lite.controller import Controller
from osl_lite.loop import SimBackend, run_loop
from osl_lite.methods import method_rows
from osl_lite.policy.state import command_of
from osl_lite.sim.env import OslEnv
from osl_lite.sim.scenarios import get_scenario
from osl_lite.training import augment, demos
from osl_lite.training.dagger import ShadowExpert, ShadowRecorder
from osl_lite.training.train_arenas import TRACE_TRAIN_D_V2, training_ids, training_scenario
from osl_lite.trials import controller_config_for

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def train(load_tool):
    """tools/train_policy.py as a module."""
    return load_tool("train_policy")


class Tee:
    """A step log that keeps every decision and passes it on."""

    def __init__(self, inner=None) -> None:
        self.decisions = []
        self.inner = inner

    def write(self, decision, step_us):
        self.decisions.append(decision)
        if self.inner is not None:
            self.inner.write(decision, step_us)

    def close(self):
        if self.inner is not None:
            self.inner.close()


# ------------------------------------------------------------------ the demonstrations
def test_the_demonstrations_default_to_the_v2_training_arenas():
    assert demos.TRAIN_SCENARIOS == ("trace-train-a-v2", "trace-train-b-v2", "trace-train-c-v2")
    assert demos.train_scenarios(1) == ("trace-train-a-v1", "trace-train-b-v1", "trace-train-c-v1")
    assert demos.train_scenarios(2, ("d",)) == ("trace-train-d-v2",)
    with pytest.raises(ValueError, match="must be one of"):
        demos.train_scenarios(3)
    with pytest.raises(ValueError, match="unknown training arenas"):
        training_ids(("e",), 2)


@pytest.mark.parametrize("held_out", ["trace-unseen-a-v2", "trace-table2-v1"])
def test_a_held_out_arena_is_no_training_arena(held_out):
    get_scenario(held_out)  # it exists
    with pytest.raises(ValueError, match="held out"):
        training_scenario(held_out)


def test_osl_lite_demos_records_the_scenario_version_and_arenas_asked_for(tmp_path, capsys):
    from osl_lite.cli import main

    out = tmp_path / "moth.npz"
    argv = ["demos", "--expert", "moth", "--out", str(out), "--workers", "1", "--quiet"]
    assert main([*argv, "--trials", "1", "--scenario-version", "1", "--arenas", "d"]) == 0
    _, provenance = demos.load(out)
    assert provenance["scenarios"] == ["trace-train-d-v1"]
    assert provenance["driver"] == "moth" and provenance["labels"] == "the expert driving"
    assert list(provenance["plume_model"]) == ["trace-train-d-v1"]
    assert main([*argv, "--trials", "3", "--driver", "fnn-bayes"]) == 2
    assert "--driver fnn-bayes is not trained on the moth expert" in capsys.readouterr().err
    assert main([*argv, "--trials", "1", "--arenas", "--random-arenas", "1"]) == 0
    assert demos.load(out)[1]["scenarios"] == ["trace-train-r00-v2"]
    more = ["--random-arenas", "2", "--random-arenas-from", "900"]
    assert main([*argv, "--trials", "2", "--arenas", *more]) == 0
    assert demos.load(out)[1]["scenarios"] == ["trace-train-r900-v2", "trace-train-r901-v2"]
    assert main([*argv, "--trials", "1", "--arenas"]) == 2
    assert "no training arenas" in capsys.readouterr().err


def test_trace_train_d_is_the_trace_arena_with_the_wind_along_x():
    a = get_scenario("trace-train-a-v2")
    d = TRACE_TRAIN_D_V2
    assert d.arena.x_min_m == a.arena.x_min_m and d.arena.y_max_m == a.arena.y_max_m
    assert d.meander == a.meander and d.mq3_preroll_s == a.mq3_preroll_s
    assert d.background_mps[0] < 0 and d.background_mps[1] == 0  # towards -x
    assert (d.plume.release_rate_hz, d.plume.puff_mass_mg) == (10.0, 3.0)
    for start in d.starts:  # downwind of the source, inside the walls
        assert 1.5 <= d.plume.source_x_m - start.x_m <= 2.5
        assert d.arena.x_min_m < start.x_m and abs(start.y_m - d.plume.source_y_m) <= 0.6


# ------------------------------------------------------------------------------ DAgger
def test_a_shadow_expert_labels_as_the_expert_itself_when_it_drives():
    """The moth drives; a shadow moth fed the same percepts picks the same row and the
    same heading at every step (its state follows the percepts alone)."""
    scenario = get_scenario("trace-train-a-v2")
    config = controller_config_for(scenario, {})
    tee = Tee()
    run_loop(Controller(config, "moth"), SimBackend(OslEnv(scenario), 4, 1), log=tee, max_steps=300)
    shadow = ShadowExpert(config, "moth")
    rows = {row.id: row for row in method_rows("moth")}
    kinds = set()
    for decision in tee.decisions:
        behaviour_id, command = shadow.label(decision.percept)
        assert behaviour_id == decision.behaviour_id
        kinds.add(behaviour_id)
        intent = rows[behaviour_id].act(decision.percept, decision.plan, config.motion)
        if isinstance(intent, HeadingIntent):
            assert command == command_of(config.motion.trace_cruise_mps, intent.heading_rad)
        else:
            assert command is None
    assert len(kinds) >= 2  # the search went past its first row


def test_the_shadow_recorder_labels_the_drivers_states_with_the_experts_rows(tmp_path):
    """A network drives (a stand-in that heads +x whatever it sees); the rows the recorder
    writes are the driver's S and the shadow moth's rows, never the driver's `imitate`."""
    from osl_lite.perception.percept import Plan

    scenario = get_scenario("trace-train-b-v2")
    config = controller_config_for(scenario, {})
    controller = Controller(config, "fnn-moth")

    class Straight:
        def reset(self):
            pass

        def update(self, percept):
            return Plan(policy_command_xy_mps=(0.15, 0.0))

    controller._planner = Straight()
    path = tmp_path / "dagger.csv"
    tee = Tee(ShadowRecorder(str(path), config, "moth"))
    run_loop(controller, SimBackend(OslEnv(scenario), 2, 0), log=tee, max_steps=200)
    rows = np.loadtxt(path, delimiter=",", converters={9: demos._cell, 10: demos._cell})
    assert len(rows) == len(tee.decisions)
    assert {d.behaviour_id for d in tee.decisions} <= {1, 11, 12}
    moth_ids = {row.id for row in method_rows("moth")}
    assert set(rows[:, 0].astype(int)) <= moth_ids and 12 not in set(rows[:, 0].astype(int))
    poses = np.array([(d.percept.pose.x_m, d.percept.pose.y_m) for d in tee.decisions])
    assert np.allclose(rows[:, 5:7], poses, atol=1e-5)  # S's x, y: where the driver went
    labelled = np.isfinite(rows[:, 9:11]).all(axis=1)
    assert labelled.any()
    assert np.allclose(np.hypot(rows[labelled, 9], rows[labelled, 10]), 0.15, atol=1e-6)


def test_record_refuses_a_driver_of_another_expert(tmp_path):
    with pytest.raises(ValueError, match="not a network trained on the bayes expert"):
        demos.record("bayes", 3, tmp_path / "x.npz", driver="fnn-moth", workers=1)


# ---------------------------------------------------------------------- augmentation
def test_a_mirror_reflects_positions_about_the_centre_and_flips_the_vectors():
    centre = (-0.5, 3.5)
    s = np.array([[12.0, 0.3, -0.4, 512.0, 1.0, 2.0, 0.1, -0.05]], dtype=np.float32)
    before = s.copy()
    mx = augment.mirror_states(s, "x", centre)
    assert mx[0].tolist() == pytest.approx([12.0, -0.3, -0.4, 512.0, -2.0, 2.0, -0.1, -0.05])
    my = augment.mirror_states(s, "y", centre)
    assert my[0].tolist() == pytest.approx([12.0, 0.3, 0.4, 512.0, 1.0, 5.0, 0.1, 0.05])
    mxy = augment.mirror_states(s, "xy", centre)
    assert np.allclose(mxy, augment.mirror_states(mx, "y", centre))
    c = np.array([[0.09, -0.12]], dtype=np.float32)
    assert augment.mirror_commands(c, "xy")[0].tolist() == pytest.approx([-0.09, 0.12])
    assert np.array_equal(s, before)  # the input is not changed in place


def test_each_mirror_undoes_itself_and_keeps_the_states_in_the_arena():
    rng = np.random.default_rng(7)
    scenario = get_scenario("trace-train-a-v2")
    a = scenario.arena
    s = rng.standard_normal((50, 8)).astype(np.float32)
    s[:, 4] = rng.uniform(a.x_min_m, a.x_max_m, 50)
    s[:, 5] = rng.uniform(a.y_min_m, a.y_max_m, 50)
    centre = augment.arena_centre(scenario)
    for axes in augment.MIRRORS:
        m = augment.mirror_states(s, axes, centre)
        assert np.allclose(augment.mirror_states(m, axes, centre), s, atol=1e-5)
        assert (m[:, 4] >= a.x_min_m - 1e-5).all() and (m[:, 4] <= a.x_max_m + 1e-5).all()
        assert (m[:, 5] >= a.y_min_m - 1e-5).all() and (m[:, 5] <= a.y_max_m + 1e-5).all()


def test_no_reflection_lands_on_a_held_out_arena():
    """trace-train-c's source (0, 5), wind -y, reflects about x = -0.5 onto (-1, 5), wind
    -y: trace-unseen-b's and trace-table2's. That one is dropped, the others kept."""
    c = get_scenario("trace-train-c-v2")
    assert augment.held_out_clash(c, "x") in ("trace-unseen-b-v2", "trace-table2-v2")
    assert augment.allowed_mirrors(c) == ("y", "xy")
    for letter in "abd":
        scenario = training_scenario(f"trace-train-{letter}-v2")
        assert augment.allowed_mirrors(scenario) == augment.MIRRORS
    # the check is real: a source on a held-out one with its wind is found
    (sx, sy), (wx, wy) = augment.mirrored_setup(c, "x")
    unseen_b = get_scenario("trace-unseen-b-v2")
    assert math.hypot(sx - unseen_b.plume.source_x_m, sy - unseen_b.plume.source_y_m) < 1e-9
    assert (wx, wy) == pytest.approx((0.0, -1.0))


def test_a_translation_moves_every_step_of_a_window_alike_and_nothing_else():
    rng = np.random.default_rng(3)
    windows = rng.standard_normal((5, 4, 8)).astype(np.float32)
    offsets = rng.uniform(-1.0, 1.0, (5, 2))
    moved = augment.translate_states(windows, offsets)
    x, y = augment.POSITION_COLUMNS
    assert np.allclose(moved[..., x] - windows[..., x], offsets[:, :1])
    assert np.allclose(moved[..., y] - windows[..., y], offsets[:, 1:])
    others = [i for i in range(8) if i not in (x, y)]
    assert np.array_equal(moved[..., others], windows[..., others])
    flat = augment.translate_states(windows[:, 0], offsets)  # the FNN's (n, 8) too
    assert np.allclose(flat, moved[:, 0])


def test_a_translation_onto_a_held_out_source_with_its_wind_is_caught(train):
    """trace-train-d's source (0.5, 5.5), wind -x, moved by (0.5, -5.5) stands on
    trace-unseen-a's (1, 0), wind -x: a clash. The same move with the wind along +y is not
    one, and neither is a move that stops 1.2 m short."""
    d = training_scenario("trace-train-d-v2")
    held_out = augment.held_out_setups(d)
    assert len(held_out) == 4  # unseen a, b, c and table2 at -v2
    (sx, sy), (wx, wy) = augment.mirrored_setup(d, "")
    setups = np.array([[sx, sy, wx, wy], [sx, sy, 0.0, 1.0], [sx, sy, wx, wy]])
    offsets = np.array([[0.5, -5.5], [0.5, -5.5], [0.5, -4.3]])
    assert augment.translation_clashes(setups, offsets, held_out).tolist() == [
        True,
        False,
        False,
    ]
    drawn = train.translation_offsets(
        np.repeat(setups[:1], 2000, axis=0), 5.0, held_out, np.random.default_rng(0)
    )
    landed = np.hypot(sx + drawn[:, 0] - 1.0, sy + drawn[:, 1] - 0.0)
    assert (landed >= augment.HELD_OUT_RADIUS_M).all()  # none kept on unseen a
    assert (drawn == 0.0).all(axis=1).sum() > 0  # and some were set to zero for it
    assert np.abs(drawn).max() <= 5.0


# ------------------------------------------------------------ training on several files
def _fake_dataset(
    path: Path, scenarios: list[str], steps: int, seed: int, expert: str = "moth"
) -> None:
    rng = np.random.default_rng(seed)
    n = steps * len(scenarios)
    commands = rng.standard_normal((n, 2)).astype(np.float32)
    commands[::7] = np.nan  # steps without a C
    provenance = {
        "format": demos.DATASET_FORMAT,
        "expert": expert,
        "scenarios": sorted(set(scenarios)),
        "trials": len(scenarios),
        "found": len(scenarios),
        "trial_seeds": [{"scenario": s, "seed": i, "start": 0} for i, s in enumerate(scenarios)],
        "state_names": list(demos.STATE_NAMES),
    }
    demos._write_npz_atomic(
        path,
        states=rng.standard_normal((n, 8)).astype(np.float32),
        commands=commands,
        behaviour_ids=np.full(n, 6, dtype=np.int16),
        trial_index=np.repeat(np.arange(len(scenarios), dtype=np.int32), steps),
        trial_outcome=np.array(["found"] * len(scenarios)),
        provenance_json=np.array(json.dumps(provenance)),
    )


def test_datasets_aggregate_trial_by_trial_and_mirrors_multiply_the_samples(tmp_path, train):
    first, second = tmp_path / "a.npz", tmp_path / "b.npz"
    _fake_dataset(first, ["trace-train-a-v2", "trace-train-c-v2"], 14, seed=1)
    _fake_dataset(second, ["trace-train-d-v2"], 14, seed=2)
    arrays, provenance, trial_scenarios = train.load_datasets([first, second])
    assert trial_scenarios == ["trace-train-a-v2", "trace-train-c-v2", "trace-train-d-v2"]
    assert arrays["trial_index"].tolist() == [0] * 14 + [1] * 14 + [2] * 14
    assert [d["dataset_file"] for d in provenance["datasets"]] == ["a.npz", "b.npz"]
    trials = np.array([0, 1, 2])
    x, y, none = train.samples(arrays, trials, 4)
    xm, ym, setups = train.samples(arrays, trials, 4, trial_scenarios)
    assert none is None and len(setups) == len(xm)
    per_trial = 12  # 14 steps, two without a C
    assert len(x) == 3 * per_trial
    assert len(xm) == (4 + 3 + 4) * per_trial  # train-c's x reflection is dropped
    # each sample's source and wind as reflected: train-a's (-0.4, 1), +y, about x = -0.5
    assert setups[0].tolist() == pytest.approx([-0.4, 1.0, 0.0, 1.0])
    assert setups[per_trial].tolist() == pytest.approx([-0.6, 1.0, 0.0, 1.0])
    # the first trial's x reflection follows its original, window by window
    centre = augment.arena_centre(get_scenario("trace-train-a-v2"))
    assert np.allclose(
        xm[per_trial : 2 * per_trial], augment.mirror_states(x[:per_trial], "x", centre)
    )
    assert np.allclose(ym[per_trial : 2 * per_trial], augment.mirror_commands(y[:per_trial], "x"))


@pytest.mark.parametrize(
    ("expert", "shift", "message"),
    [
        ("bayes", "1.0", "with the moth expert only"),
        ("moth", "0", "valid is 0 < SHIFT_M <= 5 m"),
        ("moth", "6", "valid is 0 < SHIFT_M <= 5 m"),
    ],
)
def test_translation_is_refused_for_the_bayesian_expert_and_out_of_range(
    tmp_path, capsys, expert, shift, message, train
):
    pytest.importorskip("torch")
    dataset, out = tmp_path / "d.npz", tmp_path / "x.onnx"
    _fake_dataset(dataset, ["trace-train-a-v2"] * 3, 10, seed=4, expert=expert)
    argv = ["--dataset", str(dataset), "--arch", "fnn", "--out", str(out), "--shift-m", shift]
    assert train.main(argv) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_a_dataset_of_a_held_out_arena_is_refused(tmp_path, train):
    bad = tmp_path / "bad.npz"
    _fake_dataset(bad, ["trace-train-a-v2", "trace-unseen-a-v2"], 5, seed=3)
    with pytest.raises(ValueError, match="trace-unseen-a-v2 is held out"):
        train.load_datasets([bad])


def test_the_drawn_arenas_are_seeded_clear_of_the_held_out_ones_and_their_starts_downwind():
    from osl_lite.training.train_arenas import RANDOM_ARENA_CLEARANCE_M, random_arena

    first = [random_arena(i) for i in range(8)]
    assert [s.id for s in first] == [f"trace-train-r{i:02d}-v2" for i in range(8)]
    assert random_arena(3) == first[3]  # the same draw every time
    assert training_scenario("trace-train-r05-v2") == first[5]
    assert random_arena(2, version=1).meander is None and first[2].meander is not None
    for i, s in enumerate(first):
        wx, wy = s.background_mps
        assert (wx != 0) == (i % 2 == 0)  # even: along x, odd: along y
        sx, sy = s.source_xy_m
        for start in s.starts:
            along = ((start.x_m - sx) * wx + (start.y_m - sy) * wy) / 0.05
            assert 1.5 - 1e-6 <= along <= 3.0 + 0.01
            across = abs((start.x_m - sx) * wy - (start.y_m - sy) * wx) / 0.05
            assert across <= 1.0 + 0.01
            assert s.arena.x_min_m + 0.45 - 0.01 <= start.x_m <= s.arena.x_max_m - 0.45 + 0.01
            assert s.arena.y_min_m + 0.45 - 0.01 <= start.y_m <= s.arena.y_max_m - 0.45 + 0.01
        for axes in ("", *augment.MIRRORS):
            assert augment.held_out_clash(s, axes, RANDOM_ARENA_CLEARANCE_M) is None
    # and the clearance check would see one on a held-out source
    unseen_a = get_scenario("trace-unseen-a-v2")
    assert augment.held_out_clash(unseen_a, "", RANDOM_ARENA_CLEARANCE_M) == "trace-unseen-a-v2"


def test_the_drawn_arenas_reach_the_side_walls_as_trace_unseen_a_does():
    """trace-unseen-a's source is 1 m from a side wall: the draw covers sources that near."""
    from osl_lite.training.train_arenas import random_arena, side_wall_distance_m

    near = [s.id for s in map(random_arena, range(40)) if side_wall_distance_m(s) <= 1.0]
    assert len(near) >= 4
    assert side_wall_distance_m(get_scenario("trace-unseen-a-v2")) == pytest.approx(1.0)
    assert side_wall_distance_m(get_scenario("trace-unseen-b-v2")) == pytest.approx(1.5)


def test_the_drawn_arenas_reach_the_upwind_wall_in_an_x_wind_as_unseen_a_and_c_do():
    """trace-unseen-a's and c's sources are 0.5 m from the upwind wall, the wind along x:
    the 1.0 m clearance leaves room for such arenas (at 1.5 m there were none)."""
    from osl_lite.training.train_arenas import random_arena, upwind_wall_distance_m

    x_wind = map(random_arena, range(0, 200, 2))  # even NN: the wind along x
    near = [s.id for s in x_wind if upwind_wall_distance_m(s) <= 0.75]
    assert len(near) >= 5
    for k in "ac":
        assert upwind_wall_distance_m(get_scenario(f"trace-unseen-{k}-v2")) == pytest.approx(0.5)
