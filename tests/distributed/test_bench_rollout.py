import json
from types import SimpleNamespace

from physlearn.bench import rollout


def test_bench_rollout_prints_table_and_ratio(ray_session, capsys):
    assert rollout.run(SimpleNamespace(seconds=0.5, seed=0)) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    result = json.loads(lines[-1])
    assert result["bench"] == "rollout"
    assert result["one_worker_frames_per_s"] > 0 and result["two_workers_frames_per_s"] > 0
    assert abs(result["ratio"] - result["two_workers_frames_per_s"] / result["one_worker_frames_per_s"]) < 0.01
    assert "env frames/s" in lines[0]
