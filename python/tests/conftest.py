"""Shared paths and helpers of the clumpdem Python tests."""

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SMOKE = ROOT / "assets" / "presets" / "smoke_repose.toml"
#: The smallest smoke pile whose angle the silhouettes and the 3D surface both measure.
SMOKE_SEEDS = 60


def cli_binary() -> Path:
    """The `clumpdem` command line: $CLUMPDEM_BIN, else the repository's debug or release build."""
    env = os.environ.get("CLUMPDEM_BIN")
    candidates = [Path(env)] if env else []
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    candidates += [target / "debug" / "clumpdem", target / "release" / "clumpdem"]
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(
        "the clumpdem command line is needed for the comparison: build it with "
        "`cargo build --bin clumpdem` or set CLUMPDEM_BIN"
    )


def cli(*args: str) -> subprocess.CompletedProcess:
    """Run the command line; its completed process (stdout, stderr as text)."""
    return subprocess.run([str(cli_binary()), *args], capture_output=True, text=True, cwd=ROOT)


def cli_json(*args: str) -> dict:
    """Run the command line and read its JSON output."""
    p = cli(*args)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)
