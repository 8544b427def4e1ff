"""Ctrl-C noted, not raised where it lands (flutter.parallel._local.sigint_deferred).

The local cluster itself (workers deaf to Ctrl-C, killed on an interrupt) is tested on child
processes in tests/test_parallel.py.
"""

import signal
import threading

import pytest

from flutter.parallel._local import sigint_deferred


def test_a_ctrl_c_inside_is_raised_at_the_end_of_the_block(default_sigint):
    steps = []
    with pytest.raises(KeyboardInterrupt):
        with sigint_deferred():
            signal.raise_signal(signal.SIGINT)
            steps.append("after the signal")  # the block runs to its end
    assert steps == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_check_raises_where_the_caller_polls(default_sigint):
    polled = []
    with pytest.raises(KeyboardInterrupt):
        with sigint_deferred() as interrupt:
            for i in range(3):
                interrupt.check()
                polled.append(i)
                if i == 1:
                    signal.raise_signal(signal.SIGINT)
    assert polled == [0, 1]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_no_ctrl_c_no_interrupt(default_sigint):
    with sigint_deferred() as interrupt:
        interrupt.check()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_nested_block_shares_the_outer_count(default_sigint):
    with pytest.raises(KeyboardInterrupt):
        with sigint_deferred() as outer:
            with sigint_deferred() as inner:
                signal.raise_signal(signal.SIGINT)
            # the inner block ended without raising: the outer one decides where
            assert inner is outer
            with pytest.raises(KeyboardInterrupt):
                outer.check()
            raise KeyboardInterrupt


def test_an_ignored_sigint_or_another_handler_is_left_alone():
    hits = []
    for handler in (signal.SIG_IGN, lambda signum, frame: hits.append(signum)):
        previous = signal.signal(signal.SIGINT, handler)
        try:
            with sigint_deferred() as interrupt:
                assert signal.getsignal(signal.SIGINT) is handler
                signal.raise_signal(signal.SIGINT)
                interrupt.check()
        finally:
            signal.signal(signal.SIGINT, previous)
    assert hits == [signal.SIGINT]


def test_outside_the_main_thread_nothing_is_replaced(default_sigint):
    seen = []

    def body():
        with sigint_deferred() as interrupt:
            seen.append(signal.getsignal(signal.SIGINT))
            interrupt.check()

    t = threading.Thread(target=body)
    t.start()
    t.join()
    assert seen == [signal.default_int_handler]
