"""Features of a run: spectra, envelope analysis, characteristic lines, sidebands, statistics.

Everything is computed from the channels, the sampling rate and the machine's
characteristic frequencies, never from the label (see :mod:`.extract`).
"""
from .envelope import band_envelope, envelope_spectrum, fast_kurtogram
from .extract import (DEFAULT_QUANTITIES, FeatureConfig, extract_features, feature_names,
                      plan_features)
from .lines import channel_lines
from .report import features_report
from .sidebands import sideband_indicators
from .spectra import amplitude_spectrum, band_rms, measure_lines, power_spectral_density
from .statistics import time_statistics

__all__ = [
    "DEFAULT_QUANTITIES",
    "FeatureConfig",
    "extract_features",
    "feature_names",
    "plan_features",
    "features_report",
    "amplitude_spectrum",
    "power_spectral_density",
    "measure_lines",
    "band_rms",
    "band_envelope",
    "envelope_spectrum",
    "fast_kurtogram",
    "channel_lines",
    "sideband_indicators",
    "time_statistics",
]
