"""Band-limited white noise on the measured slip velocity.

The paper's noise is "band-limited white noise" of a given power spectral density (PSD);
slipmj makes it concrete as zero-mean Gaussian samples, each held for a sample time
``Ts``, with variance ``PSD / Ts``, so that the process approximates white noise of that
PSD for dynamics slower than ``1/Ts``.

One realisation is drawn per seed and shared by every simulation of a sweep (common
random numbers): differences between gain pairs then come from the gains, not from
luck of the draw, and the 1-D model and MuJoCo see the same noise.
"""

from __future__ import annotations

import math

import numpy as np

from slipmj.errors import InputError


def sample_count(sample_time: float, duration: float) -> int:
    """Samples of one realisation covering ``[0, duration]`` s (what it holds in memory)."""
    return int(math.ceil(duration / sample_time + 1e-9)) + 1


class BandLimitedWhiteNoise:
    """Piecewise-constant Gaussian noise, m/s.

    Args:
      psd: power spectral density, (m/s)^2/Hz (0 gives silence).
      sample_time: hold time Ts of each sample, s.
      duration: time span to cover, s.
      seed: seed of NumPy's default generator.
    """

    def __init__(self, psd: float, sample_time: float, duration: float, seed: int = 0):
        if psd < 0 or sample_time <= 0 or duration < 0:
            raise InputError("noise: expected psd >= 0, sample_time > 0 s and duration >= 0 s")
        self.psd = float(psd)
        self.sample_time = float(sample_time)
        if psd == 0:  # silence is one zero held for ever: no memory for a tiny sample time
            self.samples = np.zeros(1)
            return
        count = sample_count(sample_time, duration)
        rng = np.random.default_rng(seed)
        self.samples = self.std * rng.standard_normal(count)

    @property
    def std(self) -> float:
        """Standard deviation of one sample, m/s."""
        return math.sqrt(self.psd / self.sample_time)

    def index(self, t):
        """Index of the sample held at time ``t`` (s); the sample k covers [k Ts, (k+1) Ts)."""
        k = np.floor(np.asarray(t, dtype=float) / self.sample_time + 1e-9).astype(int)
        return np.clip(k, 0, self.samples.shape[0] - 1)

    def __call__(self, t):
        """Noise value at time(s) ``t``, m/s."""
        return self.samples[self.index(t)]
