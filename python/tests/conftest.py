"""Shared helpers: the `grains` binary the tests compare with (GRAINS_BIN, else the repository's
target/release/grains: build it with `cargo build --release -p grains-cli`), and small runs."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def grains_bin() -> Path:
    path = Path(os.environ.get("GRAINS_BIN", REPO / "target" / "release" / "grains"))
    if not path.is_file():
        pytest.fail("no grains binary at %s: build it (cargo build --release -p grains-cli) or "
                    "set GRAINS_BIN" % path)
    return path


@pytest.fixture
def cli(grains_bin):
    """Runs `grains ARGS...`; returns stdout; fails the test with stderr if it fails."""

    def run(*args, ok=True):
        p = subprocess.run([str(grains_bin), *map(str, args)], capture_output=True, text=True)
        if ok and p.returncode != 0:
            pytest.fail("grains %s: exit %d: %s" % (" ".join(map(str, args)), p.returncode,
                                                    p.stderr))
        return p if not ok else p.stdout

    return run


def printed_digest(stdout: str) -> str:
    """The `digest HEX` line `grains run` and `grains resume` print."""
    lines = [ln for ln in stdout.splitlines() if ln.startswith("digest ")]
    assert len(lines) == 1, stdout
    return lines[0].split()[1]


def python(*args) -> subprocess.CompletedProcess:
    """This interpreter (the one the package is installed in) on ARGS."""
    return subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True)
