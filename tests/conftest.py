"""Fixtures shared by several test modules."""

from collections.abc import Iterator

import pytest

from sitl_helpers import sitl, transport  # noqa: F401  (the `python -m sitl serve` process fixture, over UDP and TCP)
from ulog_helpers import check_every_ulog


@pytest.fixture(scope="session", autouse=True)
def every_ulog_reads_cleanly(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """Once the session's tests are done: every ULog any of them made the daemon write reads with pyulog,
    without a word of trouble (what ``ulog_info`` and ``ulog2csv`` print comes from that parse)."""
    yield
    check_every_ulog(tmp_path_factory.getbasetemp())
