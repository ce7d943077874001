"""MeasurementNoise: a measured signal plus seeded, sampled-and-held white
Gaussian noise."""

import numpy as np
from pydrake.systems.framework import LeafSystem


class MeasurementNoise(LeafSystem):
    """y = u + z_k, z_k ~ N(0, diag(std^2)) drawn afresh every `period`
    seconds (k = floor(t / period)) and held in between.

    z_k is a pure function of (`seed`, `stream`, k), numpy's
    default_rng([seed, stream, k]): a run is reproducible whatever else the
    process simulated before, and two sources with different `stream`s are
    independent. Entries with std 0 pass through unchanged.

    Input port `signal` (size), output port `noisy_signal` (size).
    """

    def __init__(self, std, period: float, seed: int, stream: int):
        super().__init__()
        self._std = np.asarray(std, float)
        if self._std.ndim != 1 or not np.all(np.isfinite(self._std)) \
                or np.any(self._std < 0):
            raise ValueError(f"std must be a vector of finite values >= 0, got {std}")
        if not (np.isfinite(period) and period > 0):
            raise ValueError(f"period must be finite and > 0, got {period}")
        self._period, self._seed, self._stream = float(period), int(seed), int(stream)
        size = len(self._std)
        self.DeclareVectorInputPort("signal", size)
        self.DeclareVectorOutputPort("noisy_signal", size, self._calc_noisy_signal)

    def CalcNoise(self, time: float) -> np.ndarray:
        """z_k at `time` (the sample held over [k period, (k + 1) period))."""
        k = int(np.floor(time / self._period + 1e-9))
        rng = np.random.default_rng([self._seed, self._stream, k])
        return self._std * rng.standard_normal(len(self._std))

    def _calc_noisy_signal(self, context, output):
        output.SetFromVector(self.get_input_port().Eval(context)
                             + self.CalcNoise(context.get_time()))
