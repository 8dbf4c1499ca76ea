"""Shared fixtures: the repository's sample meshes, the graspd binary (GRASPD_BIN) and a
server started on loopback for the client tests.

GRASPD_BIN names a graspd binary (scripts/python-package passes target/ci/graspd). Without it
the tests that need one (the CLI comparison, the client) are skipped, unless
GRASPD_REQUIRE_BIN=1 (scripts/python-package sets it), when they fail instead.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Iterator

import pytest

REPO = Path(__file__).resolve().parents[2]
MESHES = REPO / "meshes"


def strip_timings(d):
    """``d`` without its wall-clock fields (``*_s`` and ``timing_s``), which differ per run."""
    if isinstance(d, dict):
        return {k: strip_timings(v) for k, v in d.items() if not (k.endswith("_s") or k == "timing_s")}
    if isinstance(d, list):
        return [strip_timings(x) for x in d]
    return d


@pytest.fixture(scope="session")
def pawn_path() -> Path:
    return MESHES / "pawn.obj"


@pytest.fixture(scope="session")
def box_path() -> Path:
    return MESHES / "box.stl"


@pytest.fixture(scope="session")
def graspd_bin() -> str:
    b = os.environ.get("GRASPD_BIN")
    if b and not os.path.isabs(b):
        b = str(REPO / b)
    if not b or not os.access(b, os.X_OK):
        msg = f"GRASPD_BIN is not an executable graspd binary ({b!r})"
        if os.environ.get("GRASPD_REQUIRE_BIN") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return b


@pytest.fixture(scope="session")
def server(graspd_bin: str) -> Iterator[str]:
    """A graspd server on free loopback ports with a temporary store (the sample meshes
    preloaded): its gRPC address. Stopped with SIGTERM at the end, which must succeed."""
    yield from _serve(graspd_bin, [])


API_KEY = "pytest-key-0123"


@pytest.fixture(scope="module")
def keyed_server(graspd_bin: str) -> Iterator[str]:
    """A server that demands ``Authorization: Bearer API_KEY`` (``--api-key``)."""
    yield from _serve(graspd_bin, ["--api-key", API_KEY])


def _serve(graspd_bin: str, extra: list) -> Iterator[str]:
    store = tempfile.mkdtemp(prefix="graspd-pytest-")
    out = open(os.path.join(store, "server.out"), "w+")
    err = open(os.path.join(store, "server.err"), "w+")
    proc = subprocess.Popen(
        [graspd_bin, "serve", "--grpc-addr", "127.0.0.1:0", "--http-addr", "127.0.0.1:0", "--store",
         os.path.join(store, "data"), "--preload", str(MESHES), *extra],
        stdout=out, stderr=err, cwd=str(REPO),
    )
    try:
        addr = None
        for _ in range(300):
            out.seek(0)
            m = re.search(r"graspd listening.*grpc=(\S+)", out.read())
            if m:
                addr = m.group(1)
                break
            if proc.poll() is not None:
                break
            time.sleep(0.1)
        if addr is None:
            err.seek(0)
            pytest.fail(f"the server did not start: {err.read()}")
        yield addr
    finally:
        proc.terminate()
        try:
            rc = proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            rc = proc.wait()
        out.close()
        err.close()
        shutil.rmtree(store, ignore_errors=True)
    assert rc == 0, f"graspd serve exited with {rc} on SIGTERM"
