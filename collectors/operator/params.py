"""Every parameter of the simulated human operator: one dataclass, each field with its unit, its
default and the source of the default (``docs/operator_model.md``).

Tags in ``source``: ``[R]`` recalled published value (check the primary source), ``[EST]`` estimate
without a published figure, given with the range it was taken from; estimates sit at the middle
of their range. Published values are used as published. None of them is tuned to reproduce the
KineDex paper's outcomes: a mismatch with the paper is a finding, not a knob.

Overrides come as a dotted dict, as the CLI and the pipeline pass them::

    OperatorParams.from_overrides({"operator.video_delay_ms": "0"})

with conversion to the field's type and an error that lists the valid names.

Named presets (:data:`PRESETS`) bundle overrides: ``default`` (the operator above) and ``ideal``
(every teleop human factor at its ideal value and a haptic glove on: the interface against which
each factor's share of the teleop-kinesthetic gap is measured). :data:`FACTORS` holds the factor
groups as data: factor name -> the overrides that make that one factor ideal; ``ideal`` is their
union. ``OperatorParams.preset("ideal")``, ``from_overrides({...}, preset="ideal")`` or the key
``operator.preset`` apply a preset first and the other overrides on top; the ``preset_name``
field records the name (episode metadata keeps it with the parameters).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, fields
from typing import Any

PREFIX = "operator."


def _p(default, unit: str, source: str):
    return field(default=default, metadata={"unit": unit, "source": source})


@dataclass(frozen=True)
class OperatorParams:
    # ------------------------------------------------------------------ perception
    direct_pos_error_mm: float = _p(2.0, "mm", "[EST] 1-3 mm: pose error of an object seen directly at arm's length, "
                                                "sd per axis, drawn once per look (per attempt)")
    direct_rot_error_deg: float = _p(2.0, "deg", "[EST] 1-3 deg: yaw error of an object seen directly, sd")
    relative_range_mm: float = _p(100.0, "mm", "[EST] 50-150 mm: direct view and video alike: an object this close "
                                               "to the robot hand, or to an object nearer the hand (a slot below "
                                               "the held plug), is judged relative to it, its own pose error "
                                               "shrinking in proportion to the distance (in contact: only the "
                                               "view's resolution, direct_visible_mm or video_pixel_mm, is left): "
                                               "the relative position of adjacent things is seen far better than "
                                               "where they are; 0 = off")
    direct_visible_mm: float = _p(0.5, "mm", "[EST] 0.3-1 mm: the smallest change seen directly at arm's length "
                                             "(0.6 m; a few arcmin of acuity): of an object's place in the hand "
                                             "(visible slip), of its shape (a dent)")
    video_pixel_mm: float = _p(0.9, "mm", "[EST] 0.7-1.2 mm: one pixel of the stereo head camera on the table at "
                                          "0.75 m (a ZED Mini-class camera streaming 1280x720 per eye over ~90 deg, "
                                          "as Open-TeleVision does): the sd of a relative judgement in the video; "
                                          "a change is visible from two pixels")
    video_delay_ms: float = _p(120.0, "ms", "stereo video glass-to-glass delay, 120 (88-135): Pollen Robotics "
                                             "Reachy 2 latency notes (135 ms on Quest 2); Wi-Fi streaming reports")
    command_delay_ms: float = _p(74.0, "ms", "command path hand -> robot, Pollen Robotics Reachy 2 latency notes; "
                                             "includes the hand-tracking delay (tracking_delay_ms)")
    hmd_depth_scale: float = _p(0.87, "1", "[EST] middle of 0.74 (distance compression in room-scale HMD studies, "
                                           "Renner et al., ACM Comput Surv 46(2) 2013) and 1.0 (small within 55 cm, "
                                           "Naceri & Chellali, Presence 2011): distances along the view ray, as "
                                           "seen through the stereo video, are scaled by this about the camera")
    stereo_depth_error_mm: float = _p(5.0, "mm", "[EST] 2-10 mm: sd of the depth (along the view ray) of an object "
                                                 "seen in the stereo video at ~0.7 m, drawn once per look")
    video_rot_error_deg: float = _p(3.0, "deg", "[EST] 2-4 deg: yaw error of an object seen in the video, sd")
    head_camera_x: float = _p(0.05, "m", "[EST] stereo head camera of the teleop rig, world x (behind the table "
                                         "edge, above the robot base, as in Open-TeleVision's active neck)")
    head_camera_z: float = _p(0.75, "m", "[EST] stereo head camera height above the table, world z")
    # ------------------------------------------------------------------ VR hand tracking (teleop)
    tracking_offset_mm: float = _p(11.0, "mm", "mean 3-D fingertip error of a tracked frame, 11 mm: Abdlkarim "
                                               "et al., Behav Res Methods 56:1052 (2023), Quest 2; absolute accuracy "
                                               "against a fixed target grid, mostly systematic (their lens-distortion "
                                               "model removes most of it): drawn once per attempt as an offset that "
                                               "varies smoothly with the hand's position; tracking_jitter_mm is "
                                               "included in the 11 mm")
    tracking_jitter_mm: float = _p(1.0, "mm", "[EST] 0.5-2 mm: frame-to-frame jitter (precision), per-axis sd of a "
                                              "still keypoint's reported position over frames; no published Quest "
                                              "figure found; optical hand tracking at best < 0.5 mm static sd (Leap "
                                              "Motion: Guna et al., Sensors 14:3702, 2014)")
    tracking_jitter_corr_ms: float = _p(0.0, "ms", "[EST] 0-100 ms: correlation time of the jitter, 0 = white per "
                                                   "frame; the runtime smooths over frames by an undisclosed amount "
                                                   "(Meta OpenXR hand-tracking frequency-hint docs)")
    tracking_offset_scale_mm: float = _p(300.0, "mm", "[EST] 200-500 mm: distance the hand moves in the tracking "
                                                      "volume over which the systematic offset decorrelates (a smooth "
                                                      "distortion across the cameras' view, Abdlkarim et al. 2023)")
    tracking_angle_error_deg: float = _p(9.6, "deg", "finger joint-angle error, 9.6 deg mean: Abdlkarim et al. 2023; "
                                                     "an accuracy figure, drawn once per attempt (part of the offset)")
    tracking_delay_ms: float = _p(45.0, "ms", "hand-tracking delay, 45 (38-45): Abdlkarim et al. 2023")
    tracking_rate_hz: float = _p(30.0, "Hz", "tracking rate, 30 Hz default mode: Meta developer docs, hands")
    tracking_dropout_p: float = _p(0.1, "1", "[EST] 0.05-0.2: per-frame dropout of a self-occluded finger, "
                                             "last pose held")
    hand_filter_alpha: float = _p(0.2, "1", "[R] low-pass filter of the retargeted hand targets per tracking frame, "
                                            "y += alpha (x - y): dex-retargeting's default as used by "
                                            "Open-TeleVision (alpha 0.2)")
    # ------------------------------------------------------------------ haptic glove (teleop)
    haptic_glove: bool = _p(False, "bool", "teleop: the operator wears a force-feedback glove that displays the "
                                           "robot's fingertip forces (normal and shear, as the pads measure them) "
                                           "on her fingertips: she feels them after the glove latency plus her "
                                           "reflex latency and grips closed loop (grip.ClosedLoopGrip). Fingertips"
                                           " only: no load or collision on the arm is felt. Commercial gloves "
                                           "render less (SenseGlove Nova: 1-DoF brake per finger plus vibration, "
                                           "SenseGlove docs); this is the ideal glove of the ideal preset")
    glove_latency_ms: float = _p(30.0, "ms", "[EST] 10-50 ms, middle: robot fingertip force -> felt on the glove: the "
                                             "way back over the network as the command path's transport share "
                                             "(74 - 45 ms = 29 ms, Pollen Robotics Reachy 2 latency notes) plus one "
                                             "force-command period of the glove (up to 200 Hz, 5 ms: SenseGlove "
                                             "Nova docs); low end a wired, redesigned glove (< 0.5 ms electronics: "
                                             "TU Delft thesis 'The negative latency haptic glove', SenseGlove MK1)")
    # ------------------------------------------------------------------ human motor control
    visual_reaction_ms: float = _p(190.0, "ms", "visual reaction time: Kosinski, reaction-time review (Welford "
                                                "1980); used to react to an unexpected seen event (contact)")
    visual_correction_ms: float = _p(110.0, "ms", "online visual correction of a reach: Brenner & Smeets, "
                                                  "doi:10.1068/v970104; latency of every (corrective) submovement "
                                                  "planned from what is seen")
    reflex_latency_ms: float = _p(74.0, "ms", "slip-triggered grip-force increase, 74 +- 9 ms: Johansson & "
                                              "Westling, Exp Brain Res 66:141 (1987); delay of every felt force")
    fitts_a_ms: float = _p(12.8, "ms", "[R] Fitts' law (Shannon form) intercept: MacKenzie, HCI 7:91 (1992)")
    fitts_b_ms_per_bit: float = _p(94.7, "ms/bit", "[R] Fitts' law slope: MacKenzie, HCI 7:91 (1992)")
    min_movement_ms: float = _p(150.0, "ms", "[EST] 100-200 ms: the shortest voluntary (corrective) submovement; "
                                             "Fitts' intercept alone would allow near-instant jerks")
    endpoint_sd_per_width: float = _p(1 / 4.133, "1", "endpoint sd per effective target width, W_e = 4.133 sd "
                                                      "(MacKenzie 1992): with the Fitts movement time this makes "
                                                      "the endpoint noise signal dependent (sd ~ amplitude at a "
                                                      "given time)")
    slow_phase_start: float = _p(0.75, "1", "reach profile: slow final phase from ~75% of the movement time: "
                                            "Jeannerod, J Mot Behav 16:235 (1984)")
    slow_phase_distance: float = _p(0.1, "1", "[EST] 0.05-0.15: fraction of the amplitude covered in the slow "
                                              "final phase")
    peak_hand_speed: float = _p(1.0, "m/s", "[EST] peak hand speed, 1.0 (0.5-1.5) m/s")
    peak_wrist_speed: float = _p(3.0, "rad/s", "[EST] 2-4 rad/s: peak hand rotation speed in careful manipulation")
    settle_speed: float = _p(0.03, "m/s", "[EST] 0.02-0.05 m/s: the seen hand counts as stopped below this "
                                          "speed; a movement's end is judged (and corrected) once it stopped")
    visual_integration_ms: float = _p(150.0, "ms", "[EST] 100-200 ms: the seen hand's position and speed are "
                                                   "averaged over this window (temporal integration of vision)")
    visual_hold_integration_ms: float = _p(400.0, "ms", "[EST] 300-500 ms: while holding still the operator judges "
                                                        "where the robot hand is from what she saw since it stopped, "
                                                        "up to this long (not from its jitter)")
    max_push_past_mm: float = _p(20.0, "mm", "[EST] 10-30 mm: kinesthetic: how far ahead of the robot hand her "
                                             "corrections take the operator's hand (her grip and arm stretch at "
                                             "~10 N); beyond it she no longer adds corrections")
    max_push_past_deg: float = _p(10.0, "deg", "[EST] 5-15 deg: the same for orientation")
    press_force_n: float = _p(20.0, "N", "[EST] 10-40 N: kinesthetic: the most she pushes a held part into "
                                         "what it is meant to go into (``Phase.meta['press']``, not a search: a "
                                         "plug into its socket, a peg into its hole): there her hand leads the "
                                         "blocked robot hand by up to this over ``arm_stiffness_n_per_m`` "
                                         "instead of ``max_push_past_mm``. Well within what people exert when an "
                                         "insertion needs it: 94-184 N peak axial force inserting 6-16 mm hoses, "
                                         "45-93% of their maximum (Ergonomics 57:1416, 2014)")
    search_press_mm: float = _p(1.0, "mm", "[EST] 0.5-3 mm: feeling for an opening with a held part (a peg "
                                           "on the board round its hole, ``Phase.meta['search']``): her hand "
                                           "goes at most this far below the blocked robot hand, a light press "
                                           "(kinesthetic: 0.5 N through her 500 N/m hand stiffness), the "
                                           "0.5-0.64 N people use when feeling a smooth surface for a "
                                           "recessed target (Smith, Gosselin & Houde, Exp Brain Res 144:211, 2002)")
    near_object_mm: float = _p(100.0, "mm", "[EST] 50-150 mm: a free move that brings the hand from farther away "
                                            "to within this distance of a seen object keeps to the phase's "
                                            "speed, as a carrying move does: the hand slows as it nears what "
                                            "it is to touch (reaches towards an object end in a longer slow "
                                            "phase than reaches into free space, Jeannerod 1984; "
                                            "Marteniuk et al., Can J Psychol 41:365, 1987); 0 = free moves at "
                                            "the human limits everywhere")
    rot_tol_deg: float = _p(4.5, "deg", "[EST] 3-6 deg: orientation error a person accepts as on target")
    finger_close_time_s: float = _p(0.5, "s", "[EST] 0.3-0.7 s: closing the hand from open to the pinch, the "
                                              "grasp component of a reach (Jeannerod 1984)")
    finger_approach_tau_ms: float = _p(100.0, "ms", "[EST] 50-150 ms: fingers slow down into their planned closure, "
                                                    "the speed falling with the remaining distance over this time "
                                                    "constant (the decelerating end of the grasp component, "
                                                    "Jeannerod 1984)")
    collision_detect_n: float = _p(1.0, "N", "[EST] 0.5-2 N: an unexpected contact force on the robot hand, felt "
                                             "through the hand-over-hand grip (reflex latency), at which a "
                                             "kinesthetic teacher stops pushing and looks again")
    touch_force_n: float = _p(0.2, "N", "[EST] 0.1-0.3 N: fingertip normal force felt (kinesthetic) or seen "
                                        "(video: a visible touch) as contact")
    grip_force_time_constant_ms: float = _p(100.0, "ms", "[EST] 70-130 ms: time constant of the felt-force loop; the "
                                                         "grip force reaches its target within ~3 of them, the "
                                                         "0.2-0.4 s loading phase of a precision grip (Johansson & "
                                                         "Westling 1984)")
    grip_stiffness_prior_n: float = _p(30.0, "N", "[EST] 10-50 N per unit closure: the operator's first guess of how "
                                                  "much force a finger gains per unit of further flexion at contact, "
                                                  "refined from what is felt")
    grip_stiffness_learn_rate: float = _p(0.05, "1", "[EST] 0.02-0.1 per control tick (a time constant of 0.1-0.5 s "
                                                     "at 100 Hz): how fast the estimate of a finger's force per "
                                                     "flexion follows what is felt, once 0.05 closure units past "
                                                     "the contact")
    grip_stiffness_range: float = _p(10.0, "1", "[EST] 5-20: the felt force per flexion she believes lies within "
                                                "a factor 2 below and this factor above grip_stiffness_prior_n "
                                                "(a reading outside it is a transient, not the finger)")
    flex_stall_window: float = _p(0.2, "1", "[EST] 0.1-0.3 closure units (~5-8 mm of fingertip travel): the "
                                            "further flexion over which a finger pressing an object judges "
                                            "whether pressing on still raises the felt force")
    flex_stall_gain_n: float = _p(7.5, "N", "[EST] 5-10 N per unit closure, a quarter of grip_stiffness_prior_n: "
                                            "a felt force that grows less than this per further flexion means the "
                                            "finger slides over the object instead of pressing it, and she stops "
                                            "flexing it further")
    contact_integration_ms: float = _p(30.0, "ms", "[EST] 20-40 ms: contact forces are felt (or seen) averaged "
                                                   "over this window, not from one instant")
    force_jnd: float = _p(0.1, "1", "[R] Weber fraction of force perception, 7-12%: Jones, Exp Brain Res (1989); a "
                                    "felt force within it of the target counts as reached")
    grip_safety_margin: float = _p(1.25, "1", "[R] grip force over the slip force with touch intact, 1.1-1.4: "
                                              "Westling & Johansson (1984); middle of the range")
    open_loop_grip_factor: float = _p(2.3, "1", "grip force without touch / force feedback over the force used "
                                                "with it, 6.8 N vs 3.0 N: Heijnsdijk et al., Surg Endosc (2004); "
                                                "Wagner & Howe, Presence 16(3) (2007)")
    human_finger_stiffness_n_per_mm: float = _p(0.5, "N/mm", "[EST] 0.2-0.8 N/mm: stiffness of an active human "
                                                             "fingertip in a pinch; the VR operator who means to "
                                                             "squeeze with a force F flexes F / stiffness beyond "
                                                             "the seen contact (see grip.py)")
    squeeze_time_s: float = _p(0.3, "s", "[EST] 0.2-0.4 s: duration of the grip-force rise of a precision grip "
                                         "(loading phase, Johansson & Westling 1984)")
    move_and_wait: bool = _p(True, "bool", "strategy under delay: each open-loop move is followed by a wait of one "
                                           "loop delay: Ferrell, IEEE Trans HFE 6:24 (1965)")
    # ------------------------------------------------------------------ kinesthetic coupling
    arm_stiffness_n_per_m: float = _p(500.0, "N/m", "[R] human hand endpoint stiffness in posture, ~200-800 N/m: "
                                                    "Mussa-Ivaldi, Hogan & Bizzi, J Neurosci 5:2732 (1985); middle")
    arm_damping_ns_per_m: float = _p(20.0, "N s/m", "[EST] 10-30 N s/m: hand endpoint viscosity, order of Tsuji "
                                                    "et al., Biol Cybern 72:475 (1995)")
    wrist_stiffness_nm_per_rad: float = _p(5.0, "N m/rad", "[EST] 2-8 N m/rad: rotational stiffness of the hand "
                                                           "holding the robot hand (wrist + forearm)")
    wrist_damping_nms_per_rad: float = _p(0.3, "N m s/rad", "[EST] 0.1-0.5 N m s/rad: its viscosity")
    arm_internal_model: float = _p(1.0, "1", "[EST] 0-1: fraction of the robot arm's inertia the operator's "
                                             "feedforward compensates once adapted to it (internal models: "
                                             "Shadmehr & Mussa-Ivaldi, J Neurosci 14:3208, 1994); 0 = none")
    max_hand_force_n: float = _p(60.0, "N", "[EST] 40-80 N: the largest force the operator's hand exerts on the "
                                            "robot hand (a sustained one-arm push or pull)")
    max_hand_torque_nm: float = _p(4.0, "N m", "[EST] 2-6 N m: the largest torque the operator's hand and wrist exert "
                                               "on it")
    reach_effort: float = _p(0.5, "1", "[EST] 0.3-0.7: the share of max_hand_force_n / max_hand_torque_nm a "
                                       "planned kinesthetic reach's peak acceleration of the arm may take; the rest "
                                       "is her reserve for the feedback that keeps the robot hand on her hand and "
                                       "for the arm's velocity-dependent forces (at 1.0 the peak saturates her "
                                       "wrench and the robot hand overshoots hers by 2-3 cm)")
    strap_stiffness_nm_per_rad: float = _p(2.0, "N m/rad", "[EST] 1-3 N m/rad: an active human finger's joint "
                                                           "stiffness (fingertip stiffness 0.2-0.8 N/mm, as "
                                                           "human_finger_stiffness_n_per_mm, times a 6-8 cm lever "
                                                           "squared) in series with a strap, per robot finger joint")
    strap_damping_nms_per_rad: float = _p(0.01, "N m s/rad", "[EST] 0.005-0.02 N m s/rad: its viscosity")
    # ------------------------------------------------------------------ task-level behaviour
    max_retries: int = _p(3, "1", "[EST] 2-4: re-approaches of a failed phase (slip, timeout) before giving up")
    give_up_s: float = _p(120.0, "s", "[EST] 60-180 s: demonstration time after which the operator gives up")
    outcome_wait_s: float = _p(2.0, "s", "[EST] 1-3 s: wait for the task to look done after the last phase, "
                                         "then retry")

    # ------------------------------------------------------------------ provenance
    preset_name: str = _p("default", "name", "the named preset (PRESETS) these parameters started from; "
                                             "overrides applied on top are the fields that differ from it. Set "
                                             "through a preset (operator.preset), never alone")

    def __post_init__(self):
        if self.preset_name not in PRESETS:
            raise ValueError(_unknown_preset(self.preset_name))

    # ------------------------------------------------------------------ helpers
    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    @classmethod
    def describe(cls) -> list[dict]:
        """One row per parameter: name, default, unit, source."""
        return [{"name": f.name, "default": f.default, "unit": f.metadata["unit"], "source": f.metadata["source"]}
                for f in fields(cls)]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def replace(self, **kw) -> OperatorParams:
        return self.from_overrides(kw, base=self)

    @classmethod
    def preset(cls, name: str) -> OperatorParams:
        """The parameters of preset ``name`` (:data:`PRESETS`); an unknown name lists the valid ones."""
        return cls.from_overrides(preset=name)

    @classmethod
    def from_overrides(cls, overrides: dict | None = None, base: OperatorParams | None = None,
                       preset: str | None = None) -> OperatorParams:
        """``{"operator.video_delay_ms": "0", "give_up_s": 60}`` -> params. Keys may carry the
        ``operator.`` prefix; values may be strings (converted to the field's type). A preset
        (``preset=`` or the key ``operator.preset``) is applied to ``base`` first, the other
        overrides on top."""
        base = base or cls()
        overrides = dict(overrides or {})
        named = [overrides.pop(k) for k in _PRESET_KEYS if k in overrides]
        if preset is not None:
            named.append(preset)
        if len(set(named)) > 1:
            raise ValueError(f"two operator presets given: {', '.join(map(repr, named))}")
        if named:
            if named[0] not in PRESETS:
                raise ValueError(_unknown_preset(named[0]))
            overrides = {**PRESETS[named[0]], **overrides, "preset_name": named[0]}
        if not overrides:
            return base
        types = {f.name: type(f.default) for f in fields(cls)}
        kw = {}
        for key, value in overrides.items():
            name = key[len(PREFIX):] if key.startswith(PREFIX) else key
            if name not in types:
                raise ValueError(f"unknown operator parameter {key!r}; valid: "
                                 + ", ".join(PREFIX + n for n in types))
            kw[name] = _convert(name, value, types[name])
        return dataclasses.replace(base, **kw)


def _convert(name: str, value, typ):
    try:
        if typ is str:
            return str(value)
        if typ is bool:
            if isinstance(value, str):
                v = value.strip().lower()
                if v in ("1", "true", "yes", "on"):
                    return True
                if v in ("0", "false", "no", "off"):
                    return False
                raise ValueError(value)
            return bool(value)
        if typ is int:
            f = float(value)
            if f != int(f):
                raise ValueError(value)
            return int(f)
        v = float(value)
        if v != v:
            raise ValueError(value)
        return v
    except (TypeError, ValueError):
        raise ValueError(f"operator parameter {PREFIX}{name} needs a {typ.__name__}, got {value!r}") from None


# ---------------------------------------------------------------------- presets as data
#: the tracking factor's fields (the headset's error terms; one place, for a rename of a field)
TRACKING_ERROR_FIELDS = ("tracking_offset_mm", "tracking_jitter_mm", "tracking_angle_error_deg", "tracking_dropout_p")

#: teleop human factor -> the overrides that make that one factor ideal (everything else default)
FACTORS: dict[str, dict[str, Any]] = {
    # the stereo video shows the scene as it is now
    "video_delay": {"video_delay_ms": 0.0},
    # the hand's motion reaches the robot at once (command_delay_ms includes the tracking delay)
    "command_delay": {"command_delay_ms": 0.0, "tracking_delay_ms": 0.0},
    # the headset reports the hand exactly: no position / joint-angle error, no dropouts
    "tracking_error": {name: 0.0 for name in TRACKING_ERROR_FIELDS},
    # the video is seen as well as the scene directly: true distances, no stereo depth error, the
    # direct view's yaw error (the head camera's viewpoint stays)
    "depth_perception": {"hmd_depth_scale": 1.0, "stereo_depth_error_mm": 0.0,
                         "video_rot_error_deg": OperatorParams.__dataclass_fields__["direct_rot_error_deg"].default},
    # touch: a haptic glove with no latency of its own
    "haptics": {"haptic_glove": True, "glove_latency_ms": 0.0},
}

#: preset name -> overrides of the default operator
PRESETS: dict[str, dict[str, Any]] = {
    "default": {},
    "ideal": {k: v for factor in FACTORS.values() for k, v in factor.items()},
}


#: override keys that select a preset (applied first, the other overrides on top)
_PRESET_KEYS = tuple(p + k for k in ("preset", "preset_name") for p in ("", PREFIX))


def _unknown_preset(name) -> str:
    return f"unknown operator preset {name!r}; valid operator presets: {', '.join(PRESETS)}"


__all__ = ["FACTORS", "PRESETS", "PREFIX", "TRACKING_ERROR_FIELDS", "OperatorParams"]
