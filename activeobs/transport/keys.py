"""Zenoh key expressions for activeobs topics, laid out like ROS 2 names.

    activeobs/<site>/<robot>/<topic>          messages and requests, e.g. .../task/pick/command
    activeobs/<site>/<robot>/alive/<agent>    liveliness tokens (a separate zenoh namespace)

The agent is part of most topic names already (`task/<behavior>/command`); who sent a message is
in its Envelope, not in the key, so that one subscription sees every sender. Patterns follow
`activeobs.runtime.bus.topic_matches`: an exact topic, a prefix ending in `/**`, or `**`; zenoh's
`**` matches zero or more chunks, which is the same rule.

Pure Python: no zenoh needed to build or check keys.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

ROOT = "activeobs"
_ALIVE = "alive"

# Site and robot names: as scenario names (a letter, then letters, digits or '_').
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
# Agent names also allow '.' and '-' ("task_exec.pick").
_AGENT = re.compile(r"^[A-Za-z][A-Za-z0-9_.\-]*$")
# One topic chunk: not empty, no zenoh wildcard or selector characters, not a verbatim '@' chunk.
_CHUNK = re.compile(r"^[^/*$?#@][^/*$?#]*$")


class KeyExprError(ValueError):
    """A site, robot, agent, topic or pattern that cannot be a zenoh key. Names the field."""


def check_name(field: str, value: str) -> str:
    """`value` if it is a valid site or robot name; else KeyExprError naming `field`."""
    if not _NAME.fullmatch(value):
        raise KeyExprError(
            f"{field}: {value!r} is not a valid name "
            "(expected a letter, then letters, digits or '_')"
        )
    return value


def check_agent(agent: str) -> str:
    if not _AGENT.fullmatch(agent):
        raise KeyExprError(
            f"agent: {agent!r} is not a valid agent name "
            "(expected a letter, then letters, digits, '_', '.' or '-')"
        )
    return agent


def check_topic(topic: str) -> str:
    """`topic` if every '/'-separated chunk of it is a plain zenoh key chunk."""
    chunks = topic.split("/")
    bad = [c for c in chunks if not _CHUNK.fullmatch(c)]
    if bad:
        shown = ", ".join(repr(c) for c in bad)
        raise KeyExprError(
            f"topic: {topic!r} is not a valid topic: bad chunk(s) {shown} (chunks are "
            "non-empty, contain none of '*', '$', '?', '#', and do not start with '@')"
        )
    return topic


def check_pattern(pattern: str) -> str:
    """A topic, a topic prefix ending in '/**', or '**' (as `bus.topic_matches`)."""
    if pattern == "**":
        return pattern
    base = pattern.removesuffix("/**")
    try:
        check_topic(base)
    except KeyExprError as exc:
        raise KeyExprError(
            f"pattern: {pattern!r} is not a valid pattern (expected a topic, a topic followed "
            f"by '/**', or '**'): {exc}"
        ) from None
    return pattern


@dataclass(frozen=True)
class KeySpace:
    """The keys of one robot at one site."""

    site: str
    robot: str

    def __post_init__(self) -> None:
        check_name("site", self.site)
        check_name("robot", self.robot)

    @property
    def prefix(self) -> str:
        return f"{ROOT}/{self.site}/{self.robot}"

    def topic_key(self, topic: str) -> str:
        """`task/pick/command` -> `activeobs/<site>/<robot>/task/pick/command`."""
        return f"{self.prefix}/{check_topic(topic)}"

    def pattern_key(self, pattern: str) -> str:
        """The key expression that matches exactly the topics `pattern` matches."""
        return f"{self.prefix}/{check_pattern(pattern)}"

    def topic_of(self, key: str) -> str:
        """The topic of a concrete key of this robot; KeyExprError for any other key."""
        head = self.prefix + "/"
        if not key.startswith(head):
            raise KeyExprError(f"key: {key!r} is not under {self.prefix!r}")
        return check_topic(key[len(head) :])

    def liveliness_key(self, agent: str) -> str:
        return f"{self.prefix}/{_ALIVE}/{check_agent(agent)}"

    def liveliness_pattern(self) -> str:
        """Every agent's liveliness token of this robot."""
        return f"{self.prefix}/{_ALIVE}/*"

    def agent_of(self, liveliness_key: str) -> str:
        head = f"{self.prefix}/{_ALIVE}/"
        if not liveliness_key.startswith(head):
            raise KeyExprError(f"key: {liveliness_key!r} is no liveliness key under {head!r}")
        return check_agent(liveliness_key[len(head) :])
