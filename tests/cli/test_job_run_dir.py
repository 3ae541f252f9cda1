"""Under ``ray job submit``, a staged job (``physlearn run``, ``experiment compare``, ``experiment figure-6.3``) warns
when its run directory is relative (it would lie in the job's working dir, which Ray deletes with its session) and
names its report by absolute path; outside a submitted job it says nothing of the kind."""

from __future__ import annotations

from pathlib import Path

import pytest
from ray._private.runtime_env.constants import RAY_JOB_CONFIG_JSON_ENV_VAR

from physlearn.cli.experiment import run_stoppable
from physlearn.config import load_config
from physlearn.experiments.config import CompareConfig
from physlearn.ray_session import SUBMITTED_JOB_ENV, in_submitted_job


def _report_of(config, progress, stop, log) -> Path:
    """Stands in for compare(): the report path a job returns, relative like the run directory."""
    return config.root / "report.md"


@pytest.mark.parametrize(("submitted", "run_dir", "warns"), [(True, "", True), (True, None, False), (False, "", False)])
def test_a_relative_run_dir_in_a_submitted_job_is_named(submitted, run_dir, warns, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    if submitted:
        monkeypatch.setenv(SUBMITTED_JOB_ENV, '{"runtime_env": {}, "metadata": {}}')
    else:
        monkeypatch.delenv(SUBMITTED_JOB_ENV, raising=False)
    assert in_submitted_job() == submitted
    config = load_config(CompareConfig, None, [f"run_dir={tmp_path / 'abs' if run_dir is None else run_dir}"])
    assert run_stoppable(_report_of, config, no_progress=True) == 0
    out, err = capsys.readouterr()
    assert ("warning: run directory runs/compare is relative" in err) == warns
    assert out.strip() == f"report: {(tmp_path / config.root / 'report.md').resolve()}"


def test_the_variable_is_the_one_rays_job_supervisor_sets():
    # a private constant of Ray's: if a Ray release renames it, this fails instead of the warning going silent
    assert SUBMITTED_JOB_ENV == RAY_JOB_CONFIG_JSON_ENV_VAR
