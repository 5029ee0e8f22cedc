"""rl.common.interrupts: SIGINT raised inside the guarded call, held outside it."""

import os
import signal
import threading

import pytest

from rl.common import interrupts


def interrupt():
    os.kill(os.getpid(), signal.SIGINT)


def test_an_interrupt_outside_the_call_is_held_until_the_check_or_the_next_call():
    ran = []
    with interrupts.only_inside(ran.append) as (call, check):
        interrupt()                         # held: nothing raised here
        with pytest.raises(KeyboardInterrupt):
            check()
        check()                             # raised once, then gone
        call(1)
        interrupt()
        with pytest.raises(KeyboardInterrupt):
            call(2)                         # raised before the call runs
    assert ran == [1]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_an_interrupt_inside_the_call_raises_there():
    def run():
        interrupt()
        raise AssertionError("the interrupt did not stop the call")

    with interrupts.only_inside(run) as (call, check):
        with pytest.raises(KeyboardInterrupt):
            call()
        check()                             # nothing held


def test_another_handler_or_thread_is_left_alone():
    def run():
        return "ran"

    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupts.only_inside(run) as (call, check):
            assert call is run and signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            check()
    finally:
        signal.signal(signal.SIGINT, previous)
    seen = []

    def in_a_thread():
        with interrupts.only_inside(run) as (call, _):
            seen.append(call is run)

    thread = threading.Thread(target=in_a_thread)
    thread.start()
    thread.join()
    assert seen == [True]


def test_held_delivers_an_interrupt_when_the_block_ends():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.held():
            interrupt()
            done.append("after the signal")
    assert done == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with interrupts.held():                 # nothing came: nothing raised
        pass


def test_held_blocks_nest_and_deliver_once_at_the_outermost():
    done = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts.held():
            with interrupts.held():
                interrupt()
            done.append("the inner block ended")
    assert done == ["the inner block ended"]


def test_held_gives_the_signal_to_the_handler_it_replaced():
    ran = []
    with interrupts.only_inside(ran.append) as (call, check):
        with interrupts.held():             # outside `call`: only_inside holds it
            interrupt()
        with pytest.raises(KeyboardInterrupt):
            check()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupts.held():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
