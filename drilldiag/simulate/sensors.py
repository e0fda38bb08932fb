"""Sensor errors: fixed zero offsets, heavy-tailed white noise (Student t), a coloured AR(1) component,
quantisation, and optional spikes and dropouts (docs/simulator.md, "Sensors")."""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from drilldiag.simulate.scenario import NoiseSettings


def student_t(rng: np.random.Generator, n: int, dof: float) -> np.ndarray:
    """Unit-variance Student-t samples (ν > 2)."""
    return rng.standard_t(dof, n) * np.sqrt((dof - 2.0) / dof)


def coloured(rng: np.random.Generator, n: int, correlation_samples: float) -> np.ndarray:
    """Unit-variance stationary AR(1) with correlation time ``correlation_samples``."""
    phi = float(np.exp(-1.0 / max(correlation_samples, 1e-9)))
    e = rng.standard_normal(n)
    e[0] /= np.sqrt(1.0 - phi * phi)
    return lfilter([np.sqrt(1.0 - phi * phi)], [1.0, -phi], e)


def additive_error(
    rng: np.random.Generator,
    n: int,
    white: float,
    colour: float,
    offset: float,
    settings: NoiseSettings,
    sample_period_s: float,
) -> np.ndarray:
    """offset + white t + coloured, every magnitude multiplied by ``settings.scale``."""
    k = settings.scale
    if k == 0:
        return np.zeros(n)
    return k * (
        offset * rng.standard_normal()
        + white * student_t(rng, n, settings.tail_dof)
        + colour * coloured(rng, n, settings.correlation_time_s / sample_period_s)
    )


def quantise(x: np.ndarray, resolution: float) -> np.ndarray:
    return np.round(x / resolution) * resolution if resolution > 0 else x


def spikes_and_dropouts(
    rng: np.random.Generator,
    data: dict[str, np.ndarray],
    sigma: dict[str, float],
    settings: NoiseSettings,
    sample_period_s: float,
) -> None:
    """Add isolated spikes to random channels and blank all channels during dropouts (in place)."""
    n = len(next(iter(data.values())))
    hours = n * sample_period_s / 3600.0
    names = list(data)
    for _ in range(rng.poisson(settings.spikes_per_hour * hours) if settings.scale > 0 else 0):
        name = names[rng.integers(len(names))]
        data[name][rng.integers(n)] += rng.choice([-1.0, 1.0]) * settings.spike_size_sigma * sigma[name]
    width = max(1, round(settings.dropout_duration_s / sample_period_s))
    for _ in range(rng.poisson(settings.dropouts_per_hour * hours) if settings.scale > 0 else 0):
        start = int(rng.integers(n))
        for name in names:
            data[name][start : start + width] = np.nan
