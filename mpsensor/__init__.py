"""mpsensor: mobile sensor networks that detect and intercept moving targets."""

__version__ = "0.1.0"
