"""What can go wrong talking to the vehicle, each failure with its process exit status."""

from __future__ import annotations

EXIT_OK = 0
EXIT_FAILED = 1  # the vehicle did not do what was asked (maneuver aborted, socket unusable)
EXIT_USAGE = 2  # argparse's status for bad flags
EXIT_NO_VEHICLE = 3
EXIT_REFUSED = 4
EXIT_TIMEOUT = 5


class GcsError(Exception):
    """A failure with a one-line message and the exit status that reports it."""

    exit_code = EXIT_FAILED


class NoVehicle(GcsError):
    exit_code = EXIT_NO_VEHICLE


class Refused(GcsError):
    """The vehicle (or the GCS, on its behalf) refused a command or a parameter value."""

    exit_code = EXIT_REFUSED


class WaitTimeout(GcsError):
    exit_code = EXIT_TIMEOUT


class BadValue(GcsError):
    """A value only the vehicle can validate (e.g. an INT32 parameter given 0.5)."""

    exit_code = EXIT_USAGE
