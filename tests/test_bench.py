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
