"""faultgen: labelled vibration datasets from a finite-element gear–bearing model."""
__version__ = "0.1.0"
