"""One config: Config() is the default recipe, the dissertation preset is the literal reading,
every field is checked once (finite, in range) with the field named, and stored configs with a
removed field load only when it holds the value the code now uses."""

import dataclasses
import math

import pytest

from hrl_from_scratch.agents.config import (
    ADDED,
    CHOICES,
    FLOAT_RANGES,
    INT_RANGES,
    PRESETS,
    REMOVED,
    Config,
    ConfigError,
)


def test_bare_config_is_the_default_preset_and_only_two_presets_remain():
    assert Config() == Config.preset("default")
    assert set(PRESETS) == {"default", "dissertation", "dissertation_learns"}


def test_dissertation_preset_holds_the_texts_values():
    c = Config.preset("dissertation")
    assert (c.gamma, c.step_penalty, c.lr, c.num_agents, c.hidden_sizes) == \
        (0.95, -0.05, 1e-3, 8, (5, 5))
    assert c.peepholes and c.input_size == 4
    assert (c.action_choice, c.critic_target, c.actor_loss, c.critic) == \
        ("noisy_argmax_q", "max_q", "argmax_advantage", "dueling")
    assert c.target_every > 1 and c.replay_max_size > 0 and c.intrinsic_c > 0
    assert c.lr_end == 0.0 and c.slope_end <= c.slope and c.z_penalty == 0.0
    assert c.start == "random" and c.noop_penalty == 0.0


def test_dissertation_learns_is_the_default_at_the_texts_size_with_two_literal_readings():
    c = Config.preset("dissertation_learns")
    literal = Config.preset("dissertation")
    assert c.hidden_sizes == literal.hidden_sizes == (5, 5)
    assert (c.critic, c.p_no_packet, c.start) == (literal.critic, literal.p_no_packet, "random")
    assert c.replace(hidden_sizes=(8, 8), critic="compositional", p_no_packet=0.1) == Config()


def test_every_field_is_set_by_a_preset_or_used_by_the_training():
    names = {f.name for f in dataclasses.fields(Config)}
    assert not names & set(REMOVED)
    checked = set(INT_RANGES) | set(FLOAT_RANGES) | set(CHOICES) | {
        "hidden_sizes", "peepholes", "prev_action_input", "prev_reward_input"}
    assert names == checked      # every field has its check


@pytest.mark.parametrize("name", sorted(FLOAT_RANGES))
def test_every_float_field_refuses_nan_and_inf(name):
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ConfigError) as e:
            Config(**{name: bad})
        assert e.value.field == name and name in str(e.value)


@pytest.mark.parametrize("name", sorted(INT_RANGES))
def test_every_count_refuses_below_its_range_and_above_its_cap(name):
    low, high = INT_RANGES[name]
    for bad in (low - 1, high + 1, 1.5, True):
        with pytest.raises(ConfigError) as e:
            Config(**{name: bad})
        assert e.value.field == name


@pytest.mark.parametrize("changes, field", [
    (dict(z_penalty=-0.1), "z_penalty"), (dict(hidden_sizes=()), "hidden_sizes"),
    (dict(hidden_sizes=(8, 0)), "hidden_sizes"), (dict(hidden_sizes=(100_000,)), "hidden_sizes"),
    (dict(hidden_sizes="8,8"), "hidden_sizes"), (dict(arch="lstm"), "hidden_sizes"),
    (dict(peepholes=1), "peepholes"), (dict(critic="duel"), "critic"),
    (dict(step_penalty=1e308), "step_penalty"), (dict(num_agents=1_000_000), "num_agents"),
    (dict(max_steps_factor=1_000_000), "max_steps_factor")])
def test_wrong_values_name_their_field(changes, field):
    with pytest.raises(ConfigError) as e:
        Config(**changes)
    assert e.value.field == field


def test_flat_lstm_width_comes_from_the_config():
    assert Config.preset("default", arch="lstm").hidden_sizes == (16,)
    assert Config.preset("default", arch="lstm", hidden_sizes=(5,)).hidden_sizes == (5,)


def test_removed_fields_load_only_with_the_value_the_code_uses():
    stored = {**Config().to_dict(), **REMOVED}
    assert Config.from_dict(stored) == Config()
    for name, now in REMOVED.items():
        other = {bool: (not now) if isinstance(now, bool) else None, str: "random",
                 int: 5}[type(now)]
        with pytest.raises(ConfigError, match=f"{name}.*removed"):
            Config.from_dict({**stored, name: other})
    with pytest.raises(ConfigError, match="unknown keys"):
        Config.from_dict({"gama": 0.9})


def test_a_stored_config_from_before_a_field_existed_loads_as_it_was_trained():
    old = Config().to_dict()
    for name in ADDED:
        del old[name]
    c = Config.from_stored(old)
    assert (c.start, c.noop_penalty) == ("on_base", 0.0)
    assert Config.from_stored({**Config().to_dict(), "start": "default"}).start == "on_base"
    assert Config.from_stored(Config().to_dict()) == Config()
