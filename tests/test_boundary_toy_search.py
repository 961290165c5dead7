"""tools/boundary_toy_search.py: the boundary toy's seeds and options from the shell."""

import pytest
from tool_module import load_tool

from hrl_from_scratch.tasks import boundary_toy


def test_cli_runs_the_named_seeds_with_the_given_recipe(capsys):
    main = load_tool("boundary_toy_search").main
    f1s = main(["--seeds", "2", "--first-seed", "10", "--updates", "2",
                "--z-penalty", "0", "--hidden", "2", "3"])
    printed = capsys.readouterr().out
    assert len(f1s) == 2 and all(0.0 <= f <= 1.0 for f in f1s)
    assert "seed 10:" in printed and "seed 11:" in printed and "seed 0:" not in printed
    assert main(["--seeds", "1", "--updates", "2", "--hidden", "3"]) == [0.0]  # lone LSTM
    with pytest.raises(SystemExit):  # an option that was removed
        main(["--seeds", "1", "--updates", "1", "--a0", "0.25"])


def test_cli_recipe_ends_passes_the_recipe_and_a_given_flag_wins(monkeypatch):
    """--recipe ends hands train ENDS_RECIPE's values (top_down through --no-top-down); a flag
    given on the command line overrides the recipe's value; without --recipe, train's
    defaults."""
    calls = []

    def fake_train(seed, updates, **kw):
        calls.append({**kw, "updates": updates})
        raise KeyboardInterrupt  # stop after the first call: only its arguments matter

    monkeypatch.setattr(boundary_toy, "train", fake_train)
    for argv in (["--recipe", "ends"], ["--recipe", "ends", "--updates", "7", "--lr", "0.5"],
                 []):
        with pytest.raises(KeyboardInterrupt):
            load_tool("boundary_toy_search").main(argv + ["--seeds", "1"])
    recipe, overridden, default = calls
    assert {k: recipe[k] for k in boundary_toy.ENDS_RECIPE} == boundary_toy.ENDS_RECIPE
    assert overridden["updates"] == 7 and overridden["lr"] == 0.5
    assert overridden["rule"] == "fresh" and overridden["lr_final"] == 3e-4
    assert default["rule"] == "sum" and default["top_down"] and default["lr_final"] is None
