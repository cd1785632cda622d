"""The sensor stage: quantization, noise statistics and seeds, filters against scipy, delays, the rest."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal as sps

from orchestrator.sensors import SensorChain

H = 0.005


def _run(specs: list[dict], samples: np.ndarray, seed: int = 1, signal: str = "knee_angle") -> np.ndarray:
    chain = SensorChain(signal, specs, H, seed)
    return np.array([chain(k * H, float(x)) for k, x in enumerate(samples)])


def test_quantize_counts_per_rev() -> None:
    lsb = 2 * math.pi / 4096
    x = np.array([0.0, 0.4 * lsb, 0.6 * lsb, -0.6 * lsb, 10.3 * lsb, 1.0])
    y = _run([{"type": "quantize", "counts_per_rev": 4096}], x)
    assert np.allclose(y, [0.0, 0.0, lsb, -lsb, 10 * lsb, round(1.0 / lsb) * lsb], rtol=0, atol=1e-15)
    # every output is a whole number of counts and within half a count of the input
    ramp = np.linspace(-1, 1, 1001)
    q = _run([{"type": "quantize", "counts_per_rev": 4096}], ramp)
    assert np.allclose(q / lsb, np.round(q / lsb), atol=1e-9)
    assert np.max(np.abs(q - ramp)) <= lsb / 2 + 1e-15


def test_quantize_lsb() -> None:
    y = _run([{"type": "quantize", "lsb": 0.25}], np.array([0.1, 0.13, 0.37, -0.2, 1.0]))
    assert list(y) == [0.0, 0.25, 0.25, -0.25, 1.0]


def test_noise_mean_and_std_over_1e5_samples() -> None:
    n = 100_000
    y = _run([{"type": "noise", "std": 0.2, "mean": 0.05}], np.full(n, 1.0), seed=7)
    # standard errors: 0.2/sqrt(n) = 6.3e-4 for the mean, 0.2/sqrt(2n) = 4.5e-4 for the std
    assert abs(np.mean(y) - 1.05) < 5 * 0.2 / math.sqrt(n)
    assert abs(np.std(y) - 0.2) < 5 * 0.2 / math.sqrt(2 * n)


def test_noise_seed_reproducible_and_streams_independent() -> None:
    x = np.zeros(1000)
    spec = [{"type": "noise", "std": 1.0}]
    a = _run(spec, x, seed=3)
    assert np.array_equal(a, _run(spec, x, seed=3))
    assert not np.array_equal(a, _run(spec, x, seed=4))
    other = _run(spec, x, seed=3, signal="tube_force")
    assert not np.array_equal(a, other)
    assert abs(np.corrcoef(a, other)[0, 1]) < 0.15


def test_bias_gain_offset_saturate() -> None:
    x = np.array([-3.0, -0.5, 0.0, 0.5, 3.0])
    y = _run([{"type": "bias", "value": 0.1}, {"type": "gain", "gain": 2.0, "offset": -0.2},
              {"type": "saturate", "min": -1.0, "max": 1.5}], x)
    expected = np.clip(2.0 * (x + 0.1) - 0.2, -1.0, 1.5)
    assert np.allclose(y, expected, rtol=0, atol=1e-15)


def test_first_order_lowpass_matches_lfilter() -> None:
    rng = np.random.default_rng(0)
    x = rng.standard_normal(2000) + 3.0
    fc = 15.0
    alpha = math.exp(-2 * math.pi * fc * H)
    b, a = [1 - alpha], [1.0, -alpha]
    expected, _ = sps.lfilter(b, a, x, zi=sps.lfilter_zi(b, a) * x[0])
    y = _run([{"type": "lowpass", "cutoff_hz": fc}], x)
    assert np.max(np.abs(y - expected)) < 1e-12
    zero_start = _run([{"type": "lowpass", "cutoff_hz": fc, "initial": "zero"}], x)
    assert np.max(np.abs(zero_start - sps.lfilter(b, a, x))) < 1e-12


@pytest.mark.parametrize("order", [1, 2, 4])
def test_butterworth_matches_lfilter(order: int) -> None:
    rng = np.random.default_rng(order)
    x = np.sin(np.arange(3000) * 0.05) + 0.3 * rng.standard_normal(3000)
    b, a = sps.butter(order, 5.0, fs=1 / H)
    expected, _ = sps.lfilter(b, a, x, zi=sps.lfilter_zi(b, a) * x[0])
    y = _run([{"type": "butterworth", "cutoff_hz": 5.0, "order": order}], x)
    assert np.max(np.abs(y - expected)) < 1e-10


def test_delay_in_samples() -> None:
    x = np.arange(10, dtype=float) + 1.0
    y = _run([{"type": "delay", "samples": 3}], x)
    assert list(y) == [1.0, 1.0, 1.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]
    assert list(_run([{"type": "delay", "samples": 0}], x)) == list(x)


def test_sample_and_hold() -> None:
    x = np.arange(9, dtype=float)
    y = _run([{"type": "sample_hold", "period": 3 * H}], x)
    assert list(y) == [0, 0, 0, 3, 3, 3, 6, 6, 6]
    with pytest.raises(ValueError, match="whole number of steps"):
        SensorChain("s", [{"type": "sample_hold", "period": 1.5 * H}], H, 0)


def test_stage_order_matters() -> None:
    x = np.array([0.3])
    q_then_gain = _run([{"type": "quantize", "lsb": 1.0}, {"type": "gain", "gain": 2.0}], x)
    gain_then_q = _run([{"type": "gain", "gain": 2.0}, {"type": "quantize", "lsb": 1.0}], x)
    assert q_then_gain[0] == 0.0 and gain_then_q[0] == 1.0


def test_cutoff_above_nyquist_rejected() -> None:
    with pytest.raises(ValueError, match="Nyquist"):
        SensorChain("s", [{"type": "butterworth", "cutoff_hz": 150.0}], H, 0)


def test_a_new_kind_of_stage_is_one_class(tmp_path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A dead band (|x| < width reads 0), written as one Stage subclass and registered: the scenario checks its
    keys, the chain runs it, and a Co-Simulation run without its C side takes the Python loop and says so."""
    import yaml

    from conftest import test_fmu
    from orchestrator import scenario as scenario_module
    from orchestrator import sensors
    from orchestrator.runner import run_scenario

    class DeadBand(sensors.Stage):
        kind = "dead_band"
        fields = {"width": (scenario_module.POSITIVE, True, None)}

        def __init__(self, width: float) -> None:
            self.width = width

        @classmethod
        def make(cls, spec, step, seed, signal, index):  # type: ignore[no-untyped-def]
            return cls(spec["width"])

        def __call__(self, t: float, x: float) -> float:
            return 0.0 if abs(x) < self.width else x

    monkeypatch.setitem(sensors.STAGES, "dead_band", DeadBand)
    x = np.array([0.05, -0.2, 0.09, 0.3])
    assert list(_run([{"type": "dead_band", "width": 0.1}], x)) == [0.0, -0.2, 0.0, 0.3]
    data = {"plant": {"fmu": str(test_fmu("orch_first_order")), "interface": "co_simulation",
                      "parameters": {"a": 2.0, "b": 3.0}},
            "controllers": {"ctrl": {"fmu": str(test_fmu("orch_p_controller")), "parameters": {"K": 4.0, "r": 0.5}}},
            "connections": [{"from": "plant.x", "to": "ctrl.y"}, {"from": "ctrl.u", "to": "plant.u"}],
            "sensors": {"x": [{"type": "dead_band", "width": 0.6}]},
            "stop_time": 0.5, "report": False, "record": ["x", "ctrl.y"]}
    path = tmp_path / "dead_band.yaml"
    path.write_text(yaml.safe_dump(data))
    summary = run_scenario(path, tmp_path / "out", progress=False)
    assert summary["status"] == "completed"
    assert any("dead_band, which has no C implementation" in w for w in summary["warnings"])
    from orchestrator.recorder import read_csv

    columns = read_csv(tmp_path / "out" / "result.csv")
    x, sensed = columns["x"][:-1], columns["ctrl.y"][:-1]  # the last row: no controller step, its input as before
    assert np.array_equal(sensed, np.where(np.abs(x) < 0.6, 0.0, x)) and np.any(sensed == 0.0) and np.any(sensed > 0)
    data["sensors"]["x"] = [{"type": "dead_band"}]
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(Exception, match="width"):
        run_scenario(path, tmp_path / "bad", progress=False)
