"""The simulated human operator: parameters with sources, perception (direct view, delayed
stereo video), motor control (Fitts' law, minimum jerk, noise, corrections), grip strategies
(closed loop on felt force, open loop on seen contact) and the skill executor."""

from .grip import ClosedLoopGrip, OpenLoopGrip
from .human import HumanCommand, HumanOperator
from .motor import MotorSystem, ReachProfile, Submovement, fitts_time, min_jerk
from .params import OperatorParams
from .perception import DelayBuffer, Seen, Senses, Snapshot, ViewModel, direct_senses, video_senses

__all__ = ["ClosedLoopGrip", "DelayBuffer", "HumanCommand", "HumanOperator", "MotorSystem", "OpenLoopGrip",
           "OperatorParams", "ReachProfile", "Seen", "Senses", "Snapshot", "Submovement", "ViewModel",
           "direct_senses", "fitts_time", "min_jerk", "video_senses"]
