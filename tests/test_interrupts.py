"""deferred_interrupts holds SIGINT/SIGTERM for a section and delivers them after it."""

from __future__ import annotations

import os
import signal

import pytest

from viewplan.interrupts import deferred_interrupts


def test_a_signal_inside_the_section_is_delivered_when_it_ends():
    steps = []
    # Python's default SIGINT handler raises KeyboardInterrupt once the section ends
    with pytest.raises(KeyboardInterrupt), deferred_interrupts():
        os.kill(os.getpid(), signal.SIGINT)
        steps.append("after the signal")  # the section runs to its end
    assert steps == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_the_previous_handlers_get_the_first_signal_held():
    seen = []
    previous = signal.signal(signal.SIGTERM, lambda number, frame: seen.append(number))
    try:
        with deferred_interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            os.kill(os.getpid(), signal.SIGTERM)
            assert seen == []
        assert seen == [signal.SIGTERM]  # delivered once, to the handler that was there
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_no_signal_no_effect():
    with deferred_interrupts():
        pass
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
