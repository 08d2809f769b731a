"""The run every learner shares (tsrrlca/learning/harness.py): the settings' saved order and
checks."""

from __future__ import annotations

import dataclasses

import pytest

from tsrrlca.errors import TsrrlcaError
from tsrrlca.learning.harness import LearnerConfig
from tsrrlca.learning.rl_grid import RLConfig
from tsrrlca.learning.rq_learning import RQConfig


@pytest.mark.parametrize("config_class", [RQConfig, RLConfig])
def test_every_setting_is_saved_once(config_class: type[LearnerConfig]) -> None:
    names = [f.name for f in dataclasses.fields(config_class)]
    assert sorted(config_class.SAVED_ORDER) == sorted(names)
    assert list(config_class().to_json()) == list(config_class.SAVED_ORDER)


def test_the_saved_order_is_the_one_runs_were_written_in() -> None:
    """The manifests and policies of earlier runs list the settings in this order."""
    assert list(RQConfig().to_json())[:4] == ["method", "task", "iterations", "seed"]
    assert list(RLConfig().to_json())[-2:] == ["method", "task"]
    assert RLConfig().to_json()["iterations"] == 100_000
    assert RQConfig().to_json()["iterations"] == 20_000


@pytest.mark.parametrize("config_class", [RQConfig, RLConfig])
@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("epsilon", 1.5, "--epsilon"),
        ("iterations", 0, "--iterations"),
        ("eval_every", 1500, "--eval-every 1500"),
    ],
)
def test_the_shared_settings_are_checked(
    config_class: type[LearnerConfig], field: str, value: object, message: str
) -> None:
    with pytest.raises(TsrrlcaError, match=message):
        config_class(**{field: value})  # type: ignore[arg-type]


def test_runs_saved_before_a_setting_existed_read_with_its_default() -> None:
    saved = {"method": "tsrrlca", "safety": True}
    assert RQConfig().saved_settings(saved)["safety"] == "slow"
    assert RQConfig().saved_settings(saved)["goal_relation"] == "far"
    assert RLConfig().saved_settings({})["progress_reward"] == 0.0
