"""The numbers each shipped checkpoint is stated to give, measured on the loaded model.

`measure(name, pre)` runs the evaluation the README states for `name` on a loaded Pretrained
and returns {number: value}; `failures(measured, stated)` compares them with the statements of
`info["stated"]`, each {number: [op, value]} or {number: ["~", value, tolerance]} with op one of
"==", ">=", "<=", "~" (|measured - value| <= tolerance). The export tool refuses to ship a
checkpoint that fails its statements; tests/test_pretrained.py runs the same comparison on the
shipped files.
"""

import numpy as np

EVAL_SEED = 12345   # the README's evaluation seed for the taxi agents (never used in training)


def taxi_numbers(trainer, length, episodes, seed=EVAL_SEED):
    """Greedy success, mean steps / the scripted policy's mean steps, and the best layer's
    indicator F1 against the pickup (None if no indicator fires) on fresh episodes."""
    from hrl_from_scratch.agents.evaluate import evaluate_agent
    rep = evaluate_agent(trainer.agent, trainer.predictor, trainer.config, length, episodes,
                         seed)
    return {f"success_L{length}": float(rep["success_rate"]),
            f"steps_ratio_L{length}": float(rep["mean_steps"] / rep["mean_scripted_steps"]),
            f"best_f1_L{length}": rep["best_f1"]}


def recent_success(history, end_episode, window=400):
    """Training success over the last `window` episodes up to `end_episode` (the transfer
    experiment's stopping rule)."""
    ep, s = np.asarray(history["episodes"]), np.asarray(history["success"], dtype=float)
    keep = ep <= end_episode
    return float(s[keep][-window:].mean())


def crbm_numbers(stack, n_traces=10, n_episodes=20):
    """tools/rbm_targets.py's closed-loop, label and reward numbers (fresh generators): closed
    loops of n_episodes per length and top label, n_traces held-out traces per length."""
    from hrl_from_scratch.envs.cart_delivery import expert_traces
    from hrl_from_scratch.rbm import cart_eval
    rng = np.random.default_rng(0)
    out = {}
    for key, lengths in (("closed_loop_train", range(4, 11)), ("closed_loop_L20", [20])):
        wins = [cart_eval.closed_loop(stack, L, top, n_episodes, rng).success
                for L in lengths for top in (0, 1)]
        out[key] = float(np.mean(np.concatenate(wins)))
    acc, aucs, bits = [], [], []
    for L in (5, 7, 9, 20):
        traces = expert_traces([L], n_traces, np.random.default_rng(100 + L))
        rep = cart_eval.replay(stack, traces)
        acc.append(cart_eval.label_accuracy(rep, traces))
        b, auc = cart_eval.prediction_scores(rep, traces)
        aucs.append(auc)
        bits.append(b)
    acc = np.array(acc)
    out.update(label2=float(acc[:, 0].mean()), label3=float(acc[:, 1].mean()),
               reward_auc=float(np.mean(aucs)), obs_bits=float(np.mean(bits)))
    return out


def counter_numbers(model, K, variant):
    """Per-step accuracy on 1,000 fresh sequences of length 4K, overall and at the rollovers."""
    from hrl_from_scratch.tasks.modulo_counter import counter_batch, evaluate
    x, targets, _, rollover = counter_batch(np.random.default_rng(30_000), 1000, K,
                                            variant=variant)
    res = evaluate(model, x, targets, rollover)
    return {"accuracy": res["accuracy"], "rollover_accuracy": res["rollover_accuracy"]}


def boundary_numbers(model, head, toy):
    """boundary_toy.evaluate: precision, recall, F1 of z^1 at the word ends, and the loss."""
    from hrl_from_scratch.tasks import boundary_toy
    p, r, f1, loss = boundary_toy.evaluate(model, head, model.slope, **toy)
    return {"precision": float(p), "recall": float(r), "f1": float(f1), "loss": float(loss)}


QUICK = {"crbm_stack": ("obs_bits",)}   # statements a quick measurement cannot check


def measure(name, pre, quick=False):
    """The measured numbers of a loaded checkpoint. quick=True measures the CRBM stack on a
    subsample (2 held-out traces per length, closed loops of 5 episodes), where the statements
    of 100% still apply but the mean bits (QUICK) do not; everything else is measured in full."""
    kind, info = pre.info["kind"], pre.info
    if kind == "taxi_trainer":
        out = {}
        for length in info["eval_lengths"]:
            out.update(taxi_numbers(pre.model, length, info["eval_episodes"]))
        if "switch" in info:      # the end of the length-6 phase of the transfer experiment
            out["training_success_at_switch"] = recent_success(pre.history, info["switch"])
        if info.get("reached_target"):   # a run that stopped at 95% training success
            out["training_success_at_end"] = recent_success(pre.history, np.inf)
        return out
    if kind == "crbm_stack":
        out = crbm_numbers(pre.model, *((2, 5) if quick else (10, 20)))
        return {k: v for k, v in out.items() if not (quick and k in QUICK[name])}
    if kind == "modulo_counter":
        return counter_numbers(pre.model, info["K"], info["variant"])
    if kind == "boundary_toy":
        return boundary_numbers(pre.model, pre.parts["head"], info["toy"])
    raise ValueError(f"{name}: no measurement for kind {kind!r}")


def failures(measured, stated):
    """Every statement the measured numbers break, as readable lines (empty: all hold)."""
    bad = []
    for key, claim in stated.items():
        if key not in measured:
            bad.append(f"{key}: stated {claim}, not measured")
            continue
        m, op, v = measured[key], claim[0], claim[1]
        if op not in ("==", ">=", "<=", "~"):
            raise ValueError(f"stated[{key!r}]: expected an operator ==, >=, <= or ~, got {op!r}")
        ok = (m == v if op == "==" else m >= v if op == ">=" else m <= v if op == "<="
              else abs(m - v) <= claim[2])
        if not ok:
            bad.append(f"{key}: measured {m:.6g}, stated {op} {v}"
                       + (f" +- {claim[2]}" if op == "~" else ""))
    return bad
