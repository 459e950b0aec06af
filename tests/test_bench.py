"""The benchmark's statistics helper (the timings themselves are measured, never asserted)."""

from osl_lite.bench.stats import percentiles_us


def test_percentiles_are_in_microseconds():
    samples_ns = [1000 * k for k in range(1, 101)]  # 1..100 us
    stats = percentiles_us(samples_ns)
    assert stats["p50"] == 50.5
    assert stats["p99"] == 99.01
    assert stats["max"] == 100.0
    assert stats["samples"] == 100


def test_the_policy_bench_times_both_runners_and_the_memory():
    from osl_lite.bench.policy import WARM_UP, bench_policy

    results = bench_policy(queries=WARM_UP + 20)
    assert results["queries"] == 20
    for key in ("fnn_us", "lstm_us", "numpy_fnn_us", "numpy_lstm_us", "memory_us"):
        figure = results[key]
        assert figure["samples"] == 20 and 0 < figure["p50"] <= figure["p99"] <= figure["max"]


def test_the_simulator_factors_take_each_trials_fastest_pass_the_scenarios_in_turn(
    monkeypatch,
):
    """Trials stand in for searches (walls set, nothing timed): each trial's least wall of
    the passes, the two scenarios alternating seed by seed, step times from the first pass."""
    import osl_lite.bench.run as bench
    from osl_lite.loop import LoopReport

    walls = iter([2.0, 1.0, 1.5, 4.0, 1.0, 3.0, 0.5, 2.0] * bench.BENCH_PASSES)
    order = []

    def trial(scenario_id, seed, keep_timings):
        order.append((scenario_id, seed, keep_timings))
        report = LoopReport(
            "found", 10.0 * (seed + 1), 5, 0, step_ns=[1000] if keep_timings else []
        )
        return next(walls) * (1 + (len(order) - 1) // 8), report  # later passes slower

    monkeypatch.setattr(bench, "BENCH_SEEDS", (0, 1, 2, 3))
    monkeypatch.setattr(bench, "_fusion_trial", trial)
    results = bench.bench_fusion_trials()
    v2, v3 = bench.BENCH_SCENARIO, bench.BENCH_SCENARIO_V3
    assert order[:4] == [(v2, 0, True), (v3, 0, True), (v2, 1, True), (v3, 1, True)]
    assert len(order) == 8 * bench.BENCH_PASSES and not any(k for *_, k in order[8:])
    # the first pass was the fastest: v2 walls 2.0, 1.5, 1.0, 0.5; v3 1.0, 4.0, 3.0, 2.0
    assert results["sim_trials"]["wall_s"] == 5.0
    assert results["sim_realtime_factor"] == round(100.0 / 5.0, 1)
    assert results["sim_realtime_factor_v3"] == round(100.0 / 10.0, 1)
    assert results["sim_trials_v3"]["passes"] == bench.BENCH_PASSES
    assert results["controller_step_us"]["samples"] == 4  # -v2's first pass
