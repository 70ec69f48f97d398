"""Fixtures shared by several test modules."""

from sitl_helpers import sitl, transport  # noqa: F401  (the `python -m sitl serve` process fixture, over UDP and TCP)
