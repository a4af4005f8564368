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


def test_outputs_under_notebooks_do_not_change_the_inputs(tmp_path, monkeypatch):
    """A results cache or build folder written under notebooks/ (a relative TUKEN_CACHE_DIR seen
    from the kernels' working directory) is not an input, nor is a notebook's own file (its
    stripped content is keyed separately); a package file is."""
    import nbcache
    for d in ("tuken", "notebooks/_build/.tuken_cache", "notebooks/.ipynb_checkpoints"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "tuken" / "a.py").write_text("x = 1")
    (tmp_path / "notebooks" / "ch.ipynb").write_text("{}")
    monkeypatch.setattr(nbcache, "ROOT", tmp_path)
    h = nbcache._package_hash()
    (tmp_path / "notebooks" / "_build" / ".tuken_cache" / "t.json").write_text("{}")
    (tmp_path / "notebooks" / ".ipynb_checkpoints" / "ch-checkpoint.ipynb").write_text("{}")
    (tmp_path / "notebooks" / "ch.ipynb").write_text('{"cells": []}')
    assert nbcache._package_hash() == h
    (tmp_path / "tuken" / "a.py").write_text("x = 2")        # a changed package file is an input
    assert nbcache._package_hash() != h


def _nb(outputs=False):
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("x is {eval}`x_text` and {eval}`x_text` again"),
                nbformat.v4.new_code_cell("x = 1.25\nx")]
    if outputs:       # what a reader's Run All and Save add
        nb.cells[0].metadata["user_expressions"] = [{"expression": "x_text", "result": {"status": "ok"}}]
        nb.cells[1].outputs = [nbformat.v4.new_output("execute_result", {"text/plain": "1.25"},
                                                      execution_count=3)]
        nb.cells[1].execution_count = 3
        nb.metadata["widgets"] = {"state": {}}
    return nb


def test_saved_outputs_do_not_change_the_key():
    import nbcache

    assert nbcache.inputs_key(nbcache.stripped(_nb(True)), "p") == nbcache.inputs_key(_nb(), "p")
    assert nbcache.inputs_key(_nb(), "p") != nbcache.inputs_key(_nb(), "q")
    edited = _nb()
    edited.cells[0].source = "prose changed: {eval}`x_text`"      # prose is not an input
    assert nbcache.inputs_key(edited, "p") == nbcache.inputs_key(_nb(), "p")
    edited.cells[0].source = "x is {eval}`x`"          # a changed inline expression is an input
    assert nbcache.inputs_key(edited, "p") != nbcache.inputs_key(_nb(), "p")
    s = nbcache.stripped(_nb(True))
    assert not s.cells[1].outputs and s.cells[1].execution_count is None
    assert "user_expressions" not in s.cells[0].metadata and "widgets" not in s.metadata


def test_inline_expressions_are_evaluated_where_the_text_stands(tmp_path):
    """The executor evaluates a markdown cell's {eval} expressions when it reaches the cell: a
    name defined only below the text fails the execution, one defined above renders."""
    import nbcache
    import nbformat

    assert nbcache.inline_expressions("a {eval}`x` b {eval}`f(1)` c {eval}`x`") == ["x", "f(1)"]
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("x = format(1.25, '.1f')"),
                nbformat.v4.new_markdown_cell("x is {eval}`x`")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    results, err, _ = nbcache._run(nb, str(tmp_path))
    assert err is None, err
    assert results["x"]["data"]["text/plain"] == "'1.2'"
    assert nb.cells[1].metadata["user_expressions"][0]["result"]["status"] == "ok"
    nb.cells = nb.cells[::-1]
    results, err, _ = nbcache._run(nb, str(tmp_path))
    assert err is not None and "NameError" in str(err)
