"""The sensor stage: a chain of stages per plant output, evaluated once per communication point.

Stages (in the order the scenario lists them): sample_hold (period), quantize (counts_per_rev or lsb),
noise (seeded Gaussian, one independent stream per signal and stage), bias, gain (gain and offset),
saturate, lowpass (first order, exact discretization y_k = a*y_(k-1) + (1-a)*x_k, a = exp(-2*pi*fc*T)),
butterworth (scipy.signal.butter, run sample by sample as lfilter would), delay (whole samples).

A stage that does not fit the base step is a StageError naming its place in the chain: a sample_hold period that is
not a whole number of steps (or more than MAX_HOLD_STEPS), a filter cutoff at or above the Nyquist frequency, an
IIR filter (lowpass, butterworth) whose discretized poles are not all strictly inside the unit circle.
"""

from __future__ import annotations

import math
import zlib
from collections import deque
from collections.abc import Callable
from fractions import Fraction
from typing import Any, ClassVar

import numpy as np

from orchestrator.scenario import (MAX_BUTTERWORTH_ORDER, MAX_DELAY_SAMPLES, MAX_STEPS, NON_NEGATIVE, NUMBER, ONE_OF_INITIAL,
                                   POSITIVE, POSITIVE_INT, leaf, whole_in, number_text)

MAX_HOLD_STEPS = MAX_STEPS  # a sample_hold period in base steps: no run is longer


class StageError(ValueError):
    """A stage that does not fit the base step; ``index`` is its place in the chain (set by SensorChain), ``expected``
    what would."""

    def __init__(self, problem: str, expected: str) -> None:
        super().__init__(problem)
        self.problem = problem
        self.expected = expected
        self.index: int | None = None


class Stage:
    """One stage of a sensor chain. A kind of stage is one subclass (``STAGES``): ``kind``, the scenario's
    ``type``; ``fields``, its scenario keys as ``scenario`` checks them ((check, required, default)); ``problem``,
    what is wrong with a combination of keys; ``make``, the stage from its checked keys; ``__call__``, one
    sample. For the C loop of a Co-Simulation plant (``csloop.c``'s ``stage``) also ``C_KIND`` and ``to_c``; a
    kind without them runs on the Python loop, and the run's summary says so."""

    kind: ClassVar[str] = ""
    fields: ClassVar[dict[str, tuple]] = {}
    C_KIND: ClassVar[int] = 0  # its case in csloop.c (the enum there); 0: none

    @classmethod
    def problem(cls, spec: dict[str, Any]) -> tuple[str, str] | None:
        """(problem, expected) of keys that do not go together, or None."""
        return None

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        raise NotImplementedError

    def __call__(self, t: float, x: float) -> float:
        raise NotImplementedError

    def to_c(self, target: Any, array: Callable[[Any], int]) -> Callable[[int], None] | None:
        """Fills csloop.c's Stage ``target`` (``array(values)``: the address of a float64 copy kept alive);
        returns what to do once the C loop is sure to run, given its number of steps, or None."""
        raise NotImplementedError


class SampleHold(Stage):
    kind, C_KIND = "sample_hold", 1
    fields = {"period": (POSITIVE, True, None)}

    def __init__(self, period: float, step: float) -> None:
        ratio = period / step
        if not math.isfinite(ratio) or ratio > MAX_HOLD_STEPS * (1 + 1e-9):
            raise StageError(f"sample_hold period {number_text(period)} s is {number_text(ratio)} base steps of "
                             f"{number_text(step)} s; at most {number_text(MAX_HOLD_STEPS)}",
                             f"a period of at most {number_text(MAX_HOLD_STEPS)} steps of {number_text(step)} s")
        if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise StageError(f"sample_hold period {period} s is not a whole number of steps of {step} s",
                             f"a whole number of steps of {step} s")
        self.every = int(round(ratio))
        self.count = 0
        self.held = 0.0

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        return cls(spec["period"], step)

    def __call__(self, t: float, x: float) -> float:
        if self.count % self.every == 0:
            self.held = x
        self.count += 1
        return self.held

    def to_c(self, target: Any, array: Callable[[Any], int]) -> None:
        target.every, target.count, target.held = self.every, self.count, float(self.held)


class Quantize(Stage):
    """Rounds to the nearest multiple of the resolution (2*pi/counts_per_rev, or lsb)."""

    kind, C_KIND = "quantize", 2
    fields = {"counts_per_rev": (POSITIVE_INT, False, None), "lsb": (POSITIVE, False, None)}

    def __init__(self, counts_per_rev: int | None, lsb: float | None) -> None:
        self.lsb = 2.0 * math.pi / counts_per_rev if counts_per_rev else float(lsb)  # type: ignore[arg-type]

    @classmethod
    def problem(cls, spec: dict[str, Any]) -> tuple[str, str] | None:
        if (spec["counts_per_rev"] is None) == (spec["lsb"] is None):
            return "quantize needs exactly one of counts_per_rev and lsb", "counts_per_rev: 4096 or lsb: 0.001"
        return None

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        return cls(spec.get("counts_per_rev"), spec.get("lsb"))

    def __call__(self, t: float, x: float) -> float:
        q = x / self.lsb + 0.5
        # an infinite or NaN quotient (a tiny lsb, a value that is not finite) passes as C's floor passes it
        return self.lsb * math.floor(q) if math.isfinite(q) else self.lsb * q

    def to_c(self, target: Any, array: Callable[[Any], int]) -> None:
        target.a = self.lsb


class Noise(Stage):
    kind, C_KIND = "noise", 3
    fields = {"std": (NON_NEGATIVE, True, None), "mean": (NUMBER, False, 0.0)}

    def __init__(self, std: float, mean: float, rng: np.random.Generator) -> None:
        self.std, self.mean, self.rng = std, mean, rng

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        return cls(spec["std"], spec.get("mean", 0.0), stream(seed, signal, index))

    def __call__(self, t: float, x: float) -> float:
        return x + self.mean + self.std * float(self.rng.standard_normal())

    def to_c(self, target: Any, array: Callable[[Any], int]) -> Callable[[int], None]:
        target.a, target.b = self.mean, self.std

        def draw(n_steps: int) -> None:  # the numbers the generator would give the Python stage, one per step
            target.data = array(self.rng.standard_normal(max(n_steps, 1)))

        return draw


class Affine(Stage):
    C_KIND = 4

    def __init__(self, gain: float, offset: float) -> None:
        self.gain, self.offset = gain, offset

    def __call__(self, t: float, x: float) -> float:
        return self.gain * x + self.offset

    def to_c(self, target: Any, array: Callable[[Any], int]) -> None:
        target.a, target.b = self.gain, self.offset


class Bias(Affine):
    kind = "bias"
    fields = {"value": (NUMBER, True, None)}

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        return cls(1.0, spec["value"])


class Gain(Affine):
    kind = "gain"
    fields = {"gain": (NUMBER, False, 1.0), "offset": (NUMBER, False, 0.0)}

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        return cls(spec.get("gain", 1.0), spec.get("offset", 0.0))


class Saturate(Stage):
    kind, C_KIND = "saturate", 5
    fields = {"min": (NUMBER, False, None), "max": (NUMBER, False, None)}

    def __init__(self, low: float | None, high: float | None) -> None:
        self.low = -math.inf if low is None else low
        self.high = math.inf if high is None else high

    @classmethod
    def problem(cls, spec: dict[str, Any]) -> tuple[str, str] | None:
        if spec["min"] is not None and spec["max"] is not None and spec["min"] > spec["max"]:
            return "min is larger than max", "min <= max"
        return None

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        return cls(spec.get("min"), spec.get("max"))

    def __call__(self, t: float, x: float) -> float:
        return min(max(x, self.low), self.high)

    def to_c(self, target: Any, array: Callable[[Any], int]) -> None:
        target.a, target.b = self.low, self.high


def scipy_signal() -> Any:
    """scipy.signal, imported when a filter stage is made: the import is slow, and every run without a filter
    (and every sweep worker) would pay for it at start."""
    from scipy import signal

    return signal


class Filter(Stage):
    """A discrete IIR filter b/a run one sample at a time (direct form II transposed, as lfilter)."""

    C_KIND = 7

    def __init__(self, b: np.ndarray, a: np.ndarray, initial: str) -> None:
        self.b = np.asarray(b, dtype=float) / a[0]
        self.a = np.asarray(a, dtype=float) / a[0]
        self.initial = initial
        self.z: np.ndarray | None = None
        self.sps = scipy_signal()

    @staticmethod
    def below_nyquist(kind: str, cutoff_hz: float, step: float) -> None:
        nyquist = 0.5 / step
        if cutoff_hz >= nyquist:
            raise StageError(f"{kind} cutoff {cutoff_hz} Hz is not below the Nyquist frequency {nyquist} Hz",
                             f"a cutoff_hz below {nyquist:g} Hz (half the sampling rate 1/step)")

    def __call__(self, t: float, x: float) -> float:
        if self.z is None:
            zi = self.sps.lfilter_zi(self.b, self.a) if len(self.a) > 1 else np.zeros(0)
            self.z = zi * x if self.initial == "steady" else np.zeros_like(zi)
        y, self.z = self.sps.lfilter(self.b, self.a, [x], zi=self.z)
        return float(y[0])

    def to_c(self, target: Any, array: Callable[[Any], int]) -> None:
        b, a = np.asarray(self.b, dtype=np.float64), np.asarray(self.a, dtype=np.float64)
        if self.z is not None or a[0] != 1.0:
            raise NotInC("a filter that has samples already, or is not normalized")
        initial = self.sps.lfilter_zi(b, a) if len(a) > 1 else np.zeros(0)
        size = max(len(a), len(b))  # lfilter pads the shorter with zeros
        if len(initial) != size - 1:
            raise NotInC("a filter without an initial state for each delay")
        b, a = np.pad(b, (0, size - len(b))), np.pad(a, (0, size - len(a)))
        target.size = len(a) - 1
        target.data = array([0.0] * target.size)
        target.b_coef, target.a_coef, target.initial = array(b), array(a), array(initial)
        target.steady = int(self.initial == "steady")


class Lowpass(Filter):
    kind = "lowpass"
    fields = {"cutoff_hz": (POSITIVE, True, None), "initial": (ONE_OF_INITIAL, False, "steady")}

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        cls.below_nyquist(cls.kind, spec["cutoff_hz"], step)
        b, a = lowpass_coefficients(spec["cutoff_hz"], step)
        check_stable(f"lowpass at {number_text(spec['cutoff_hz'])} Hz", a, step, "a higher cutoff_hz")
        return cls(b, a, spec.get("initial", "steady"))


class Butterworth(Filter):
    kind = "butterworth"
    fields = {"cutoff_hz": (POSITIVE, True, None),
              "order": (leaf(whole_in(1, MAX_BUTTERWORTH_ORDER),
                              f"a whole number from 1 to {MAX_BUTTERWORTH_ORDER}"), False, 2),
              "initial": (ONE_OF_INITIAL, False, "steady")}

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        cls.below_nyquist(cls.kind, spec["cutoff_hz"], step)
        order = spec.get("order", 2)
        b, a = scipy_signal().butter(order, spec["cutoff_hz"], fs=1.0 / step)
        check_stable(f"butterworth of order {order} at {number_text(spec['cutoff_hz'])} Hz", a, step,
                     "a lower order, or a cutoff_hz further from 0 Hz and from the Nyquist frequency")
        return cls(b, a, spec.get("initial", "steady"))


def lowpass_coefficients(cutoff_hz: float, step: float) -> tuple[np.ndarray, np.ndarray]:
    a = math.exp(-2.0 * math.pi * cutoff_hz * step)
    return np.array([1.0 - a]), np.array([1.0, -a])


def _schur_stable(a: np.ndarray) -> bool:
    """Whether every root of a[0] z^n + a[1] z^(n-1) + ... + a[n] (the poles of the filter with denominator a) lies
    strictly inside the unit circle: the Schur-Cohn step-down test, in exact rational arithmetic on the float
    coefficients the filter runs with (np.roots of a cluster of poles near z = 1 is off by far more than the margin
    that matters)."""
    poly = [Fraction(float(c)) for c in a]
    while len(poly) > 1:
        if poly[0] == 0:
            return False
        k = poly[-1] / poly[0]
        if abs(k) >= 1:
            return False
        poly = [(poly[i] - k * poly[-1 - i]) / (1 - k * k) for i in range(len(poly) - 1)]
    return True


def check_stable(description: str, a: np.ndarray, step: float, remedy: str) -> None:
    """Refuses an IIR filter whose discretized poles are not all strictly inside the unit circle."""
    if _schur_stable(a):
        return
    radius = float(np.max(np.abs(np.roots(a)))) if len(a) > 1 else 0.0
    pole = f"pole |z| = {radius:.4g}" if radius >= 1.0 else "a pole on or outside the unit circle"
    raise StageError(f"{description} with a {number_text(1.0 / step)} Hz sampling rate is unstable as designed "
                     f"({pole})", f"a filter whose poles lie strictly inside the unit circle: {remedy}")


class Delay(Stage):
    """Output x_(k-n); before n samples exist, the first sample."""

    kind, C_KIND = "delay", 6
    fields = {"samples": (leaf(whole_in(0, MAX_DELAY_SAMPLES),
                                f"a whole number of samples from 0 to {MAX_DELAY_SAMPLES}"), True, None)}

    def __init__(self, samples: int) -> None:
        self.samples = samples
        self.buffer: deque[float] = deque()

    @classmethod
    def make(cls, spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
        return cls(spec["samples"])

    def __call__(self, t: float, x: float) -> float:
        if self.samples == 0:
            return x
        if not self.buffer:
            self.buffer.extend([x] * self.samples)
        self.buffer.append(x)
        return self.buffer.popleft()

    def to_c(self, target: Any, array: Callable[[Any], int]) -> None:
        if self.buffer:
            raise NotInC("a delay stage that has samples already")
        target.size = self.samples
        target.data = array([0.0] * self.samples)


class NotInC(Exception):
    """A stage the C loop cannot take as it stands (the run takes the Python loop)."""


# every kind of stage, by the scenario's ``type``
STAGES: dict[str, type[Stage]] = {cls.kind: cls for cls in (SampleHold, Quantize, Noise, Bias, Gain, Saturate,
                                                             Lowpass, Butterworth, Delay)}


def stream(seed: int, signal: str, index: int) -> np.random.Generator:
    """An independent, reproducible random stream per (seed, signal, stage index)."""
    return np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(signal.encode()), index]))


def make_stage(spec: dict[str, Any], step: float, seed: int, signal: str, index: int) -> Stage:
    kind = STAGES.get(spec["type"])
    if kind is None:
        raise ValueError(f"unknown sensor stage {spec['type']!r}")
    return kind.make(spec, step, seed, signal, index)


class SensorChain:
    """The stages of one signal, applied in order to each sample."""

    def __init__(self, signal: str, specs: list[dict[str, Any]], step: float, seed: int) -> None:
        self.signal = signal
        self.stages = []
        for i, spec in enumerate(specs):
            try:
                self.stages.append(make_stage(spec, step, seed, signal, i))
            except StageError as exc:
                exc.index = i
                raise
        self.value = math.nan

    def __call__(self, t: float, x: float) -> float:
        for stage in self.stages:
            x = stage(t, x)
        self.value = x
        return x
