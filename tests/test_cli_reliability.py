"""The command line under its toughest use: a second writer on a run folder, bad configs from
`--set` or from a checkpoint, non-finite weights, a full disk or an unwritable folder at save
time, files left by a killed write, Ctrl-C, a closed stdout, the shipped models, odd files.
Each mistake exits 2 with one line; each failure at save time exits 1 with one line; nothing
prints a traceback."""

import errno
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from hrl_from_scratch.cli import main
from hrl_from_scratch.core.io import load_checkpoint

TINY = ["--length", "6", "--agents", "4", "--hidden", "2,2", "--no-progress"]
ENV = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}




def _cli(*argv):
    return [sys.executable, "-m", "hrl_from_scratch", *argv]


def _one_line(capsys, code, want_code=2):
    err = capsys.readouterr().err.strip().splitlines()
    assert code == want_code and len(err) == 1, (code, err)
    assert "Traceback" not in err[0]
    return err[0]


def _trained(tmp_path, episodes=8, name="run"):
    out = tmp_path / name
    assert main(["train", *TINY, "--episodes", str(episodes), "--out", str(out)]) == 0
    return out


def _rewrite(path, change):
    """Rewrite a checkpoint's arrays through change(dict of arrays) (not atomically: a test)."""
    with np.load(path) as f:
        arrays = {k: f[k] for k in f.files}
    change(arrays)
    np.savez(path, **arrays)


def _same_checkpoints(a, b):
    ka, kb = load_checkpoint(a), load_checkpoint(b)
    for part in ("params", "optim", "extra"):
        x, y = getattr(ka, part), getattr(kb, part)
        assert set(x) == set(y), part
        for k in x:
            assert np.array_equal(x[k], y[k], equal_nan=x[k].dtype.kind == "f"), (part, k)
    assert ka.rng_state == kb.rng_state


# ------------------------------------------------------------------ a second writer
def test_a_second_writer_exits_2_at_once_naming_the_folder_and_the_holder(tmp_path):
    out = tmp_path / "run"
    first = subprocess.Popen(_cli("train", *TINY, "--episodes", "10000000", "--out", str(out)),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        assert "training" in first.stdout.readline()
        t0 = time.perf_counter()
        second = subprocess.run(_cli("train", *TINY, "--episodes", "8", "--out", str(out)),
                                capture_output=True, text=True, env=ENV, timeout=30)
        err = second.stderr.strip().splitlines()
        assert second.returncode == 2 and len(err) == 1, (second.returncode, err)
        assert str(out) in err[0] and f"process {first.pid}" in err[0]
        assert time.perf_counter() - t0 < 10     # the interpreter's start-up included
        resume = subprocess.run(_cli("train", "--resume", "--episodes", "99", "--out", str(out)),
                                capture_output=True, text=True, env=ENV, timeout=30)
        assert resume.returncode == 2 and f"process {first.pid}" in resume.stderr
    finally:
        first.kill()
        first.wait()


def test_a_locked_folder_is_refused_within_a_second(tmp_path, capsys):
    from hrl_from_scratch.core.lock import RunLock

    with RunLock(tmp_path / "run"):
        t0 = time.perf_counter()
        line = _one_line(capsys, main(["train", *TINY, "--episodes", "8", "--out",
                                       str(tmp_path / "run")]))
        assert time.perf_counter() - t0 < 1.0
    assert f"process {os.getpid()}" in line and str(tmp_path / "run") in line
    assert not (tmp_path / "run" / ".lock").exists()


def test_a_lock_left_by_a_dead_process_is_taken_over(tmp_path, capsys):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    out = tmp_path / "run"
    out.mkdir()
    (out / ".lock").write_text(f"{dead.pid}\n")
    assert main(["train", *TINY, "--episodes", "4", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"process {dead.pid}, which is no longer running" in text
    assert not (out / ".lock").exists()


# ------------------------------------------------------------------ mistakes: one line, exit 2
SET_MISTAKES = ["checkpoint_every=0", "eps_decay_episodes=0", "replay_decay_episodes=0",
                "hidden_sizes=[]", "step_penalty=1e308", "z_penalty=NaN", "z_penalty=-1",
                "num_agents=1000000", "hidden_sizes=[100000,100000]",
                "max_steps_factor=1000000", "gamma=NaN", "lr=0", "target_every=-1",
                "history_every=0", "top_indicator=false"]


@pytest.mark.parametrize("item", SET_MISTAKES)
def test_set_mistakes_exit_2_at_once_with_one_line(item, tmp_path, capsys, no_work):
    t0 = time.perf_counter()
    code = main(["train", "--set", item, "--out", str(tmp_path / "run")])
    line = _one_line(capsys, code)
    assert time.perf_counter() - t0 < 1.0
    assert "--set" in line and item.split("=")[0] in line
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("argv, words", [
    (["--schedule", ""], ["--schedule", "''"]),
    (["--out", ""], ["--out", "''"]),
    (["--hidden", "0"], ["--hidden", "'0'"]),
    (["--agents", "0"], ["--agents", "0"]),
    (["--arch", "lstm", "--hidden", "8,8"], ["--hidden", "one width"])])
def test_flag_mistakes_exit_2(argv, words, tmp_path, capsys, no_work):
    argv = argv if "--out" in argv else [*argv, "--out", str(tmp_path / "run")]
    line = _one_line(capsys, main(["train", *argv]))
    assert all(w in line for w in words), line


def test_resume_refuses_the_flags_it_cannot_apply(tmp_path, capsys):
    out = _trained(tmp_path)
    argv = ["train", "--resume", "--out", str(out), "--episodes", "20", "--seed", "3",
            "--agents", "8", "--set", "lr=0.1", "--schedule", "6:4,6-9", "--preset",
            "dissertation", "--hidden", "3,3", "--arch", "lstm"]
    line = _one_line(capsys, main(argv))
    for flag in ("--seed", "--agents", "--set", "--schedule", "--preset", "--hidden", "--arch"):
        assert flag in line
    assert main(["train", "--resume", "--out", str(out), "--episodes", "12",
                 "--no-progress"]) == 0


def test_a_checkpoint_with_a_bad_config_is_refused_on_resume(tmp_path, capsys):
    out = _trained(tmp_path)
    ck = out / "checkpoint.npz"

    def zero_interval(arrays):
        meta = json.loads(str(arrays["__config__"]))
        meta["agent_config"]["checkpoint_every"] = 0
        arrays["__config__"] = np.array(json.dumps(meta))

    _rewrite(ck, zero_interval)
    line = _one_line(capsys, main(["train", "--resume", "--out", str(out), "--episodes", "40"]))
    assert "--resume" in line and "checkpoint_every" in line and str(ck) in line


# ------------------------------------------------------------------ memory
@pytest.mark.parametrize("argv", [
    ["--hidden", "512,512", "--agents", "1024", "--length", "200"],
    ["--set", "num_agents=1000", "--set", "hidden_sizes=[512,512]", "--length", "200"],
    ["--hidden", "2,2", "--agents", "4", "--max-memory", "1M"]])
def test_train_above_the_limit_exits_2_at_once_with_the_estimate(argv, tmp_path, capsys,
                                                                 no_work):
    t0 = time.perf_counter()
    assert main(["train", "--out", str(tmp_path / "run"), *argv]) == 2
    assert time.perf_counter() - t0 < 1.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "memory" in err[0] and "iB" in err[0], err
    assert not (tmp_path / "run").exists()


def test_evaluate_above_the_limit_exits_2(capsys, no_work):
    assert main(["evaluate", "taxi_agent", "--episodes", "100000", "--length", "200",
                 "--max-memory", "1G"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "evaluating 100000 episodes" in err[0], err


def test_max_memory_is_checked(tmp_path, capsys, no_work):
    for bad in ("lots", "0", "-5G", "nan", "10Q"):
        assert main(["train", "--out", str(tmp_path), f"--max-memory={bad}"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--max-memory" in err[0] and repr(bad) in err[0]


# ------------------------------------------------------------------ non-finite weights
def test_a_checkpoint_with_a_nan_weight_is_refused_naming_the_file(tmp_path, capsys):
    out = _trained(tmp_path)
    ck = out / "checkpoint.npz"

    def poison(arrays):
        key = sorted(k for k in arrays if k.startswith("params/agent/"))[0]
        arrays[key] = arrays[key].copy()
        arrays[key].flat[0] = np.nan

    _rewrite(ck, poison)
    before = ck.read_bytes()
    line = _one_line(capsys, main(["evaluate", str(ck), "--length", "6", "--episodes", "4"]))
    assert str(ck) in line and "non-finite" in line and "params/agent/" in line
    line = _one_line(capsys, main(["train", "--resume", "--out", str(out), "--episodes", "40"]))
    assert str(ck) in line and "non-finite" in line
    assert ck.read_bytes() == before


# ------------------------------------------------------------------ failures at save time
@pytest.mark.parametrize("failure", ["full disk", "no permission"])
def test_a_failed_save_exits_1_in_one_line_and_keeps_the_old_checkpoint(failure, tmp_path,
                                                                        capsys, monkeypatch):
    out = _trained(tmp_path)
    ck = out / "checkpoint.npz"
    before = ck.read_bytes()
    capsys.readouterr()
    if failure == "full disk":
        def full(f, **arrays):
            f.write(b"PK\x03\x04 a few bytes")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        monkeypatch.setattr(np, "savez", full)
        reason = "No space left on device"
    else:                                  # what mkstemp meets in a read-only folder
        def refuse(*args, **kwargs):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
        monkeypatch.setattr("tempfile.mkstemp", refuse)
        reason = "Permission denied"
    code = main(["train", "--resume", "--out", str(out), "--episodes", "12", "--no-progress"])
    line = _one_line(capsys, code, want_code=1)
    assert str(ck) in line and reason in line and "unchanged" in line
    assert ck.read_bytes() == before
    assert not [f for f in os.listdir(out) if f.startswith(".tmp-")]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_at_save_time(tmp_path, capsys):
    out = _trained(tmp_path)
    before = (out / "checkpoint.npz").read_bytes()
    capsys.readouterr()
    os.chmod(out, 0o555)
    try:
        code = main(["train", "--resume", "--out", str(out), "--episodes", "12"])
    finally:
        os.chmod(out, 0o755)
    assert code in (1, 2) and "Permission denied" in capsys.readouterr().err
    assert (out / "checkpoint.npz").read_bytes() == before


def test_temporary_files_of_a_killed_write_are_removed_at_the_next_start(tmp_path, capsys):
    out = _trained(tmp_path)
    for k in range(3):
        (out / f".tmp-killed{k}").write_bytes(b"half a checkpoint")
    assert main(["train", "--resume", "--out", str(out), "--episodes", "12",
                 "--no-progress"]) == 0
    assert "removed 3 temporary file(s)" in capsys.readouterr().out
    assert not [f for f in os.listdir(out) if f.startswith(".tmp-")]


def test_checkpoints_get_the_mode_the_umask_gives(tmp_path):
    old = os.umask(0o027)
    try:
        out = _trained(tmp_path)
    finally:
        os.umask(old)
    assert os.stat(out / "checkpoint.npz").st_mode & 0o777 == 0o640


# ------------------------------------------------------------------ Ctrl-C and a closed stdout
def test_ctrl_c_saves_at_the_interrupt_and_resume_continues_bit_identically(tmp_path):
    out = tmp_path / "run"
    run = subprocess.Popen(_cli("train", *TINY, "--episodes", "10000000", "--out", str(out)),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    assert "training" in run.stdout.readline()
    time.sleep(1.5)
    run.send_signal(signal.SIGINT)
    stdout, stderr = run.communicate(timeout=60)
    assert run.returncode == 130, (stdout, stderr)
    assert "Traceback" not in stderr and stderr.strip() == ""
    last = stdout.strip().splitlines()[-1]
    assert "interrupted" in last and str(out / "checkpoint.npz") in last and "--resume" in last
    done = int(load_checkpoint(out / "checkpoint.npz").extra["episodes"])
    assert done % 4 == 0 and done > 0
    total = str(done + 8)
    assert main(["train", "--resume", "--out", str(out), "--episodes", total,
                 "--no-progress"]) == 0
    assert main(["train", *TINY, "--episodes", total, "--out", str(tmp_path / "whole")]) == 0
    _same_checkpoints(out / "checkpoint.npz", tmp_path / "whole" / "checkpoint.npz")


def test_a_closed_stdout_ends_quietly():
    run = subprocess.Popen(_cli("evaluate", "taxi_agent", "--length", "6", "--episodes", "4"),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=ENV)
    run.stdout.close()                      # the reader is gone before anything is written
    _, stderr = run.communicate(timeout=120)
    assert b"Traceback" not in stderr and b"Error" not in stderr, stderr
    assert run.returncode == 141


# ------------------------------------------------------------------ the shipped models
def test_evaluate_a_shipped_model_by_name_and_by_file(capsys):
    assert main(["evaluate", "taxi_agent", "--length", "10", "--episodes", "20",
                 "--json"]) == 0
    by_name = json.loads(capsys.readouterr().out)
    from hrl_from_scratch.pretrained import store

    path = store.paths("taxi_agent")[0]
    assert main(["evaluate", path, "--length", "10", "--episodes", "20", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == by_name
    assert by_name["success_rate"] == 1.0
    line = _one_line(capsys, main(["evaluate", "crbm_stack"]))
    assert "not a taxi agent" in line and "taxi_agent" in line


def test_a_shipped_model_copied_into_a_run_folder_is_named_as_one_on_resume(tmp_path, capsys):
    import shutil

    from hrl_from_scratch.pretrained import store

    (tmp_path / "run").mkdir()
    shutil.copy(store.paths("taxi_agent")[0], tmp_path / "run" / "checkpoint.npz")
    line = _one_line(capsys, main(["train", "--resume", "--out", str(tmp_path / "run"),
                                   "--episodes", "10000000"]))
    assert "shipped model" in line and "evaluated but not resumed" in line
    assert "not of a taxi" not in line


def test_pretrained_lists_the_shipped_models_with_their_stated_numbers(capsys):
    assert main(["pretrained"]) == 0
    out = capsys.readouterr().out
    from hrl_from_scratch.pretrained import info, names

    assert all(n in out for n in names())
    stated = info("taxi_agent")["stated"]["steps_ratio_L10"][1]
    assert f"steps_ratio_L10 ~ {stated}" in out


# ------------------------------------------------------------------ odd files and names
def test_a_symlink_loop_and_a_fifo_are_named_as_such(tmp_path, capsys):
    loop = tmp_path / "loop.npz"
    os.symlink(loop, loop)
    line = _one_line(capsys, main(["evaluate", str(loop)]))
    assert "symbolic link loop" in line
    fifo = tmp_path / "pipe.npz"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    line = _one_line(capsys, main(["evaluate", str(fifo)]))
    assert "FIFO" in line and time.perf_counter() - t0 < 1.0
    line = _one_line(capsys, main(["evaluate", str(tmp_path / "nothing.npz")]))
    assert "no such file" in line and "taxi_agent" in line


def test_gradcheck_suggests_close_names(capsys):
    line = _one_line(capsys, main(["gradcheck", "--case", "lstmm"]))
    assert "lstm_cell" in line and "no name is close" not in line


def test_evaluate_agent_caps_its_episodes():
    from hrl_from_scratch.agents.evaluate import MAX_EPISODES, evaluate_agent
    from hrl_from_scratch.pretrained import load

    tr = load("taxi_agent").model
    with pytest.raises(ValueError, match="episodes"):
        evaluate_agent(tr.agent, tr.predictor, tr.config, 10, MAX_EPISODES + 1)
