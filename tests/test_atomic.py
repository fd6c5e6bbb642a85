"""lognav.io.atomic: whole files or none, and blocks Ctrl-C cannot cut short."""

import os
import signal
import time

import pytest

from lognav.io.atomic import atomic_write_text, deferred_interrupt


def test_a_sigint_inside_the_block_is_raised_when_it_ends(tmp_path):
    before = signal.getsignal(signal.SIGINT)  # SIG_IGN where the runner was started in the background
    written = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_interrupt() as block:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler runs here; the block goes on
            atomic_write_text(tmp_path / "a.txt", "all of it")
            written.append(block.interrupted)
    assert written == [True] and (tmp_path / "a.txt").read_text() == "all of it"
    assert signal.getsignal(signal.SIGINT) is before, "the previous handler is back"


def test_a_block_without_sigint_raises_nothing():
    with deferred_interrupt() as block:
        pass
    assert not block.interrupted
