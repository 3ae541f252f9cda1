"""The CLI's bad-input contract checked in this process: ``main(argv)`` returns 2 and writes one line naming the
problem (a real process's whole stderr is checked by the few tests that start one)."""

from __future__ import annotations

from physlearn.cli.main import main


def one_line_exit_2(argv, capsys, *expected):
    """Run ``physlearn ARGV`` in this process: exit status 2, one stderr line holding each of ``expected``, no
    traceback; returns what it printed (``capsys.readouterr()``)."""
    capsys.readouterr()
    assert main([str(a) for a in argv]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    for text in expected:
        assert text in lines[0], lines[0]
    assert "Traceback" not in captured.err
    return captured
