from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.runtime import topics
from activeobs.runtime.bus import topic_matches
from activeobs.transport.keys import KeyExprError, KeySpace, check_pattern, check_topic

SPACE = KeySpace("lib", "r1")

chunks = st.text(alphabet="abcxyz_.-0123456789", min_size=1, max_size=4).filter(
    lambda c: not c.startswith("@")
)
topic_strategy = st.lists(chunks, min_size=1, max_size=4).map("/".join)


@st.composite
def pattern_and_topic(draw: st.DrawFn) -> tuple[str, str]:
    """A pattern and a topic that is often, but not always, near it."""
    base = draw(topic_strategy)
    pattern = draw(st.sampled_from(["**", base, base + "/**"]))
    topic = draw(
        st.one_of(
            st.just(base),
            topic_strategy.map(lambda t: f"{base}/{t}"),
            chunks.map(lambda c: base + c),  # a sibling sharing the prefix as text
            topic_strategy,
        )
    )
    return pattern, topic


def test_layout_is_like_ros_names() -> None:
    assert SPACE.topic_key(topics.task_command("fetch")) == "activeobs/lib/r1/task/fetch/command"
    assert SPACE.pattern_key("task/**") == "activeobs/lib/r1/task/**"
    assert SPACE.pattern_key("**") == "activeobs/lib/r1/**"
    assert SPACE.liveliness_key("task_exec.fetch") == "activeobs/lib/r1/alive/task_exec.fetch"
    assert SPACE.agent_of("activeobs/lib/r1/alive/knowledge") == "knowledge"


def test_every_activeobs_topic_is_a_valid_key() -> None:
    names = [v for k, v in vars(topics).items() if k.isupper() and isinstance(v, str)]
    names += [topics.schedule_preempt("observation_exec.verify"), "_reply/scheduler/12"]
    for topic in names:
        assert SPACE.topic_of(SPACE.topic_key(topic)) == topic


@pytest.mark.parametrize(
    ("field", "site", "robot"),
    [
        ("site", "my site", "r1"),
        ("site", "", "r1"),
        ("robot", "lib", "r/1"),
        ("robot", "lib", "1r"),
    ],
)
def test_bad_site_or_robot_names_the_field(field: str, site: str, robot: str) -> None:
    with pytest.raises(KeyExprError, match=rf"^{field}: "):
        KeySpace(site, robot)


@pytest.mark.parametrize("topic", ["", "a//b", "/a", "a/", "a/*", "a/**", "a/$x", "a?b", "@x/y"])
def test_bad_topics_are_refused(topic: str) -> None:
    with pytest.raises(KeyExprError, match=r"^topic: "):
        check_topic(topic)


@pytest.mark.parametrize("pattern", ["a/*", "*", "a/**/b", "a/b**", "/**"])
def test_patterns_are_only_those_of_the_bus(pattern: str) -> None:
    with pytest.raises(KeyExprError, match=r"^pattern: "):
        check_pattern(pattern)


def test_keys_of_another_robot_are_not_topics_here() -> None:
    with pytest.raises(KeyExprError, match="not under"):
        SPACE.topic_of("activeobs/lib/r2/task/status")
    with pytest.raises(KeyExprError):
        SPACE.agent_of("activeobs/lib/r1/task/status")


@settings(max_examples=100, deadline=None)
@given(topic_strategy)
def test_topic_round_trip(topic: str) -> None:
    assert SPACE.topic_of(SPACE.topic_key(topic)) == topic


@settings(max_examples=100, deadline=None)
@given(pattern_and_topic())
def test_zenoh_matches_exactly_what_the_bus_matches(case: tuple[str, str]) -> None:
    zenoh = pytest.importorskip("zenoh")
    pattern, topic = case
    pattern_key = zenoh.KeyExpr(SPACE.pattern_key(pattern))
    key = zenoh.KeyExpr(SPACE.topic_key(topic))
    assert pattern_key.includes(key) == topic_matches(pattern, topic)
    assert pattern_key.intersects(key) == topic_matches(pattern, topic)
