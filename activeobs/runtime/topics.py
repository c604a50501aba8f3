"""Topic names, in one place so that a typo is a NameError rather than a silent mismatch.

Laid out like ROS 2 names; a distributed bus prefixes them with `activeobs/<site>/<robot>/`.
"""

from __future__ import annotations

KNOWLEDGE_UPDATE = "knowledge/update"
KNOWLEDGE_DELTA = "knowledge/delta"
KNOWLEDGE_STALE = "knowledge/stale"

PLAN_SEQUENCE = "plan/sequence"
RUN_FINISHED = "run/finished"
TASK_DONE = "task/done"
RUN_STALLED = "run/stalled"

STEP_STATUS = "task/status"

OBSERVATION_NEED = "observation/need"
OBSERVATION_OUTCOME = "observation/outcome"
OBSERVATION_EXHAUSTED = "observation/exhausted"

SCHEDULE_REQUEST = "schedule/request"
SCHEDULE_RELEASE = "schedule/release"

ROBOT_GOAL = "robot/goal"
ROBOT_CONTROL = "robot/control"
ROBOT_FEEDBACK = "robot/feedback"
ROBOT_RESULT = "robot/result"
ROBOT_STATE = "robot/state"
ROBOT_POSE = "robot/pose"  # where the robot is, when no goal reports it (at start)

TRACE_BEHAVIOR = "trace/behavior"
TRACE_DECISION = "trace/decision"


def task_command(behavior: str) -> str:
    """Scheduler -> the task execution agent of one behavior kind."""
    return f"task/{behavior}/command"


def observation_assign(kind: str) -> str:
    return f"observation/{kind}/assign"


def observation_withdraw(kind: str) -> str:
    return f"observation/{kind}/withdraw"


def schedule_preempt(requester: str) -> str:
    return f"schedule/preempt/{requester}"
