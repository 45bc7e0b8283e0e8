"""Progress: drawn on a terminal only, never more than 10 times a second, ends at 100 %."""

from __future__ import annotations

import io

from dctval.core.progress import Progress


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_when_not_a_terminal() -> None:
    stream = io.StringIO()
    with Progress(10, "decode", stream=stream) as bar:
        for _ in range(10):
            bar.update()
    assert stream.getvalue() == ""
    assert bar.done == 10


def test_terminal_gets_a_bar_that_ends_at_100_percent_on_its_own_line() -> None:
    stream = FakeTerminal()
    with Progress(4, "simulate", stream=stream) as bar:
        for _ in range(4):
            bar.update()
    text = stream.getvalue()
    assert text.startswith("\rsimulate [")
    assert text.endswith("\n")
    last = text.rstrip("\n").split("\r")[-1]
    assert "#" * 30 in last and "100.0%" in last


def test_redraws_are_rate_limited() -> None:
    stream = FakeTerminal()
    bar = Progress(1_000_000, "read BLF", stream=stream)
    for _ in range(10_000):                         # far quicker than 0.1 s per update
        bar.update()
    draws = stream.getvalue().count("\r")
    assert 1 <= draws < 100
    assert not stream.getvalue().endswith("\n")   # not closed yet: no line break


def test_forced_off_on_a_terminal_and_zero_total() -> None:
    stream = FakeTerminal()
    with Progress(0, "report", stream=stream, enabled=False) as bar:
        bar.update()
    assert stream.getvalue() == ""
    zero = FakeTerminal()
    with Progress(0, "report", stream=zero) as bar:
        bar.update()
    assert "  0.0%" in zero.getvalue()              # no division by zero, no fake 100 %


def test_the_final_state_is_drawn_once() -> None:
    stream = FakeTerminal()
    with Progress(3, "study", stream=stream) as bar:
        for _ in range(3):
            bar.update()
    assert stream.getvalue().count("100.0%") == 1
