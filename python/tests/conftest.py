"""Shared fixtures: the radnav command line (the package is compared with its output)."""

from __future__ import annotations

import json
import math
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _find_cli() -> str:
    env = os.environ.get("RADNAV_BIN")
    if env:
        return env
    for p in (ROOT / "target" / "release" / "radnav", ROOT / "target" / "debug" / "radnav"):
        if p.is_file() and os.access(p, os.X_OK):
            return str(p)
    on_path = shutil.which("radnav")
    if on_path:
        return on_path
    # Build the command line (a dev build gives the same numbers, only slower).
    subprocess.run(["cargo", "build", "-q", "-p", "radnav-cli"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "radnav")


@pytest.fixture(scope="session")
def cli_bin() -> str:
    return _find_cli()


class Cli:
    def __init__(self, binary: str):
        self.binary = binary

    def run(self, args, stdin: str = "", check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run(
            [self.binary, *map(str, args)],
            input=stdin,
            capture_output=True,
            text=True,
            cwd=ROOT,
        )
        if check and p.returncode != 0:
            raise AssertionError(f"radnav {' '.join(map(str, args))} failed: {p.stderr}")
        return p

    def lines(self, args, inputs) -> list:
        """One JSON answer per input object (JSON lines in and out)."""
        text = "".join(json.dumps(x) + "\n" for x in inputs)
        p = self.run(args, text, check=False)
        return [json.loads(line) for line in p.stdout.splitlines()]

    def json(self, args) -> dict:
        """The compact JSON object on the last line of stdout (--json)."""
        p = self.run(args)
        return json.loads(p.stdout.splitlines()[-1])

    def error(self, args, stdin: str = "") -> str:
        """The message of a failing command (stderr 'radnav: error: MSG')."""
        p = self.run(args, stdin, check=False)
        assert p.returncode != 0, f"radnav {args} did not fail"
        line = p.stderr.strip().splitlines()[-1]
        prefix = "radnav: error: "
        assert line.startswith(prefix), line
        return line[len(prefix):]


@pytest.fixture(scope="session")
def cli(cli_bin) -> Cli:
    return Cli(cli_bin)


def same(a, b, rel=0.0, path="") -> None:
    """Deep equality of JSON-like values; numbers within `rel` (0: exactly); NaN == null."""
    if isinstance(b, dict):
        assert isinstance(a, dict), f"{path}: {a!r} is not a dict"
        for k in b:
            assert k in a, f"{path}: key {k!r} missing (have {sorted(a)})"
            same(a[k], b[k], rel, f"{path}.{k}")
        return
    if isinstance(b, list):
        a = list(a) if isinstance(a, (list, tuple, np.ndarray)) else a
        assert isinstance(a, list) and len(a) == len(b), f"{path}: {a!r} vs {b!r}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, rel, f"{path}[{i}]")
        return
    if b is None:
        assert a is None or (isinstance(a, float) and math.isnan(a)), f"{path}: {a!r} vs null"
        return
    if isinstance(b, bool) or isinstance(b, str):
        assert a == b, f"{path}: {a!r} vs {b!r}"
        return
    if isinstance(a, np.generic):
        a = a.item()
    assert isinstance(a, (int, float)) and not isinstance(a, bool), f"{path}: {a!r} vs {b!r}"
    if rel == 0.0:
        assert a == b, f"{path}: {a!r} vs {b!r}"
    else:
        assert abs(a - b) <= rel * max(abs(a), abs(b), 1e-300), f"{path}: {a!r} vs {b!r}"
