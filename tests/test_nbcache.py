"""The notebook executor's guard against a missed wake-up of the kernel client (tests/nbcache.py)."""
from __future__ import annotations

import asyncio
import time
from queue import Empty

import pytest
from nbcache import POLL_SLICE_S, _poll_in_slices


class _Socket:
    """A socket whose message has arrived but whose first poll sleeps through it (the hang)."""

    def __init__(self, ready_after_polls: int | None):
        self.polls = []
        self.ready_after = ready_after_polls

    async def poll(self, timeout_ms):
        self.polls.append(timeout_ms)
        ready = self.ready_after is not None and len(self.polls) > self.ready_after
        if not ready:
            await asyncio.sleep((timeout_ms or 0) / 1000)
        return ready


def _channel(socket):
    from jupyter_client.channels import AsyncZMQSocketChannel

    ch = AsyncZMQSocketChannel.__new__(AsyncZMQSocketChannel)
    ch.socket = socket

    async def _recv():
        return {"msg": "reply"}

    ch._recv = _recv
    return ch


def test_a_missed_wake_up_costs_one_slice_not_the_timeout():
    _poll_in_slices()
    sock = _Socket(ready_after_polls=1)
    t0 = time.monotonic()
    msg = asyncio.run(_channel(sock).get_msg(timeout=30))
    assert msg == {"msg": "reply"}
    assert time.monotonic() - t0 < 3 * POLL_SLICE_S + 1
    assert sock.polls[0] <= 1000 * POLL_SLICE_S


def test_the_timeout_still_raises_empty():
    _poll_in_slices()
    sock = _Socket(ready_after_polls=None)
    t0 = time.monotonic()
    with pytest.raises(Empty):
        asyncio.run(_channel(sock).get_msg(timeout=1.2))
    assert 1.1 < time.monotonic() - t0 < 5
    assert len(sock.polls) >= 3


def test_the_patch_is_applied_once():
    from jupyter_client.channels import AsyncZMQSocketChannel

    _poll_in_slices()
    first = AsyncZMQSocketChannel.get_msg
    _poll_in_slices()
    assert AsyncZMQSocketChannel.get_msg is first and first._sliced


def test_outputs_under_notebooks_do_not_make_the_cache_stale(tmp_path, monkeypatch):
    """A results cache or build folder written under notebooks/ (a relative TUKEN_CACHE_DIR seen
    from the kernels' working directory) is not an input: the executions stay current."""
    import os

    import nbcache
    for d in ("tuken", "notebooks/_build/.tuken_cache", "notebooks/.ipynb_checkpoints"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "tuken" / "a.py").write_text("")
    (tmp_path / "notebooks" / "ch.ipynb").write_text("{}")
    os.utime(tmp_path / "tuken" / "a.py", (1000, 1000))
    os.utime(tmp_path / "notebooks" / "ch.ipynb", (2000, 2000))
    monkeypatch.setattr(nbcache, "ROOT", tmp_path)
    assert nbcache._inputs_mtime() == 2000
    (tmp_path / "notebooks" / "_build" / ".tuken_cache" / "t.json").write_text("{}")
    (tmp_path / "notebooks" / ".ipynb_checkpoints" / "ch-checkpoint.ipynb").write_text("{}")
    assert nbcache._inputs_mtime() == 2000
    (tmp_path / "tuken" / "b.py").write_text("")         # a new package file is an input
    assert nbcache._inputs_mtime() > 2000
