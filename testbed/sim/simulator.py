"""Step a built world: per physics step the firmware of every robot reads its encoders,
runs its PI loop and drives its wheels in torque mode; per control tick the simulator
reports the state that the runner records and the agents' sensors see."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robot.firmware import Firmware, FirmwareParams
from ..robot.sensors import Gyro, encoder_counts
from ..scenario.schema import Scenario
from .contacts import ContactTracker
from .world import World, build_world, p, yaw_from_quaternion


@dataclass
class TickState:
    """Everything observable at the end of one control tick. Arrays are per robot (axis 0)."""

    tick: int
    t_s: float
    pose: np.ndarray             # (N, 3) true [x, y, yaw] in the arena frame [m, m, rad]
    velocity: np.ndarray         # (N, 3) true [vx, vy, yaw rate] [m/s, m/s, rad/s]
    wheel_speed_radps: np.ndarray  # (N, 2) true side wheel speeds [left, right]
    torque_nm: np.ndarray        # (N, 2) motor torque applied in the last physics step
    duty: np.ndarray             # (N, 2)
    at_limit_frac: np.ndarray    # (N,) fraction of this tick's physics steps with a side at its limit
    counts: np.ndarray           # (N, 2) encoder counts (int64)
    gyro_radps: np.ndarray       # (N,) mean gyro reading over the tick
    gyro_samples: np.ndarray     # (N, substeps) every gyro reading of the tick [rad/s]
    ref: np.ndarray              # (N, 2) saturated (v, omega) the firmware is tracking
    watchdog_tripped: np.ndarray  # (N,) bool
    contacts: list               # ContactEvent objects that began this tick


def _side_shafts(fl, rl, fr, rr) -> tuple:
    """(left angle, right angle, left speed, right speed) of the motor shafts from the four
    wheels' joint states: each side's shaft is the mean of its two chained wheels."""
    return (fl[0] + rl[0]) / 2, (fr[0] + rr[0]) / 2, (fl[1] + rl[1]) / 2, (fr[1] + rr[1]) / 2


def _chained_forces(torque: list) -> list:
    """A side's torque shared by its two chained wheels [fl, rl, fr, rr]."""
    hl, hr = torque[0] / 2.0, torque[1] / 2.0
    return [hl, hl, hr, hr]


def _wheel_forces(torque: list) -> list:
    """A two-wheel robot's motors drive their one wheel each, whole."""
    return torque


def _wheel_shafts(left, right) -> tuple:
    """The same from a two-wheel robot's joint states: each motor turns its own wheel."""
    return left[0], right[0], left[1], right[1]


class Simulator:
    """The PyBullet world with the robots' firmware. Deterministic given the scenario and seed."""

    def __init__(self, scn: Scenario, rng: np.random.Generator | None = None):
        self.scn = scn
        self.world: World = build_world(scn)
        self.cid = self.world.client
        self.n = len(scn.robots)
        self.dt = scn.physics_dt_s
        self.substeps = scn.substeps
        g = self.world.geometry
        models = [r.model for r in scn.robots]
        self.fw = Firmware(FirmwareParams.from_models(models), g.wheel_radius_m, self.dt)
        rng = rng if rng is not None else np.random.default_rng(np.random.SeedSequence(scn.seed).spawn(1)[0])
        self.gyro = Gyro(
            np.array([m.gyro.bias_radps for m in models]),
            np.array([m.gyro.noise_density_radps_rthz for m in models]),
            np.array([m.gyro.bias_walk_radps_rts for m in models]),
            self.dt, rng,
        )
        self.contacts = ContactTracker(self.world)
        # One drive train per world (build_world refuses a mix): four chained wheels or two.
        self._chained = len(self.world.wheel_joints[0]) == 4
        self._shafts = _side_shafts if self._chained else _wheel_shafts
        self._forces = _chained_forces if self._chained else _wheel_forces
        self.step_count = 0
        self.tick = 0
        self._read_wheels()

    @property
    def t_s(self) -> float:
        return self.step_count * self.dt

    def set_command(self, i: int, v_mps: float, omega_radps: float) -> None:
        """Deliver a fresh (v, omega) command to robot i's firmware now."""
        self.fw.set_command(i, float(v_mps), float(omega_radps), self.t_s)

    def step_tick(self) -> TickState:
        """Advance one control tick (physics.hz / control_hz physics steps).

        Per physics step the loop makes the fewest PyBullet calls the API allows (it has no
        call that reads or drives several bodies: one per robot to drive its wheels, one
        to read them, one for the gyro's rate) and one compiled call for every robot's
        encoders, firmware and motors; the gyro noise and the tick's bookkeeping are done once
        per tick, for all its steps at once. The loop is written once per drive train, so that
        neither pays a per-step test for the other's torque layout."""
        fw, substeps = self.fw, self.substeps
        fw.plan(np.arange(self.step_count, self.step_count + substeps) * self.dt)
        rates = self._physics_steps()
        self.step_count += substeps
        gyro = np.ascontiguousarray(self.gyro.sample_block(np.array(rates).reshape(substeps, self.n)).T)  # (N, S), summed as before
        self.tick += 1
        pose, vel = self._poses()
        return TickState(
            tick=self.tick, t_s=self.t_s, pose=pose, velocity=vel,
            wheel_speed_radps=self._speeds.copy(), torque_nm=fw.torque_nm.copy(), duty=fw.duty.copy(),
            at_limit_frac=fw.at_limit_steps.any(axis=2).sum(axis=0) / self.substeps,
            counts=self.counts(),
            gyro_radps=gyro.mean(axis=1), gyro_samples=gyro, ref=fw.ref_mps[-1], watchdog_tripped=fw.tripped[-1],
            contacts=self.contacts.update(self.t_s),
        )

    def _physics_steps(self) -> list:
        """The tick's physics steps; returns every step's yaw rates. The drive train decides two
        things, chosen once per world: how a motor's torque reaches its wheels (``_forces``) and
        what its encoder reads (``_shafts``)."""
        cid, robots, joints = self.cid, self.world.robots, self.world.wheel_joints
        set_torques, step, joint_states, base_velocity = (p.setJointMotorControlArray, p.stepSimulation,
                                                          p.getJointStates, p.getBaseVelocity)
        torque_mode, control, array, forces, shafts = p.TORQUE_CONTROL, self.fw.control, np.array, self._forces, self._shafts
        rates = []
        angles, speeds = self._angles, self._speeds
        for k_step in range(self.substeps):
            torque = control(k_step, angles, speeds).tolist()
            for k, body in enumerate(robots):
                set_torques(body, joints[k], torque_mode, forces=forces(torque[k]), physicsClientId=cid)
            step(physicsClientId=cid)
            wheels = []
            for k, body in enumerate(robots):
                wheels.append(shafts(*joint_states(body, joints[k], physicsClientId=cid)))
                rates.append(base_velocity(body, physicsClientId=cid)[1][2])
            w = array(wheels)
            angles, speeds = w[:, :2], w[:, 2:]
        self._angles, self._speeds = angles, speeds
        return rates

    def _read_wheels(self) -> None:
        cid, wheels, shafts = self.cid, [], self._shafts
        for k, body in enumerate(self.world.robots):
            wheels.append(shafts(*p.getJointStates(body, self.world.wheel_joints[k], physicsClientId=cid)))
        w = np.array(wheels)
        self._angles, self._speeds = w[:, :2], w[:, 2:]  # views, as step_tick keeps them

    def _poses(self) -> tuple[np.ndarray, np.ndarray]:
        cid = self.cid
        pose = np.empty((self.n, 3))
        vel = np.empty((self.n, 3))
        for k, body in enumerate(self.world.robots):
            pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
            lin, ang = p.getBaseVelocity(body, physicsClientId=cid)
            pose[k] = (pos[0], pos[1], yaw_from_quaternion(orn))
            vel[k] = (lin[0], lin[1], ang[2])
        return pose, vel

    def poses(self) -> np.ndarray:
        """(N, 3) true [x, y, yaw] now."""
        return self._poses()[0]

    def counts(self) -> np.ndarray:
        """(N, 2) encoder counts [left, right] now."""
        return encoder_counts(self._angles, self.fw.r, self.fw.p.counts_per_m)

    def close(self) -> None:
        self.world.close()
