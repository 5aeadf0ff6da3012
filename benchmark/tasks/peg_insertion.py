"""``peg_insertion``: move four pegs from a tray into the four holes of a board.

Mechanism. Four free cylindrical pegs stand on a tray. The board, clamped to the table, is built
from boxes around four square holes whose half-width is the peg radius plus ``clearance`` (1.5 mm
on the radius, docs/operator_model.md; ManiSkill's PegInsertionSide uses 3 mm), so a peg only goes in
when it is brought over the hole within the clearance and upright; the holes go down to the
table (``hole_depth`` deep). The pegs are carried in a pinch, held by friction only: the grip
force sets how much load the pads can hold before the peg slips out (weight, the jerk of the
transport, the scrape of the peg on the hole's rim). The skill, per peg: pinch it high, lift,
carry, servo its lower end over the hole and upright (``PegServo``), set it on the board and feel
for the hole with a light press along a spiral until it drops in (``PegSearch``: no one sees a
peg against its hole to the 1.5 mm of clearance), push it 15 mm in, open the fingers (the thumb
stays closed until the hand is up) and let it drop home.

Success: every hole holds a peg, upright, whose lower end is at least ``insert_frac`` of the
hole depth below the board's top. Failures: ``peg_dropped`` (a peg fell off the table), ``timeout``.
Randomisation: board centre x 0.60-0.64, y +-3 cm, yaw +-15 deg; tray centre x 0.44-0.48,
y +-3 cm, yaw +-10 deg; each peg +-6 mm on its tray slot, any yaw.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmark.sim.geometry import axis_angle_mat, mat_to_quat
from benchmark.sim.scene import TABLE_TOP

from .base import Phase, Pose, SceneState, Skill, Status, Task, TaskParams, register_task
from .common import GEOM, add_geom, add_object, set_free_pose, tilt_deg, top_grasp, uniform

N_PEGS = 4
SEARCH_SINK = 0.006      # m: the seat aims the peg end this far into the hole (blocked by the face until found)
PEG_COLORS = ((0.85, 0.3, 0.2, 1), (0.2, 0.6, 0.85, 1), (0.3, 0.75, 0.3, 1), (0.9, 0.75, 0.2, 1))


@dataclass
class PegInsertionParams(TaskParams):
    peg_radius: float = 0.010            # m, 20 mm round peg (estimate; ManiSkill samples 10-25 mm radii)
    peg_length: float = 0.08             # m (estimate; ManiSkill samples 85-125 mm)
    peg_density: float = 2700.0          # kg/m^3, machined aluminium pegs (68 g each)
    peg_friction: float = 0.8            # anodised aluminium vs fingertip pad / wood (estimate 0.5-1.0)
    clearance: float = 0.0015            # m on the radius (docs/operator_model.md)
    hole_depth: float = 0.04             # m, board thickness: holes go through to the table (estimate)
    hole_spacing: float = 0.06           # m, centre distance of the holes along the board (estimate)
    slot_spacing: float = 0.06           # m, distance of the pegs on the tray (estimate)
    tray_thickness: float = 0.01         # m (estimate)
    insert_frac: float = 2.0 / 3.0       # inserted to >= this fraction of the hole depth (task definition)
    upright_deg: float = 15.0            # an inserted peg is tilted less than this (deg)
    max_duration_s: float = 75.0         # episode timeout (s)


@register_task
class PegInsertion(Task):
    name = "peg_insertion"
    Params = PegInsertionParams
    description = "insert four pegs from a tray into a board with four holes (1.5 mm clearance)"

    # -------------------------------------------------------------- scene
    def build(self, spec, hand):
        p = self.params
        w = p.peg_radius + p.clearance                    # hole half-width
        self.hole_half = w
        span = (N_PEGS - 1) * p.hole_spacing
        bx = 0.04                                          # board half-depth (x)
        by = span / 2 + w + 0.02                           # board half-length (y)
        h = p.hole_depth
        board = spec.worldbody.add_body(name="board", pos=[0.62, 0.0, TABLE_TOP], mocap=True)
        wood = (0.72, 0.55, 0.35, 1)
        # front and back strips, then the pieces between and beyond the holes
        add_geom(board, "board_front", GEOM.mjGEOM_BOX, ((bx - w) / 2, by, h / 2), wood, pos=((bx + w) / 2, 0, h / 2))
        add_geom(board, "board_back", GEOM.mjGEOM_BOX, ((bx - w) / 2, by, h / 2), wood, pos=(-(bx + w) / 2, 0, h / 2))
        self.hole_local = np.array([[0.0, (k - (N_PEGS - 1) / 2) * p.hole_spacing] for k in range(N_PEGS)])
        edges = [-by] + [y for _, yc in self.hole_local for y in (yc - w, yc + w)] + [by]
        for i in range(0, len(edges), 2):
            y0, y1 = edges[i], edges[i + 1]
            add_geom(board, f"board_sep{i // 2}", GEOM.mjGEOM_BOX, (w, (y1 - y0) / 2, h / 2), wood,
                     pos=(0, (y0 + y1) / 2, h / 2))
        tray = spec.worldbody.add_body(name="tray", pos=[0.46, 0.0, TABLE_TOP], mocap=True)
        ty = (N_PEGS - 1) * p.slot_spacing / 2 + 0.03
        add_geom(tray, "tray", GEOM.mjGEOM_BOX, (0.035, ty, p.tray_thickness / 2), (0.3, 0.32, 0.36, 1),
                 pos=(0, 0, p.tray_thickness / 2))
        mass = p.peg_density * np.pi * p.peg_radius**2 * p.peg_length
        for k in range(N_PEGS):
            b = add_object(spec, f"peg{k}", (0.46, 0.0, 0.1 + k * 0.1))
            add_geom(b, f"peg{k}", GEOM.mjGEOM_CYLINDER, (p.peg_radius, p.peg_length / 2), PEG_COLORS[k], mass=mass,
                     friction=(p.peg_friction, 0.005, 0.0001))

    def bind(self, model):
        self.peg_ids = [model.body(f"peg{k}").id for k in range(N_PEGS)]
        self.board_mocap = int(model.body_mocapid[model.body("board").id])
        self.tray_mocap = int(model.body_mocapid[model.body("tray").id])

    def reset(self, model, data, rng):
        p = self.params
        board_xy = uniform(rng, (0.60, -0.03), (0.64, 0.03))
        board_yaw = rng.uniform(-np.radians(15), np.radians(15))
        tray_xy = uniform(rng, (0.44, -0.03), (0.48, 0.03))
        tray_yaw = rng.uniform(-np.radians(10), np.radians(10))
        data.mocap_pos[self.board_mocap] = (*board_xy, TABLE_TOP)
        data.mocap_quat[self.board_mocap] = mat_to_quat(axis_angle_mat((0, 0, 1), board_yaw))
        data.mocap_pos[self.tray_mocap] = (*tray_xy, TABLE_TOP)
        data.mocap_quat[self.tray_mocap] = mat_to_quat(axis_angle_mat((0, 0, 1), tray_yaw))
        Rb = axis_angle_mat((0, 0, 1), board_yaw)[:2, :2]
        Rt = axis_angle_mat((0, 0, 1), tray_yaw)[:2, :2]
        self.holes = board_xy + self.hole_local @ Rb.T
        self.board_yaw = board_yaw
        z = TABLE_TOP + p.tray_thickness + p.peg_length / 2 + 0.0005
        for k in range(N_PEGS):
            slot = np.array([0.0, (k - (N_PEGS - 1) / 2) * p.slot_spacing])
            xy = tray_xy + slot @ Rt.T + uniform(rng, (-0.006, -0.006), (0.006, 0.006))
            set_free_pose(model, data, f"peg{k}", (*xy, z), yaw=rng.uniform(-np.pi, np.pi))
        self.board_top = TABLE_TOP + p.hole_depth

    # -------------------------------------------------------------- evaluation
    def peg_bottom(self, data, k) -> np.ndarray:
        b = self.peg_ids[k]
        return data.xpos[b] - data.xmat[b].reshape(3, 3)[:, 2] * (self.params.peg_length / 2) * np.sign(
            data.xmat[b][8] or 1.0)

    def inserted(self, data) -> np.ndarray:
        """Per hole: does it hold an upright peg inserted to depth?"""
        p = self.params
        depth = self.board_top - p.insert_frac * p.hole_depth
        out = np.zeros(N_PEGS, dtype=bool)
        for k, b in enumerate(self.peg_ids):
            if tilt_deg(data.xmat[b].reshape(3, 3)) > p.upright_deg:
                continue
            bottom = self.peg_bottom(data, k)
            if bottom[2] > depth + 1e-4:
                continue
            d = np.linalg.norm(self.holes - bottom[:2], axis=1)
            if d.min() < self.hole_half:
                out[int(np.argmin(d))] = True
        return out

    def status(self, model, data, t):
        for b in self.peg_ids:
            if data.xpos[b][2] < TABLE_TOP - 0.05:
                return Status.failure("peg_dropped")
        if self.inserted(data).all():
            return Status.success()
        return Status.running()

    def perceive(self, model, data):
        tcp = model.site("tcp").id
        objects = {f"peg{k}": self.body_pose(model, data, f"peg{k}") for k in range(N_PEGS)}
        for k in range(N_PEGS):
            objects[f"hole{k}"] = Pose(np.array([*self.holes[k], self.board_top]), np.array([1.0, 0, 0, 0]))
        objects["hand"] = Pose(data.site_xpos[tcp].copy(), mat_to_quat(data.site_xmat[tcp].reshape(3, 3)))
        ins = self.inserted(data)
        values = {f"hole{k}_filled": float(ins[k]) for k in range(N_PEGS)}
        values.update(peg_length=self.params.peg_length, peg_radius=self.params.peg_radius,
                      hole_depth=self.params.hole_depth)
        return SceneState(objects, values)

    # -------------------------------------------------------------- plan
    def skill(self, scene: SceneState, hand) -> Skill:
        L = scene.values["peg_length"]
        rot = top_grasp(0.0)
        close = np.array([1.0, 1.0, 1.0, 0.0, 0.0])
        grip = np.array([4.0, 2.0, 2.0, 0.0, 0.0])
        # the opposed thumb meets a 20 mm peg ~3 cm below the fingers: pinch high, 12 mm under the top,
        # so that the fingertips stay above the board while the peg goes in
        grip_below_top = 0.012
        carry_z = TABLE_TOP + 0.2
        insert_depth = 0.375 * scene.values["hole_depth"]     # peg end below the board top at release
        thumb_only = np.array([1.0, 0.0, 0.0, 0.0, 0.0])
        phases: list[Phase] = []
        # nearest-first: peg k goes to hole k (both rows are ordered along y)
        for k in range(N_PEGS):
            if scene.values[f"hole{k}_filled"] > 0.5:
                # a re-plan (a retry) leaves the pegs already home alone: their release would open the
                # hand on the peg it may hold now
                continue
            peg0 = scene.objects[f"peg{k}"].pos
            top0 = peg0 + np.array([0, 0, L / 2])
            grasp = top0 - np.array([0, 0, grip_below_top])
            hole = scene.objects[f"hole{k}"].pos

            def done_k(s: SceneState, k=k) -> bool:
                return s.values[f"hole{k}_filled"] > 0.5

            def skip(p, k=k) -> bool:
                return p.scene.values[f"hole{k}_filled"] > 0.5

            # the offset a servo integrates is the arm's droop in free air: the seat (on the board,
            # held by its friction) and the insert (in the hole, held by its walls) start without it
            search = PegSearch(PegServo(k, hole, L), sink=SEARCH_SINK)
            nominal = (np.array([*hole[:2], carry_z]), rot)

            def aligned(pc, k=k, hole=hole) -> bool:
                return bool(np.linalg.norm(peg_end(pc.scene, k, L)[:2] - hole[:2]) < 0.0008)

            phases += [
                Phase(f"approach{k}", grasp + [0, 0, 0.08], rot, tol=0.01, speed=0.3, skip_if=skip),
                Phase(f"descend{k}", grasp, rot, tol=0.005, speed=0.12, skip_if=skip),
                Phase(f"grasp{k}", grasp, rot, closure=close, tol=0.006, timeout_s=2.0, skip_if=skip),
                Phase(f"squeeze{k}", grasp, rot, closure=close, grip_force=grip, hold_s=0.3, skip_if=skip),
                Phase(f"lift{k}", np.array([*grasp[:2], carry_z]), rot, closure=close, grip_force=grip, speed=0.15,
                      tol=0.01, skip_if=skip),
                Phase(f"carry{k}", np.array([*hole[:2], carry_z]) + (grasp - peg0)[[0, 1, 2]] * [1, 1, 0], rot,
                      closure=close, grip_force=grip, speed=0.2, tol=0.01, skip_if=skip),
                Phase(f"align{k}", *nominal, closure=close, grip_force=grip, speed=0.08, tol=0.004,
                      hold_s=0.3, update=PegServo(k, hole, L).to(0.01), done=aligned, skip_if=skip),
                # down onto the board, pressing lightly, feeling for the hole in a spiral until the peg
                # drops in (``PegSearch``)
                Phase(f"seat{k}", *nominal, closure=close, grip_force=grip, speed=0.02, tol=0.001,
                      timeout_s=search.period + 1.0, update=search, done=search.done, skip_if=skip,
                      meta={"press": True, "search": True}),
                # into the hole far enough that its walls keep the peg upright, then let go with the
                # fingers (the opened thumb would hang into the board, it opens once the hand is up)
                Phase(f"insert{k}", *nominal, closure=close, grip_force=grip, speed=0.04, tol=0.004,
                      update=PegServo(k, hole, L).to(-insert_depth), skip_if=skip, meta={"press": True}),
                # done once the peg has dropped home (or after a second: the runner only times a phase
                # out while its target is not reached)
                Phase(f"release{k}", *nominal, closure=thumb_only, tol=0.01, timeout_s=1.5,
                      update=lambda s: (s.objects["hand"].pos, s.objects["hand"].mat),
                      done=lambda pc, f=done_k: f(pc.scene) or pc.phase_time > 1.0, meta={"relax": True}),
                Phase(f"retreat{k}", np.array([*hole[:2], carry_z]), rot, closure=thumb_only, speed=0.2, tol=0.015),
            ]
        return Skill(phases)



def peg_end(scene: SceneState, k: int, length: float) -> np.ndarray:
    """Lower end of peg ``k`` (perceived)."""
    peg = scene.objects[f"peg{k}"]
    axis = peg.mat[:, 2] * (1.0 if peg.mat[2, 2] >= 0 else -1.0)
    return peg.pos - axis * (length / 2)


class PegServo:
    """Brings peg ``k``'s lower end over ``hole`` (xy) at ``dz`` above the board's top, upright, from
    the perceived hand and peg poses (the peg as it sits in the hand now). The hand is turned about
    the tcp by the rotation that makes the peg's axis vertical (a peg tilted in the grasp by more
    than clearance / depth jams on the rim). Across xy the correction is integrated: the arm's joint
    servos leave a steady offset of a millimetre or two (the fingers' weight), as large as the
    clearance; the integral is bounded so that a peg caught on the rim is not pushed sideways with
    the arm's full stiffness."""

    def __init__(self, k: int, hole: np.ndarray, length: float, gain: float = 0.3,
                 max_offset: float = 0.004, max_tilt: float = np.radians(15.0)):
        self.k, self.hole, self.length = k, np.asarray(hole, dtype=float), length
        self.gain, self.max_offset, self.max_tilt = gain, max_offset, max_tilt
        self.offset = np.zeros(2)

    def upright(self, scene: SceneState) -> tuple[np.ndarray, np.ndarray]:
        """(3,) the peg's lower end and (3, 3) the hand's rotation once the hand is turned (about the
        tcp) to stand the peg upright."""
        hand = scene.objects["hand"]
        peg = scene.objects[f"peg{self.k}"]
        axis = peg.mat[:, 2] * (1.0 if peg.mat[2, 2] >= 0 else -1.0)
        c = np.cross(axis, [0.0, 0.0, 1.0])
        sin = np.linalg.norm(c)
        turn = np.eye(3) if sin < 1e-6 else axis_angle_mat(c / sin, min(np.arcsin(min(sin, 1.0)), self.max_tilt))
        return hand.pos + turn @ (peg_end(scene, self.k, self.length) - hand.pos), turn @ hand.mat

    def target(self, scene: SceneState, dz: float, integrate: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """tcp pose that puts the (uprighted) peg end ``dz`` above the hole's top."""
        end, rot = self.upright(scene)
        err = self.hole + np.array([0.0, 0.0, dz]) - end
        if integrate:
            self.offset = np.clip(self.offset + self.gain * err[:2], -self.max_offset, self.max_offset)
        return scene.objects["hand"].pos + err + np.array([*self.offset, 0.0]), rot

    def to(self, dz: float):
        """A ``Phase.update`` to ``dz`` above the hole, integrating the offset."""
        return lambda scene: self.target(scene, dz, integrate=True)


class PegSearch:
    """``Phase.update`` and ``done`` of a seat: the peg's lower end goes down onto the board over the
    hole as seen, aimed ``sink`` into it. The operator sees the peg against the hole no better than
    her relative judgement allows (an error of a millimetre or two, against 1.5 mm of clearance), so
    she feels for it, as people do with a peg or a plug: from when the peg end is seen within
    ``rest`` of the face she moves it along an Archimedean spiral about the hole as seen, ``pitch``
    per turn (under twice the clearance, so that no place is skipped), at ``speed`` along the path,
    out to ``r_max`` and round again. The phase marks the search (``meta["search"]``), so her press
    stays light (``OperatorParams.search_press_mm``). Once the peg end is seen ``drop`` below the
    face it has dropped into the hole: the search stops, the target is the hand where it is (a
    peg that slid deeper in the pinch is not pulled back up), and :meth:`done` is true. Time is the
    scene's (``SceneState.t``), so the spiral is the same whoever calls it how often."""

    def __init__(self, servo: PegServo, sink: float, pitch: float = 0.001, speed: float = 0.004,
                 r_max: float = 0.004, rest: float = 0.003, drop: float = 0.003):
        self.servo, self.sink, self.pitch, self.speed, self.r_max = servo, sink, pitch, speed, r_max
        self.rest, self.drop = rest, drop
        self.t_rest: float | None = None
        self.dropped = False

    @property
    def period(self) -> float:
        """s to run the spiral out to ``r_max`` (arc length b theta^2 / 2 at r = b theta = r_max)."""
        return 0.5 * self.r_max**2 / (self.pitch / (2 * np.pi)) / self.speed

    def spiral(self, t: float) -> np.ndarray:
        """(2,) the search point's offset from the hole's centre (m) at time ``t``: r = b theta with
        b = pitch / 2 pi, at arc length s = b theta^2 / 2 travelled at ``speed`` since the rest."""
        if self.t_rest is None:
            return np.zeros(2)
        b = self.pitch / (2 * np.pi)
        s = self.speed * (max(t - self.t_rest, 0.0) % self.period)
        theta = np.sqrt(2 * s / b)
        return b * theta * np.array([np.cos(theta), np.sin(theta)])

    def __call__(self, scene: SceneState) -> tuple[np.ndarray, np.ndarray]:
        # the servo's target without its free-air offset (never integrated here), from one uprighting
        end, rot = self.servo.upright(scene)
        hole = self.servo.hole
        pos = scene.objects["hand"].pos + (hole + np.array([0.0, 0.0, -self.sink]) - end)
        depth = hole[2] - end[2]
        self.dropped = self.dropped or depth > self.drop
        if self.dropped:            # hold where it is: never pull a peg that went deeper back up
            return scene.objects["hand"].pos.copy(), rot
        if self.t_rest is None and depth > -self.rest:
            self.t_rest = scene.t
        pos[:2] += self.spiral(scene.t)
        return pos, rot

    def done(self, pc) -> bool:
        return self.dropped
