"""The machine a benchmark ran on, described the same way by every script here."""

from __future__ import annotations

import os
import platform
from typing import Any

import numpy as np


def cpu_model() -> str:
    """CPU model name from /proc/cpuinfo (Linux), else what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def machine_info() -> dict[str, Any]:
    """CPU, cores (logical and usable by this process), Python, numpy, platform and the
    1-minute load average (a loaded machine runs every benchmark slower)."""
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        usable = os.cpu_count()
    return {
        "cpu": cpu_model(),
        "logical_cores": os.cpu_count(),
        "usable_cores": usable,
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "platform": platform.platform(),
        "load_average": os.getloadavg()[0],
    }


def describe(info: dict[str, Any] | None = None) -> str:
    """One line: ``machine: CPU, N logical cores (M usable), Python, numpy, load average``."""
    info = machine_info() if info is None else info
    return (
        f"machine: {info['cpu']}, {info['logical_cores']} logical cores "
        f"({info['usable_cores']} usable), Python {info['python']}, numpy {info['numpy']}, "
        f"load average {info['load_average']:.1f}"
    )
