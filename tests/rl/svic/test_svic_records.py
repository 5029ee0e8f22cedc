"""What SVIC reports (`rl.svic.records`): a trial's record as JSON and back, and the
per-seed summary of both judgements."""

import json
import math

from rl.svic.records import TrialRecord, summarize


def record(seed, trial, failed, balanced, greedy_balanced=False, greedy_steps=-1):
    return TrialRecord(seed, trial, 100 if balanced else 7, failed, balanced, 0.5 * trial,
                       0.1 * trial, greedy_steps, greedy_balanced,
                       math.nan if greedy_steps < 0 else 0.25, math.nan, 0)


def test_a_record_is_a_json_row_and_back():
    row = record(3, 2, True, False)
    data = json.loads(json.dumps(row.as_dict()))
    assert data["greedy_peak_speed"] is None and data["seed"] == 3
    back = TrialRecord.from_dict(data)
    assert back[:9] == row[:9] and math.isnan(back.greedy_peak_speed)


def test_summary_counts_failures_before_each_judgement_balanced():
    records = [record(0, 1, True, False, greedy_steps=5),
               record(1, 1, False, True, greedy_balanced=True, greedy_steps=100),
               record(0, 2, True, False, greedy_balanced=True, greedy_steps=100),
               record(0, 3, False, True)]
    zero, one, two = summarize(records, [0, 1, 2])
    assert zero == {"seed": 0, "trials": 3, "failures": 2, "balanced_trial": 3,
                    "peak_speed": 1.5, "final_position": 0.1 * 3, "greedy_failures": 1,
                    "greedy_balanced_trial": 2, "greedy_peak_speed": 0.25,
                    "greedy_final_position": records[2].greedy_final_position}
    assert one["failures"] == 0 and one["balanced_trial"] == 1
    assert one["greedy_balanced_trial"] == 1 and one["greedy_failures"] == 0
    assert two == {"seed": 2, "trials": 0, "failures": 0, "balanced_trial": None,
                   "peak_speed": None, "final_position": None, "greedy_failures": 0,
                   "greedy_balanced_trial": None, "greedy_peak_speed": None,
                   "greedy_final_position": None}
