"""Shared helpers of the icedem Python tests: the CLI to compare with, the example files, and
the digit-for-digit comparison of a Python result with the CLI's JSON."""

import json
import math
import os
import re
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("ICEDEM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
EXAMPLES = SOURCE / "examples"
CLI = os.environ.get("ICEDEM_CLI", str(SOURCE / "build" / "icedem"))

# Small samples: a 40 mm compression sample and a short beam (as the CLI tests use).
SMALL = {"compression.diameter_mm": 40}
SMALL_BOTH = ["compression.diameter_mm=40", "bending.diameter_mm=24", "bending.length_mm=300",
              "bending.span_mm=240", "bending.loading_speed_m_s=0.0125"]


def cli(*args, cwd=None):
    """Runs the icedem CLI: (exit status, stdout, stderr)."""
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def cli_message(stderr):
    """The message of a failed CLI call: its last stderr line without the "icedem: " prefix."""
    line = [l for l in stderr.splitlines() if l.startswith("icedem: ")][-1]
    return line[len("icedem: "):]


def same_as_json(value, expected):
    """value equals expected, the parsed JSON value: the CLI's JSON writes every double as its
    shortest round-trip decimal, so they agree to the last bit (null: non-finite or not
    applicable)."""
    if expected is None:
        return value is None or (isinstance(value, float) and not math.isfinite(value))
    if isinstance(expected, bool) or isinstance(expected, str):
        return value == expected
    if isinstance(expected, dict):
        return isinstance(value, dict) and all(same_as_json(value.get(k), v)
                                               for k, v in expected.items())
    if isinstance(expected, list):
        return len(value) == len(expected) and all(same_as_json(a, b)
                                                   for a, b in zip(value, expected))
    if isinstance(expected, int) and isinstance(value, int) and not isinstance(value, bool):
        return value == expected
    return float(value) == expected


def without_wall(text):
    """A text report (`icedem run`, `icedem calibrate`) without its wall times, which are not
    reproducible."""
    return re.sub(r"(wall|wall time|to tolerance|with the sensitivity) +[0-9.]+ s", "", text)


def assert_same_as_cli(result, cli_stdout, skip=("wall_s",)):
    """Every key of the CLI's JSON is in result with the same value to the CLI's last digit."""
    expected = json.loads(cli_stdout)
    for key, v in expected.items():
        if key in skip:
            continue
        assert key in result, key
        assert same_as_json(result[key], v), (key, result[key], v)
    return expected


@pytest.fixture
def examples():
    return EXAMPLES
