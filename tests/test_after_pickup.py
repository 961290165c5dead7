"""tools/after_pickup.py: the first move after the pick, per layout, and its linear read-out."""

import json

import numpy as np
from tool_module import load_tool


def test_probe_scores_a_separable_read_out_one_and_noise_about_a_half():
    probe = load_tool("after_pickup").probe_accuracy
    rng = np.random.default_rng(0)
    X = rng.normal(size=(400, 5))
    y = rng.random(400) < 0.2
    X[:, 2] += np.where(y, 3.0, -3.0)       # one feature tells the class, with a margin
    assert probe(X, y) == 1.0
    assert abs(probe(X, rng.random(400) < 0.5) - 0.5) < 0.1


def test_shipped_agent_report(tmp_path, capsys):
    out = tmp_path / "after.json"
    main = load_tool("after_pickup").main
    assert main(["pretrained:taxi_agent", "--episodes", "300", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    rows = report["behind_base"]
    assert rows and all(0.0 <= r["pi_right"] <= 1.0 and r["packet"] < r["base"] for r in rows)
    assert sum(r["episodes"] for r in rows) <= 300
    # what docs/experiments/after_pickup_and_patrol.md states: the features tell where the base
    # lies, the actor does not act on it, and one forced move right shortens those episodes
    assert report["probe_balanced_accuracy"] >= 0.95
    forced = report["forced_right"]
    assert forced["forced_delivered"] == 1.0 and forced["forced_steps"] < forced["greedy_steps"]
    assert "pi(right)" in capsys.readouterr().out
