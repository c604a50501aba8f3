"""The execution agents' side of the robot bridge, like a ROS 2 action client."""

from __future__ import annotations

from collections.abc import Callable

from activeobs.robot.skills import SkillGoal, SkillResult
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent
from activeobs.runtime.messages import (
    BridgedFeedback,
    BridgedResult,
    RobotPose,
    SkillControl,
    SkillRequest,
    SkillStateUpdate,
)
from activeobs.world.pose import Pose2D

ResultHandler = Callable[[SkillResult], None]
StateHandler = Callable[[SkillStateUpdate], None]


class SkillClient:
    """Sends goals for one agent and routes the replies about them back to it."""

    def __init__(self, agent: Agent) -> None:
        self._agent = agent
        self._count = 0
        self._on_result: dict[str, ResultHandler] = {}
        self._on_state: dict[str, StateHandler] = {}

    def start(self) -> None:
        # No feedback subscription here: agents that need the robot's pose subscribe to
        # robot/feedback themselves, and the others are spared a message per tick.
        self._agent.on_payload(topics.ROBOT_RESULT, BridgedResult, self._result)
        self._agent.on_payload(topics.ROBOT_STATE, SkillStateUpdate, self._state)

    def send(
        self, goal: SkillGoal, on_result: ResultHandler, on_state: StateHandler | None = None
    ) -> str:
        self._count += 1
        goal_id = f"{self._agent.name}#{self._count}"
        self._on_result[goal_id] = on_result
        if on_state is not None:
            self._on_state[goal_id] = on_state
        self._agent.publish(topics.ROBOT_GOAL, SkillRequest(goal_id, self._agent.name, goal))
        return goal_id

    def control(self, goal_id: str, op: str) -> None:
        self._agent.publish(topics.ROBOT_CONTROL, SkillControl(goal_id, op))

    def owns(self, goal_id: str) -> bool:
        return goal_id in self._on_result

    def _result(self, msg: BridgedResult) -> None:
        handler = self._on_result.pop(msg.result.goal_id, None)
        self._on_state.pop(msg.result.goal_id, None)
        if handler is not None:
            handler(msg.result)

    def _state(self, msg: SkillStateUpdate) -> None:
        handler = self._on_state.get(msg.goal_id)
        if handler is not None:
            handler(msg)


def robot_pose_in(payload: object) -> Pose2D | None:
    """The robot's pose a message tells its receiver, as `PoseWatch` takes it (None: none):
    what a runtime that hosts the agent elsewhere reads to evaluate its `TravelWatch`."""
    if isinstance(payload, BridgedFeedback):
        return payload.feedback.pose
    if isinstance(payload, BridgedResult):
        return payload.result.pose
    if isinstance(payload, RobotPose):
        return payload.pose
    return None


class PoseWatch:
    """The robot's last known pose, from the start announcement, feedback and results."""

    def __init__(self, agent: Agent, *, feedback: bool = True) -> None:
        self._agent = agent
        self._feedback = feedback
        self.pose: Pose2D | None = None

    def start(self) -> None:
        """`feedback=False`: the pose only where goals end, which is where an idle robot is;
        spares the agent a message per tick."""
        self._agent.on_payload(topics.ROBOT_POSE, RobotPose, self._on_pose)
        if self._feedback:
            self._agent.on_payload(topics.ROBOT_FEEDBACK, BridgedFeedback, self._on_feedback)
        self._agent.on_payload(topics.ROBOT_RESULT, BridgedResult, self._on_result)

    def _on_pose(self, msg: RobotPose) -> None:
        self.pose = robot_pose_in(msg)

    def _on_feedback(self, msg: BridgedFeedback) -> None:
        self.pose = robot_pose_in(msg)

    def _on_result(self, msg: BridgedResult) -> None:
        self.pose = robot_pose_in(msg)
