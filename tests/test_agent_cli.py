"""`hrl-from-scratch train / evaluate / demo`: bad arguments give one line and exit 2; a short
train writes a checkpoint that evaluate reads; the fast demo writes every figure."""

import json
import os

import pytest

from hrl_from_scratch.cli import main


@pytest.mark.parametrize("argv, word", [
    (["train", "--length", "3", "--out", "X"], "--length"),
    (["train", "--agents", "0", "--out", "X"], "--agents"),
    (["train", "--length", "6", "--max-length", "5", "--out", "X"], "--max-length"),
    (["evaluate", "missing.npz", "--length", "6"], "no such file"),
    (["evaluate", "missing.npz", "--length", "2"], "--length"),
])
def test_bad_arguments_print_one_line_and_exit_2(argv, word, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and word in err


def test_corrupt_checkpoint_exits_2(tmp_path, capsys):
    bad = tmp_path / "checkpoint.npz"
    bad.write_bytes(b"not a zip archive")
    assert main(["evaluate", str(bad), "--length", "6"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot read" in err


def test_non_integer_argument_is_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["train", "--length", "six", "--out", "X"])
    assert e.value.code == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_train_then_evaluate_json(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--length", "6", "--agents", "4", "--episodes", "8", "--seed", "1",
                 "--out", str(out), "--hidden", "4,4", "--no-progress"]) == 0
    assert main(["train", "--out", str(out), "--resume", "--episodes", "16",
                 "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["evaluate", str(out / "checkpoint.npz"), "--length", "6", "--episodes", "20",
                 "--seed", "5", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("success_rate", "mean_steps", "mean_ratio_to_oracle", "mean_ratio_to_scripted",
                "boundary_alignment", "indicators"):
        assert key in report
    assert len(report["indicators"]) == 2
    assert main(["evaluate", str(out / "checkpoint.npz"), "--length", "6", "--episodes", "5",
                 "--no-packet"]) == 0


def test_fast_demo_writes_figures(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--fast", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "Table 3" in text and "Table 5" in text and str(out) in text
    names = set(os.listdir(out))
    for fig in ("table3", "table5", "fig26_q_values", "fig27_indicators", "fig28_predictor",
                "fig29_discrete_indicators", "fig32_33_critic_error", "fig34_length_ratio",
                "fig35_length_ratio_transfer"):
        assert f"{fig}.png" in names, fig
    assert "checkpoint.npz" in names and "summary.json" in names
    assert "| all | 112 |" in text          # Table 5 on every packet-free start layout
    patrol = json.load(open(out / "summary.json"))["patrol"]
    assert patrol["layouts"] == 112 and 0 <= patrol["patrol"] <= 112


@pytest.mark.parametrize("extra, agents", [([], 32), (["--preset", "default"], 32),
                                           (["--preset", "dissertation"], 8),
                                           (["--agents", "4"], 4)])
def test_train_takes_the_presets_agent_count_unless_told(extra, agents, tmp_path, capsys):
    assert main(["train", "--length", "6", "--episodes", "1", "--out", str(tmp_path),
                 "--hidden", "2,2", "--no-progress", *extra]) == 0
    assert f"with {agents} agents" in capsys.readouterr().out


def test_train_reference_gives_the_same_run_within_rounding(tmp_path, capsys):
    """--reference trains through rnn/'s readable networks instead of fast/'s twins: the same
    run up to rounding (the twins agree with the references within 1e-12 per update)."""
    import numpy as np

    args = ["train", "--length", "6", "--agents", "4", "--episodes", "8", "--no-progress"]
    assert main(args + ["--out", str(tmp_path / "fast")]) == 0
    assert main(args + ["--out", str(tmp_path / "ref"), "--reference"]) == 0
    assert main(["train", "--out", str(tmp_path / "ref"), "--resume", "--episodes", "12",
                 "--no-progress", "--reference"]) == 0
    assert main(["train", "--out", str(tmp_path / "fast"), "--resume", "--episodes", "12",
                 "--no-progress"]) == 0
    capsys.readouterr()
    with np.load(tmp_path / "fast" / "checkpoint.npz") as a, \
            np.load(tmp_path / "ref" / "checkpoint.npz") as b:
        assert set(a.files) == set(b.files)
        for k in a.files:
            if a[k].dtype.kind == "f":
                scale = max(1.0, float(np.max(np.abs(a[k]), initial=0.0)))
                assert np.max(np.abs(a[k] - b[k]), initial=0.0) <= 1e-9 * scale, k
            else:
                assert np.array_equal(a[k], b[k]), k
