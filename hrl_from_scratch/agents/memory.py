"""The memory a training or evaluation run needs, estimated from its config before anything is
allocated, and the memory the machine has.

    peak = 8 bytes x T_max x B x (floats kept per step and track) + the store + a fixed base

T_max = max_steps_factor x the longest track + 1 steps, B tracks. What is kept per step and
track (float64, booleans and integers counted as 8 bytes):
  - the rollout's records (agents/rollout.py): inputs, features, indicators, pi, rewards,
    actions, flags and the oracle's state;
  - each M3LSTM layer of width H, with Ha units above and Hb below (rnn/m3lstm_sequence.py):
    the forward record (H + Ha + Hb inputs of the recurrent product, 4H + 1 gate columns, 3H
    memories and products, 3 indicator values) and the BPTT arrays (6H gate factors, 4H
    indicator products, 4H + 1 gradients of the gate columns, 2H scratch);
    the flat LSTM layer keeps x and 10H per step (its step caches and states);
  - the losses' (T, B, 4) arrays and the heads' features and their gradients (4F);
  - the predictor (the same base, 8 inputs, forward and BPTT) and, with a target network, one
    more forward record.
The trajectory store keeps at most one action sequence per initial state (2L + 1 layouts per
track length L). The base (BASE_BYTES) stands for the interpreter, NumPy and the weights.
tests/test_memory.py holds the estimate (without the base) to 0.9-2.5 times the peak that
tracemalloc traces.
"""

import os

BASE_BYTES = 200 * 2**20
EVAL_BATCH = 250          # agents/evaluate.greedy_traces runs episodes in chunks of this size
LIMIT_SHARE = 0.8         # default limit: this share of the memory the machine has available


def _m3lstm_floats(input_size, sizes, backward=True):
    total = input_size
    for k, H in enumerate(sizes):
        Ha = sizes[k + 1] if k + 1 < len(sizes) else 0
        Hb = sizes[k - 1] if k > 0 else 0
        total += (H + Ha + Hb) + (4 * H + 1) + 3 * H + 3
        if backward:
            total += 6 * H + 4 * H + (4 * H + 1) + 2 * H
    return total


def _base_floats(config, input_size, backward=True):
    if config.arch == "lstm":
        (H,) = config.hidden_sizes
        return input_size + 10 * H + (4 * H if backward else 0)
    return _m3lstm_floats(input_size, config.hidden_sizes, backward)


def _rollout_floats(config):
    F, L = sum(config.hidden_sizes), 0 if config.arch == "lstm" else len(config.hidden_sizes)
    return config.input_size + F + L + 4 + 6 + 4


def steps_max(config, max_length):
    return config.max_steps_factor * max_length + 1


def train_bytes(config, max_length):
    """Estimated peak bytes of one training update with tracks up to max_length cells."""
    F = sum(config.hidden_sizes)
    per_step = (_rollout_floats(config) + _base_floats(config, config.input_size)
                + 4 * 4 + 4 * F
                + _base_floats(config, 8) + 3 * 5)
    if config.target_every > 1:
        per_step += _base_floats(config, config.input_size, backward=False)
    T = steps_max(config, max_length)
    layouts = sum(2 * L + 1 for L in range(4, max_length + 1))
    store = layouts * T * 8 if config.replay_max_size == 0 else \
        min(layouts, config.replay_max_size) * T * 8
    return BASE_BYTES + 8 * T * config.num_agents * per_step + store


def evaluate_bytes(config, length, episodes):
    """Estimated peak bytes of evaluate_agent: every episode's trace (about the rollout's
    records per step) and one chunk's work: the agent's and the predictor's forward records,
    the heads' features (4F) and the (T, B, 4) arrays."""
    F = sum(config.hidden_sizes)
    T = steps_max(config, length)
    chunk = min(EVAL_BATCH, episodes)
    kept = _rollout_floats(config)
    work = (_base_floats(config, config.input_size, backward=False)
            + _base_floats(config, 8, backward=False) + 4 * F + 4 * 4)
    return BASE_BYTES + 8 * T * (episodes * kept + chunk * work)


def available_bytes():
    """MemAvailable of /proc/meminfo (Linux), else the physical memory; None if unknown."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def default_limit():
    """LIMIT_SHARE of the available memory, or None (no limit) if it cannot be read."""
    avail = available_bytes()
    return None if avail is None else int(LIMIT_SHARE * avail)


def format_bytes(n):
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n} B"
