"""Reading the daemon's ULog as a PX4 user would: pyulog's library, and its ``ulog_info`` / ``ulog2csv`` tools."""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
from pathlib import Path

from pyulog import ULog

import interop_helpers as ih

# What pyulog prints about a file it had trouble with (core.py, info.py): none of it may appear.
TROUBLE = re.compile(r"warning|error|corrupt|unknown|failed", re.IGNORECASE)


def ulogs(log_dir: Path) -> list[Path]:
    """The daemon's ULog files, in the order it numbered them."""
    return sorted(log_dir.glob("log_*.ulg"), key=lambda p: int(p.name.split("_")[1]))


def read(path: Path) -> ULog:
    u = ULog(str(path))
    assert not u.file_corruption, f"pyulog found {path} corrupt"
    return u


def run_tools(path: Path, out_dir: Path) -> tuple[str, list[Path]]:
    """``ulog_info`` and ``ulog2csv`` on ``path``: both exit 0 and print no trouble; (info's text, the CSVs)."""
    info = subprocess.run([str(ih.tool("ulog_info")), "-v", str(path)], capture_output=True, text=True,
                          timeout=120)
    assert info.returncode == 0, info.stderr
    assert not TROUBLE.search(info.stdout + info.stderr), info.stdout + info.stderr
    out_dir.mkdir(parents=True, exist_ok=True)
    csv = subprocess.run([str(ih.tool("ulog2csv")), "-o", str(out_dir), str(path)], capture_output=True, text=True,
                         timeout=120)
    assert csv.returncode == 0, csv.stderr
    assert not TROUBLE.search(csv.stdout + csv.stderr), csv.stdout + csv.stderr
    return info.stdout, sorted(out_dir.glob("*.csv"))


def check_every_ulog(root: Path) -> None:
    """Every ``*.ulg`` under ``root`` parses without corruption and without pyulog printing about it, as
    ``ulog_info`` and ``ulog2csv`` parse it (they print what the parse prints, and info a corruption)."""
    bad = []
    for path in sorted(root.rglob("*.ulg")):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            u = ULog(str(path))
        if u.file_corruption or TROUBLE.search(out.getvalue()):
            bad.append(f"{path}: corrupt {u.file_corruption}, printed {out.getvalue()[:200]!r}")
    assert not bad, "\n".join(bad)
