import os
import re
import signal
import threading
import time

import pytest

from holorender.core.progress import PassProgress, stop_after_pass


def wait_for(condition, seconds=2.0):
    """Python runs a signal handler at the next bytecode boundary; give it a moment."""
    end = time.monotonic() + seconds
    while not condition() and time.monotonic() < end:
        time.sleep(0.001)
    return condition()


def test_disabled_progress_prints_nothing(capsys):
    with PassProgress(64, 320, 240, enabled=False) as progress:
        for _ in range(4):
            progress.update(16)
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_auto_is_off_when_stderr_is_not_a_terminal(capsys):
    progress = PassProgress(8, 4, 4)  # capsys: stderr is not a tty
    assert progress.enabled is False
    with progress:
        progress.update(8)
    assert capsys.readouterr().err == ""


def test_enabled_progress_shows_spp_and_rate(capsys):
    with PassProgress(64, 1000, 1000, enabled=True, desc="palm") as progress:
        for _ in range(4):
            time.sleep(0.01)
            progress.update(16)
    captured = capsys.readouterr()
    assert captured.out == ""
    last = captured.err.strip().split("\r")[-1]
    assert last.startswith("palm: 100%")
    assert "64/64 spp" in last
    # 16 spp * 1e6 pixels in about 10 ms: on the order of a thousand M paths/s
    rate = float(re.search(r"([\d.]+) M paths/s", last).group(1))
    assert 10 < rate < 1700


def test_first_ctrl_c_sets_the_flag_and_raises_nothing(capfd):
    before = signal.getsignal(signal.SIGINT)
    with stop_after_pass() as stop:
        assert not stop.requested
        os.kill(os.getpid(), signal.SIGINT)
        assert wait_for(lambda: stop.requested)
    assert signal.getsignal(signal.SIGINT) is before
    assert "stopping after this pass" in capfd.readouterr().err


def test_second_ctrl_c_raises_keyboard_interrupt():
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        with stop_after_pass(notice=None) as stop:
            os.kill(os.getpid(), signal.SIGINT)
            assert wait_for(lambda: stop.requested)
            os.kill(os.getpid(), signal.SIGINT)
            wait_for(lambda: False)
    assert signal.getsignal(signal.SIGINT) is before


def test_previous_handler_is_restored_and_called_again():
    calls = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: calls.append(signum))
    try:
        with stop_after_pass(notice=None):
            pass
        os.kill(os.getpid(), signal.SIGINT)
        assert wait_for(lambda: calls == [signal.SIGINT])
    finally:
        signal.signal(signal.SIGINT, previous)


def test_ignored_sigint_stays_ignored():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with stop_after_pass(notice=None) as stop:
            assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
            assert not stop.requested
    finally:
        signal.signal(signal.SIGINT, previous)


def test_outside_the_main_thread_it_does_nothing():
    before = signal.getsignal(signal.SIGINT)
    result = {}

    def worker():
        try:
            with stop_after_pass() as stop:
                result["requested"] = stop.requested
                result["handler"] = signal.getsignal(signal.SIGINT)
        except Exception as e:  # a ValueError here would mean it tried to install a handler
            result["error"] = e

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert result == {"requested": False, "handler": before}
