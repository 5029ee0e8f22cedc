"""A sweep's summary (`rl.experiments.sweep_summary`): quartiles per job and per swept value
from a sweep's records, a seed that never got there beyond every value, failed and missing
jobs named."""

import math

from rl.experiments import sweep_summary
from rl.experiments.registry import EXPERIMENTS
from rl.runners import sweep


def records_of(spec, times, failed=()):
    """Records as `rl.runners.sweep.load` gives them: job i's seeds took `times[i]`."""
    out = []
    for job, values in zip(spec.jobs(), times):
        ok = job.name not in failed
        out.append({"key": job.key, "status": "ok" if ok else "error",
                    "error": None if ok else "ValueError: no", "wall_s": 1.0,
                    "results": [{"seed": s, "time": t} for s, t in zip(job.seeds, values)]
                    if ok else []})
    return out


def test_a_job_s_quartiles_count_an_unstable_run_beyond_every_value(tmp_path):
    spec = sweep.Sweep(EXPERIMENTS["svi"], [0, 1, 2, 3], {"steps": 1000},
                       {"greedy_probability": [0.5, 0.85, 1.0]})
    records = records_of(spec, [[10, 20, 30, 40], [5, None, None, 7]])   # the third not run
    summary = sweep_summary.summarize(spec, records)
    first, second = (job["stats"]["time"] for job in summary["jobs"])
    assert first == (10.0, 20.0, 30.0, 1.0, 4)
    assert second[:2] == (5.0, 7.0) and math.isinf(second[2]) and second[3:] == (0.5, 4)
    assert summary["missing"] == ["greedy_probability=1.0"] and summary["failed"] == []
    values = [row["value"] for row in summary["parameters"]["greedy_probability"]]
    assert values == ["0.5", "0.85"]
    out = sweep_summary.write(summary, tmp_path)
    assert {"summary.md", "summary.csv"} <= {p.name for p in out.iterdir()}


def test_a_failed_job_is_named_with_its_error():
    spec = sweep.Sweep(EXPERIMENTS["svi"], [0], {"steps": 1000},
                       {"greedy_probability": [0.5, 0.85]})
    records = records_of(spec, [[3], [4]], failed=("greedy_probability=0.85",))
    summary = sweep_summary.summarize(spec, records)
    assert [job["name"] for job in summary["failed"]] == ["greedy_probability=0.85"]
    assert "ValueError: no" in sweep_summary.report(summary)
