"""Shared fixtures of the Python suite: where the real data, the tools and the C++ reference
programs are (ctest sets the environment: tests/python/CMakeLists.txt)."""

import os
import pathlib
import subprocess

import pytest


def _env_dir(name):
    value = os.environ.get(name, "")
    return pathlib.Path(value) if value else None


@pytest.fixture(scope="session")
def data_dir():
    """The shared real data (../shared/data); tests that need it skip when it is absent."""
    path = _env_dir("OFFROAD_DATA_DIR")
    if path is None or not path.is_dir():
        pytest.skip("OFFROAD_DATA_DIR is not set or absent: the real data is not here")
    return path


@pytest.fixture(scope="session")
def bin_dir():
    """build/bin: the command-line tools (offroad_scan2map, ...)."""
    path = _env_dir("OFFROAD_BIN_DIR")
    if path is None:
        pytest.fail("OFFROAD_BIN_DIR is not set: run the suite through ctest")
    return path


@pytest.fixture(scope="session")
def run_reference():
    """Runs C++ reference program `offroad_pyref_<part>` with arguments; returns its stdout.
    A failure of the program fails the test with its stderr."""
    ref_dir = _env_dir("OFFROAD_PYREF_DIR")
    if ref_dir is None:
        pytest.fail("OFFROAD_PYREF_DIR is not set: run the suite through ctest")

    def run(part, *args):
        exe = ref_dir / f"offroad_pyref_{part}"
        done = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
        if done.returncode != 0:
            pytest.fail(f"{exe.name} {' '.join(map(str, args))} failed ({done.returncode}): {done.stderr}")
        return done.stdout

    return run
