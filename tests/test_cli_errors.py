"""Every command-line mistake exits 2 within a second, before any work starts, with one line
naming the flag, the value received and what is expected; checkpoints that are not ours say why;
`train` counts episodes as stated; `evaluate` prints a table; `gradcheck` reports per case."""

import json
import re
import time

import numpy as np
import pytest

from hrl_from_scratch.cli import main


def _png(p):
    path = p / "picture.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(100))
    return str(path)


def _text(p):
    path = p / "notes.txt"
    path.write_text("hello, this is not a checkpoint\n")
    return str(path)


def _folder_with_checkpoint(p):
    (p / "run").mkdir()
    np.savez(p / "run" / "checkpoint.npz", x=np.zeros(1))
    return str(p / "run")


def _a_file(p):
    (p / "file").write_text("x")
    return str(p / "file")


# (argv builder, words that must all be in the one-line message)
MISTAKES = {
    "schedule dash for colon": (lambda p: ["train", "--schedule", "6-16000", "--out", str(p)],
                                ["--schedule", "16000", "200", "'6:16000'"]),
    "schedule not a number": (lambda p: ["train", "--schedule", "6:many", "--out", str(p)],
                              ["--schedule", "6:many", "L[-M][:EPISODES]"]),
    "schedule unreachable phase": (lambda p: ["train", "--schedule", "6,6-15", "--out", str(p)],
                                   ["--schedule", "'6'", "never run"]),
    "schedule lengths reversed": (lambda p: ["train", "--schedule", "9-6", "--out", str(p)],
                                  ["--schedule", "9-6"]),
    "set bad string choice": (lambda p: ["train", "--set", "critic=duel", "--out", str(p)],
                              ["--set", "critic", "duel", "dueling"]),
    "set unknown key": (lambda p: ["train", "--set", "gama=0.9", "--out", str(p)],
                        ["--set", "gama", "gamma"]),
    "set number expected": (lambda p: ["train", "--set", "lr=fast", "--out", str(p)],
                            ["--set", "lr", "a number", "'fast'"]),
    "set bool expected": (lambda p: ["train", "--set", "peepholes=1", "--out", str(p)],
                          ["--set", "peepholes", "true or false"]),
    "set list expected": (lambda p: ["train", "--set", "hidden_sizes=8", "--out", str(p)],
                          ["--set", "hidden_sizes", "[8, 8]"]),
    "set without =": (lambda p: ["train", "--set", "entropy_coef", "--out", str(p)],
                      ["--set", "KEY=VALUE", "'entropy_coef'"]),
    "set out of range": (lambda p: ["train", "--set", "gamma=1.5", "--out", str(p)],
                         ["--set", "gamma", "1.5"]),
    "hidden not integers": (lambda p: ["train", "--hidden", "8,x", "--out", str(p)],
                            ["--hidden", "'8,x'", "'8,8'"]),
    "hidden zero": (lambda p: ["train", "--hidden", "8,0", "--out", str(p)],
                    ["--hidden", "'8,0'"]),
    "hidden two for lstm": (lambda p: ["train", "--arch", "lstm", "--hidden", "8,8", "--out",
                                       str(p)], ["--hidden", "'8,8'", "arch 'lstm'", "one width"]),
    "length above the maximum": (lambda p: ["train", "--length", "5000", "--out", str(p)],
                                 ["--length", "5000", "200"]),
    "max length above the maximum": (lambda p: ["train", "--max-length", "900", "--out",
                                                str(p)], ["--max-length", "900", "200"]),
    "episodes zero": (lambda p: ["train", "--episodes", "0", "--out", str(p)],
                      ["--episodes", "0"]),
    "agents too many": (lambda p: ["train", "--agents", "100000", "--out", str(p)],
                        ["--agents", "100000", "1024"]),
    "seed negative": (lambda p: ["train", "--seed", "-3", "--out", str(p)], ["--seed", "-3"]),
    "first episodes without max length": (lambda p: ["train", "--first-episodes", "100",
                                                     "--out", str(p)],
                                          ["--first-episodes", "--max-length"]),
    "out is a file": (lambda p: ["train", "--out", _a_file(p)], ["--out", "file"]),
    "out holds a checkpoint": (lambda p: ["train", "--out", _folder_with_checkpoint(p)],
                               ["--out", "checkpoint.npz", "--resume"]),
    "resume with nothing there": (lambda p: ["train", "--resume", "--out", str(p)],
                                  ["--resume", "checkpoint.npz"]),
    "evaluate a directory": (lambda p: ["evaluate", _folder_with_checkpoint(p)],
                             ["CHECKPOINT", "is a directory", "checkpoint.npz"]),
    "evaluate a png": (lambda p: ["evaluate", _png(p)],
                       ["CHECKPOINT", "picture.png", "not a checkpoint of this library",
                        "not a zip"]),
    "evaluate a text file": (lambda p: ["evaluate", _text(p)],
                             ["CHECKPOINT", "not a checkpoint of this library", "not a zip"]),
    "evaluate a foreign npz": (lambda p: ["evaluate", _folder_with_checkpoint(p)
                                          + "/checkpoint.npz"],
                               ["CHECKPOINT", "not a checkpoint of this library", "__format__"]),
    "evaluate episodes too many": (lambda p: ["evaluate", "x.npz", "--episodes", "10000000"],
                                   ["--episodes", "10000000", "100,000"]),
    "evaluate length too long": (lambda p: ["evaluate", "x.npz", "--length", "999"],
                                 ["--length", "999", "200"]),
    "demo seed negative": (lambda p: ["demo", "--seed", "-1", "--out", str(p)],
                           ["--seed", "-1"]),
    "gradcheck unknown case": (lambda p: ["gradcheck", "--case", "lstm_seq"],
                               ["--case", "lstm_seq", "lstm_sequence", "--list"]),
}


@pytest.mark.parametrize("case", list(MISTAKES))
def test_mistake_exits_2_at_once_naming_the_flag(case, tmp_path, capsys, no_work):
    argv, words = MISTAKES[case]
    argv = argv(tmp_path)
    t0 = time.perf_counter()
    code = main(argv)
    elapsed = time.perf_counter() - t0
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, (code, err)
    missing = [w for w in words if w not in err[0]]
    assert not missing, f"{missing} not in {err[0]!r}"
    assert "allow_pickle" not in err[0]
    assert elapsed < 1.0, f"{elapsed:.2f} s"


def test_gradcheck_unknown_case_does_not_list_every_case(capsys):
    main(["gradcheck", "--case", "lstm_seq"])
    assert capsys.readouterr().err.count(",") < 10


def test_set_bare_word_is_a_string_and_values_are_typed():
    from hrl_from_scratch.cli_checks import parse_set

    assert parse_set(["critic=dueling", "gamma=0.9", "num_agents=4", "peepholes=true",
                      "hidden_sizes=[3, 2]", 'gating="discrete"']) == {
        "critic": "dueling", "gamma": 0.9, "num_agents": 4, "peepholes": True,
        "hidden_sizes": (3, 2), "gating": "discrete"}


# ------------------------------------------------------------------------- checkpoints
def test_checkpoint_reasons(tmp_path):
    from hrl_from_scratch.core.io import CheckpointError, assign_params, load_checkpoint

    reasons = {_png(tmp_path): "not a zip", _text(tmp_path): "not a zip"}
    np.save(tmp_path / "one.npy", np.zeros(2))
    reasons[str(tmp_path / "one.npy")] = "single .npy array"
    np.savez(tmp_path / "evil.npz", __format__=np.array(1),
             payload=np.array([{"a": 1}], dtype=object))
    reasons[str(tmp_path / "evil.npz")] = "pickled"
    for path, reason in reasons.items():
        with pytest.raises(CheckpointError) as e:
            load_checkpoint(path)
        msg = str(e.value)
        assert "not a checkpoint of this library" in msg and reason in msg, msg
        assert "allow_pickle" not in msg
    with pytest.raises(CheckpointError, match="is a directory.*checkpoint.npz"):
        load_checkpoint(tmp_path)
    with pytest.raises(CheckpointError, match="another architecture"):
        assign_params({"W": np.zeros(3)}, {"U": np.zeros(3)})


# ------------------------------------------------------------------------- train counts
def test_train_rounds_up_to_whole_batches_and_reports_what_ran(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--length", "6", "--agents", "4", "--episodes", "10", "--hidden",
                 "2,2", "--out", str(out), "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "rounded up to 12" in text
    last = text.strip().splitlines()[-1]
    assert "12 episodes in this run" in last and "200" not in last
    n = int(re.search(r"last (\d+) episodes", last).group(1))
    assert 1 <= n <= 12
    assert main(["train", "--out", str(out), "--resume", "--episodes", "8"]) == 2
    assert "--episodes" in capsys.readouterr().err
    assert main(["train", "--out", str(out), "--resume", "--episodes", "14",
                 "--no-progress"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert "4 episodes in this run (16 in total)" in last


# ------------------------------------------------------------------------- evaluate
def test_evaluate_prints_a_short_rounded_table(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--length", "6", "--agents", "4", "--episodes", "4", "--hidden",
                 "2,2", "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()
    ck = str(out / "checkpoint.npz")
    assert main(["evaluate", ck, "--length", "6", "--episodes", "6"]) == 0
    text = capsys.readouterr().out
    assert "success rate" in text and "meaning" in text and "step cap" in text
    assert not re.search(r"\d\.\d{6,}", text), "unrounded numbers"
    assert "{" not in text
    assert main(["evaluate", ck, "--length", "6", "--episodes", "6", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert {"success_rate", "mean_steps", "boundary_alignment", "indicators"} <= set(report)


def test_evaluation_text_notes_the_cap_and_prints_new_per_layer_fields():
    from hrl_from_scratch.cli_tables import evaluation_text

    report = {"episodes": 10, "success_rate": 0.8, "mean_steps": 12.5,
              "mean_ratio_to_oracle": 1.2, "mean_oracle_steps": 10.0,
              "mean_ratio_to_scripted": None, "mean_scripted_steps": None,
              "boundary_alignment": [1.0, 0.25], "best_alignment_layer": 0,
              "indicators": [{"mean": 0.1, "frac_above_half": 0.05}] * 2,
              "pickup_prf": [{"precision": 0.9, "recall": 1.0, "f1": 0.947}, None],
              "length": 10, "seed": 1, "no_packet": False, "arch": "m3lstm"}
    text = evaluation_text(report, step_cap=40)
    assert "2 of 10 episodes" in text and "40" in text
    assert "pickup_prf.f1" in text and "0.947" in text and "layer 2" in text


# ------------------------------------------------------------------------- gradcheck
def test_gradcheck_runs_simple_to_complex_with_a_line_per_case(monkeypatch, capsys):
    from hrl_from_scratch.cases import load_all_cases
    from hrl_from_scratch.core import gradcheck

    names = load_all_cases()
    assert names[0] == "linear" and names[-1].startswith("agent_")
    assert names.index("lstm_cell") < names.index("m3lstm_soft_L2")

    def fake(name):
        err = 1e-3 if name == "rnn_cell" else 1e-9
        return [gradcheck.CheckResult(name, "W", err, 1e-7),
                gradcheck.CheckResult(name, "b", 1e-10, 1e-7)]

    monkeypatch.setattr(gradcheck, "run_case", fake)
    assert main(["gradcheck"]) == 1
    lines = capsys.readouterr().out.splitlines()
    case_lines = [ln for ln in lines if ln.startswith("[")]
    assert len(case_lines) == len(names) and "linear" in case_lines[0]
    assert all("worst relative error" in ln and "threshold 1e-07" in ln for ln in case_lines)
    assert sum("FAIL" in ln for ln in case_lines) == 1
    assert main(["gradcheck", "--case", "linear", "--verbose"]) == 0
    out = capsys.readouterr().out
    assert "1.00e-10" in out    # the row of b, shown only with --verbose
    assert main(["gradcheck", "--list"]) == 0
    assert capsys.readouterr().out.splitlines()[2].startswith("linear")
