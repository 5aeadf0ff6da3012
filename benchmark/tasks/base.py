"""The task contract: objects in the scene, seeded randomisation, a status every step, and a
skill (the task-level plan) computed from a *perceived* scene state.

A task never reads a collector's or policy's state. Operators (the privileged oracle, the
simulated kinesthetic teacher, the simulated VR operator) all execute the same :class:`Skill`;
they differ in what they perceive and how they act.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any, ClassVar

import mujoco
import numpy as np

from benchmark.registry import Registry
from benchmark.sim.robots import FINGERS, HandSpec

#: built-in tasks, then third-party ones from the entry-point group ``kinedex_bench.tasks``
TASKS: Registry[type[Task]] = Registry("task", "kinedex_bench.tasks")


def register_task(cls):
    """Class decorator: ``@register_task`` on a Task subclass with a ``name``."""
    TASKS.register(cls.name, cls)
    return cls


@dataclass(frozen=True)
class Status:
    """``state``: running | success | failure; ``reason``: failure reason (e.g. ``egg_cracked``)."""

    state: str = "running"
    reason: str = ""

    @property
    def done(self) -> bool:
        return self.state != "running"

    @property
    def label(self) -> str:
        """``running``, ``success`` or the failure reason."""
        return self.reason if self.state == "failure" else self.state

    @staticmethod
    def running() -> Status:
        return Status()

    @staticmethod
    def success() -> Status:
        return Status("success")

    @staticmethod
    def failure(reason: str) -> Status:
        return Status("failure", reason)

    @staticmethod
    def of(label: str) -> Status:
        """The status whose :attr:`label` is ``label`` (``running``, ``success`` or a failure reason)."""
        return Status(label) if label in ("running", "success") else Status("failure", label)


@dataclass
class Pose:
    pos: np.ndarray
    quat: np.ndarray  # w x y z

    @property
    def mat(self) -> np.ndarray:
        m = np.empty(9)
        mujoco.mju_quat2Mat(m, self.quat)
        return m.reshape(3, 3)


@dataclass
class SceneState:
    """What an operator perceives: object poses (world frame) plus task-specific scalars
    (e.g. ``cap_angle``). The oracle gets the truth; simulated humans get noisy copies."""

    objects: dict[str, Pose]
    values: dict[str, float] = field(default_factory=dict)
    t: float = 0.0      # s: the instant the scene shows, stamped by the executor for a Phase.update

    def position_starts(self, axisymmetric=()) -> tuple[int, ...]:
        """Where each object's position (3) starts in :meth:`vector`, in the task's order."""
        starts, i = [], 0
        for name in self.objects:
            starts.append(i)
            i += 6 if name in axisymmetric else 9
        return tuple(starts)

    def vector(self, axisymmetric=()) -> np.ndarray:
        """The scene as one flat float32 vector, the ``object_state`` observation: per object, in
        the task's order, its position (3, m) and the first two columns of its rotation matrix
        (6; continuous, unlike a quaternion's sign or a rotation vector's wrap-around) - for an
        object named in ``axisymmetric`` only its symmetry axis, the local z column (3): the yaw of
        a round bottle is a random number no plan depends on, and a policy given it can tell its
        demos apart by it - then every value in order. Length fixed for a task: ``9`` per object
        (``6`` per axisymmetric one) ``+ len(values)``."""
        parts = []
        for name, pose in self.objects.items():
            rot = pose.mat[:, 2:] if name in axisymmetric else pose.mat[:, :2]
            parts += [np.asarray(pose.pos, dtype=float), rot.T.reshape(-1)]
        parts.append(np.array([float(v) for v in self.values.values()]))
        return np.concatenate(parts).astype(np.float32)


@dataclass
class Percept:
    """What a completion predicate may look at, at run time."""

    scene: SceneState
    tcp_pos: np.ndarray
    tcp_mat: np.ndarray
    fingertip_force: np.ndarray     # (5,) normal forces the operator feels or sees (N)
    phase_time: float               # s since the phase started


@dataclass
class Phase:
    """One step of a skill.

    ``pos``/``rot``: tcp target (world position m, rotation matrix). ``closure``: per finger
    (thumb..pinky) in [0, 1] between the hand's open and closed synergy ends. ``grip_force``: target
    normal force per finger (N) held once in contact. ``speed``: nominal tcp speed for reaching
    (m/s). ``done``: completion predicate on a Percept, checked once the target is reached;
    ``timeout_s``: the phase is abandoned after that. ``hold_s``: dwell before done. ``update(scene)
    -> (pos, rot)``: when given, the target is re-computed every step from the perceived scene
    (tracking a moving object; ``scene.t`` is the time it shows, so that a target that moves with
    time, a search, moves at the same speed whoever calls it how often). ``skip_if(percept)``:
    checked when the phase starts; true skips it (e.g. further twist cycles once the cap is off).
    ``meta``: free-form hints for executors; ``meta["press"]`` marks a phase that works the held
    part against a resistance (pressed into a socket, turned against its thread), so a change of the
    load felt at the fingers is expected there, not a collision, and a rise of the felt grip is the
    push coming through the part (the fingers do not ease off); ``meta["thread"]`` marks a phase
    that holds a part on its thread (squeezed, turned): the load felt is the thread's reaction,
    expected, without the pressing grip. ``meta["search"]`` marks a phase that feels for an opening
    with the held part (a peg on the board round its hole): the operator presses only lightly
    (``OperatorParams.search_press_mm``). ``meta["touch"]`` marks a phase whose fingers close onto
    the object to be grasped: their contact with it is meant. ``meta["relax"]`` marks a phase that
    lets go of the part without opening every finger (a thumb kept closed while the fingers open):
    a finger that squeezed the part eases back to where it touched it and pushes no more.
    """

    name: str
    pos: np.ndarray
    rot: np.ndarray
    closure: np.ndarray = field(default_factory=lambda: np.zeros(5))
    grip_force: np.ndarray = field(default_factory=lambda: np.zeros(5))
    tol: float = 0.01
    speed: float = 0.25
    hold_s: float = 0.0
    timeout_s: float = 8.0
    done: Callable[[Percept], bool] | None = None
    update: Callable[[SceneState], tuple[np.ndarray, np.ndarray]] | None = None
    skip_if: Callable[[Percept], bool] | None = None
    meta: dict[str, Any] = field(default_factory=dict)


@dataclass
class Skill:
    phases: list[Phase]

    def __iter__(self):
        return iter(self.phases)

    def __len__(self) -> int:
        return len(self.phases)


def closure_to_ctrl(hand: HandSpec, closure) -> np.ndarray:
    """Per-finger synergy closure (5,) -> actuator targets (n_act,)."""
    c = np.clip(np.asarray(closure, dtype=float), 0.0, 1.0)
    lo = np.asarray(hand.open_ctrl)
    hi = np.asarray(hand.close_ctrl)
    return lo + c[np.asarray(hand.actuator_finger)] * (hi - lo)


@dataclass
class TaskParams:
    """Base for per-task physical parameters (units and sources in each field's comment)."""

    max_duration_s: float = 40.0   # episode timeout (s)

    def replace(self, **kw):
        return replace(self, **kw)

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in fields(cls)]


class Task:
    """Base class. Subclasses set ``name``, ``Params`` and implement the hooks below.

    Life cycle: ``build(spec, hand)`` adds bodies to the MjSpec before compiling; ``bind(model)``
    caches ids after compiling; ``reset(model, data, rng)`` randomises (after the robot is at
    home); ``substep(model, data)`` runs at the control rate (100 Hz) to latch events (cracks,
    buckling, spawned paste); ``status(model, data, t)`` at the policy rate; ``perceive`` returns
    the true scene state; ``skill(scene, hand)`` the plan.
    """

    name: ClassVar[str] = ""
    hands: ClassVar[tuple[str, ...]] = ("xhand", "inspire")
    Params: ClassVar[type[TaskParams]] = TaskParams
    description: ClassVar[str] = ""
    #: objects symmetric about their local z axis (their yaw carries no information):
    #: :meth:`state_vector` gives only their axis
    axisymmetric: ClassVar[tuple[str, ...]] = ()

    def __init__(self, params: TaskParams | None = None, **overrides):
        self.params = params or self.Params()
        if overrides:
            unknown = set(overrides) - set(self.Params.field_names())
            if unknown:
                raise ValueError(f"unknown {self.name} parameter(s) {sorted(unknown)}; "
                                 f"valid: {self.Params.field_names()}")
            self.params = replace(self.params, **overrides)

    # -- scene
    def build(self, spec: mujoco.MjSpec, hand: HandSpec) -> None:
        raise NotImplementedError

    def bind(self, model: mujoco.MjModel) -> None:
        pass

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        raise NotImplementedError

    def substep(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        pass

    # -- evaluation
    def status(self, model: mujoco.MjModel, data: mujoco.MjData, t: float) -> Status:
        raise NotImplementedError

    def timeout_reason(self, model: mujoco.MjModel, data: mujoco.MjData) -> str:
        """Failure reason when the episode runs out of time (e.g. ``misaligned_timeout``)."""
        return "timeout"

    # -- perception and plan
    def perceive(self, model: mujoco.MjModel, data: mujoco.MjData) -> SceneState:
        raise NotImplementedError

    def skill(self, scene: SceneState, hand: HandSpec) -> Skill:
        raise NotImplementedError

    def state_vector(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """The ``object_state`` observation: the true scene as :meth:`SceneState.vector` flattens it."""
        return self.perceive(model, data).vector(self.axisymmetric)

    def state_layout(self, model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, ...]:
        """Where each object's position (3) starts in :meth:`state_vector`, in the task's order."""
        return self.perceive(model, data).position_starts(self.axisymmetric)

    # helpers
    @staticmethod
    def body_pose(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> Pose:
        b = model.body(name).id
        return Pose(data.xpos[b].copy(), data.xquat[b].copy())


def make_task(name: str, **overrides) -> Task:
    return TASKS.get(name)(**overrides)


__all__ = ["FINGERS", "TASKS", "Percept", "Phase", "Pose", "SceneState", "Skill", "Status", "Task",
           "TaskParams", "closure_to_ctrl", "make_task", "register_task"]
