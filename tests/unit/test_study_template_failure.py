"""``study.template._telling_failure``: the failed trim a 'trims at no speed' error quotes."""

from __future__ import annotations

from toolkit.study.template import _telling_failure


def test_an_engine_not_running_is_quoted_before_a_stall() -> None:
    fails = {5.0: "stall at 5", 27.0: "stall at 27", 60.0: "engine[1] NOT RUNNING at 60",
             150.0: "engine[1] NOT RUNNING at 150"}
    assert _telling_failure(fails) == "engine[1] NOT RUNNING at 60"  # the engine's, nearest the ladder's middle


def test_without_an_engine_cause_the_middle_speed_is_quoted() -> None:
    assert _telling_failure({5.0: "at 5", 26.0: "at 26", 150.0: "at 150"}) == "at 26"
    assert _telling_failure({}) == "no speed trimmed inside the limits"
