"""Reading a judge run's trials with a test's own reader, told each trial's true setup (``reader.truth``)."""

from __future__ import annotations

from physlearn.judge import run as judge_run


def read_with(monkeypatch, reader) -> None:
    """Make the judge's runs read every trial with ``reader``, setting ``reader.truth`` to the trial's setup first
    (readers that answer from the truth stand in for a learner whose answers the test knows)."""
    original = judge_run.read_trial

    def read(_, frames, truth, question, read_frames):
        reader.truth = truth
        return original(reader, frames, truth, question, read_frames)

    monkeypatch.setattr(judge_run, "read_trial", read)
