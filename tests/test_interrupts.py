"""deferred_interrupts holds SIGINT/SIGTERM for a section and delivers them after it; a
signal the CLI's handler took still ends the search when a library swallowed it."""

from __future__ import annotations

import contextlib
import os
import signal
import sys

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


def swallow(number):
    """Send ``number`` to this process and drop the exception, as trimesh's optional
    imports do (``except BaseException``)."""
    with contextlib.suppress(BaseException):
        signal.raise_signal(number)


def test_a_signal_a_library_swallowed_before_the_search_ends_the_cli(monkeypatch, tmp_path, capsys):
    from viewplan import entry, planner

    check_space = planner.check_space

    def check_then_swallow(*args, **kwargs):
        check_space(*args, **kwargs)
        swallow(signal.SIGTERM)

    monkeypatch.setattr(planner, "check_space", check_then_swallow)
    out = tmp_path / "out"
    status = entry.main(["demo", "--max-evals", "2000", "--quiet", "--out", str(out)])
    assert status == entry.EXIT_INTERRUPTED  # a 2,000-evaluation search would end 0
    assert capsys.readouterr().err == "viewplan: interrupted before any result\n"
    assert not out.exists()
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # handlers restored


def test_a_signal_a_library_swallowed_mid_search_gives_the_best_plan_so_far():
    from viewplan import entry, plan
    from viewplan.scene import demo_scene

    def callback(result):
        if result.nfev >= 40:
            swallow(signal.SIGINT)

    with entry._quiet_and_interruptible():
        result = plan(demo_scene(), method="random", max_evals=2000, seed=0, callback=callback)
        with pytest.raises(KeyboardInterrupt):  # the user asked to stop: later searches too
            plan(demo_scene(), method="random", max_evals=50, seed=0)
    assert result.stop == "interrupted"
    assert 40 <= result.evaluations < 2000
    after = plan(demo_scene(), method="random", max_evals=50, seed=0)
    assert after.evaluations == 50  # forgotten when the CLI's context ends


def signal_inside_numba(handler, number):
    """Run signal ``handler`` as if ``number`` came while a frame of a ``numba`` module ran
    (numba's ``_numba_unpickle``, called while a kernel's result is boxed)."""
    namespace = {"__name__": "numba.core.serialize", "handler": handler, "number": number}
    exec("import sys\ndef _numba_unpickle():\n    handler(number, sys._getframe())", namespace)
    namespace["_numba_unpickle"]()


def test_a_signal_inside_numba_is_remembered_and_raised_at_the_next_check():
    from viewplan.interrupts import forget_interrupts, interrupt, raise_if_interrupted

    forget_interrupts()
    try:
        raise_if_interrupted()  # nothing taken yet
        with pytest.raises(KeyboardInterrupt):
            interrupt(signal.SIGTERM, sys._getframe())  # in ordinary code: raises
        forget_interrupts()
        try:
            signal_inside_numba(interrupt, signal.SIGTERM)
        except KeyboardInterrupt:
            pytest.fail("the handler raised inside numba's code")
        with pytest.raises(KeyboardInterrupt):
            raise_if_interrupted()
    finally:
        forget_interrupts()


def errors_under_timer(rounds):
    """Run each ``(delay, work)`` of ``rounds`` with the CLI's handler on a timer firing
    after ``delay`` seconds, then the check :func:`raise_if_interrupted`; the reprs of
    the exceptions other than KeyboardInterrupt that came out."""
    from viewplan.interrupts import forget_interrupts, interrupt, raise_if_interrupted

    previous = signal.signal(signal.SIGALRM, interrupt)
    errors = []
    try:
        for delay, work in rounds:
            forget_interrupts()
            try:
                signal.setitimer(signal.ITIMER_REAL, delay)
                work()
                signal.setitimer(signal.ITIMER_REAL, 0)
                raise_if_interrupted()
            except KeyboardInterrupt:
                signal.setitimer(signal.ITIMER_REAL, 0)
            except Exception as error:  # what the tests look for
                signal.setitimer(signal.ITIMER_REAL, 0)
                errors.append(repr(error)[:200])
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        forget_interrupts()
    return errors


def test_signals_during_kernel_calls_never_surface_as_system_error():
    """A timer fires the CLI's handler during many calls of a kernel returning arrays;
    every exception that comes out is KeyboardInterrupt (from the handler, or from the
    check after a signal that landed inside numba's boxing), never SystemError."""
    import numba
    import numpy as np

    kernel = numba.njit(lambda n: (np.zeros(n), np.ones(n)))
    kernel(3)

    def calls():
        for _ in range(300):
            kernel(3)

    assert errors_under_timer((2e-5, calls) for _ in range(300)) == []


def test_signals_while_numba_compiles_never_surface_as_its_errors():
    """The handler fired by a timer while numba compiles new kernels (the first run on a
    machine): nothing but KeyboardInterrupt comes out (numba's type inference turned
    one raised inside it into TypingError on 2 of 6 such compilations)."""
    import numba
    import numpy as np

    source = (
        "def kernel(a):\n    s = 0.0\n    for k in range(a.size):\n"
        "        s += np.sin(a[k]) * {i}\n    return s, a * 2\n"
    )

    def compile_and_call(i):
        namespace = {"np": np}
        exec(source.format(i=i), namespace)
        kernel = numba.njit(namespace["kernel"])  # compiled at its first call
        return lambda: kernel(np.ones(3))

    rounds = ((0.05 + 0.03 * i, compile_and_call(i)) for i in range(6))
    assert errors_under_timer(rounds) == []
