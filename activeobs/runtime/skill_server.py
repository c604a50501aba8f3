"""Bridges the bus to a robot backend (`RobotSkills`): goals in, feedback and results out.

This is the only component that holds the backend; in a distributed run it lives in the robot's
(or the simulator's) process.
"""

from __future__ import annotations

import msgspec

from activeobs.robot.skills import (
    FailureKind,
    RobotSkills,
    SkillError,
    SkillFeedback,
    SkillGoal,
    SkillResult,
    SkillState,
)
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


class SkillServer(Agent):
    def __init__(self, backend: RobotSkills, name: str = "robot") -> None:
        super().__init__(name)
        self._backend = backend
        self._to_client: dict[str, str] = {}
        self._to_backend: dict[str, str] = {}
        self._goals: dict[str, SkillGoal] = {}

    def on_start(self) -> None:
        self.on_payload(topics.ROBOT_GOAL, SkillRequest, self._on_goal)
        self.on_payload(topics.ROBOT_CONTROL, SkillControl, self._on_control)
        self.publish(topics.ROBOT_POSE, RobotPose(self.now_s(), self._backend.pose()))

    def on_tick(self, now_s: float) -> None:
        self.pump()

    def pump(self) -> None:
        """Publish the backend's events since the last call."""
        for event in self._backend.poll():
            client_id = self._to_client.get(event.goal_id)
            if client_id is None:
                continue  # a goal started outside the bus
            goal = self._goals[client_id]
            if isinstance(event, SkillFeedback):
                fb = SkillFeedback(
                    client_id, event.t_s, event.pose, event.elapsed_s, event.distance_m
                )
                self.publish(topics.ROBOT_FEEDBACK, BridgedFeedback(fb, goal))
            else:
                result = msgspec.structs.replace(event, goal_id=client_id)
                self.publish(topics.ROBOT_RESULT, BridgedResult(result, goal))

    def _on_goal(self, request: SkillRequest) -> None:
        self._goals[request.goal_id] = request.goal
        try:
            backend_id = self._backend.send_goal(request.goal)
        except SkillError as exc:
            pose = self._backend.pose()
            result = SkillResult(
                request.goal_id,
                self.now_s(),
                SkillState.FAILED,
                str(exc),
                pose,
                0.0,
                0.0,
                failure=FailureKind.INVALID,
            )
            self.publish(topics.ROBOT_RESULT, BridgedResult(result, request.goal))
            return
        self._to_client[backend_id] = request.goal_id
        self._to_backend[request.goal_id] = backend_id
        self.pump()

    def _on_control(self, control: SkillControl) -> None:
        backend_id = self._to_backend.get(control.goal_id)
        if backend_id is None:
            self.publish(
                topics.ROBOT_STATE,
                SkillStateUpdate(
                    control.goal_id, SkillState.FAILED, self.now_s(), "unknown goal id"
                ),
            )
            return
        try:
            if control.op == "cancel":
                self._backend.cancel(backend_id)
            elif control.op == "suspend":
                self._backend.suspend(backend_id)
            elif control.op == "resume":
                self._backend.resume(backend_id)
            else:
                raise SkillError(f"unknown control op {control.op!r}")
        except SkillError as exc:
            state = self._backend.state(backend_id)
            self.publish(
                topics.ROBOT_STATE,
                SkillStateUpdate(control.goal_id, state, self.now_s(), f"refused: {exc}"),
            )
            return
        self.publish(
            topics.ROBOT_STATE,
            SkillStateUpdate(control.goal_id, self._backend.state(backend_id), self.now_s()),
        )
        self.pump()
