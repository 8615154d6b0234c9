"""The simulated hardware: MuJoCo FR5 + probe on a six-axis F/T sensor + a syringe-driven phantom.

``World`` steps the physics at 1 kHz and samples the F/T sensor on every step (noise and bias as a
real sensor's). It implements the FR5 emulator's ``ArmBackend`` protocol (joint servo targets in,
joints and F/T out), so the emulator serves it over the controller's TCP protocol exactly as it
serves the kinematic arm. Ground truth (true contact force, surface height, volumes) comes from
:meth:`World.truth`, for scoring only.

Phantom mechanics (both scenes): the phantom body sits on a vertical slide joint whose spring is
the equilibrium stiffness and whose spring reference is lifted by the syringe volume; a Maxwell
branch (stiffness ``maxwell_k``, relaxation ``maxwell_tau_s``) on the same joint gives the
viscoelastic overshoot and relaxation of the pad or gel. Numbers: ``models/README.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from sim_phantom.blind_poses import BlindPose, start_T_world
from sim_phantom.syringe import NS_PER_S, Syringe, SyringeSchedule
from sim_phantom.ultrasound.scene import UsScene

MODEL_DIR = Path(__file__).resolve().parent / 'models'
SCENES = {'force_bench': 'force_bench.xml', 'bladder_phantom': 'bladder_phantom.xml'}
HOME_KEY = 'home'
ARM_JOINTS = ('j1', 'j2', 'j3', 'j4', 'j5', 'j6')
DT_S = 0.001


class WorldError(ValueError):
    """Unknown scene or invalid world configuration."""


LUMEN_ASPECT = (1.3, 1.0, 0.9)   # the phantom lumen's radii ratios x : y : z


@dataclass(frozen=True)
class PhantomMechanics:
    """Lumped mechanics of the phantom on its slide joint (SI units)."""

    joint: str                  # slide joint of the phantom body
    surface_site: str           # site on the contact surface
    maxwell_k_n_per_m: float    # Maxwell branch stiffness
    maxwell_tau_s: float        # Maxwell branch relaxation time
    lift_m_per_ml: float        # surface lift per mL in the syringe line
    reference_ml: float         # line volume at which the surface is at its model position
    lumen_geom: str = ''        # ellipsoid imaged as the lumen ('' = none)
    tissue_geom: str = ''       # box imaged as the tissue block ('' = tissue fills the half-space)
    lumen_aspect: tuple[float, float, float] = LUMEN_ASPECT


@dataclass(frozen=True)
class FtNoise:
    """F/T sensor errors, per axis: white noise at 1 kHz, a per-session bias, a slow drift."""

    force_sd_n: float = 0.022
    torque_sd_nm: float = 0.0006
    bias_force_sd_n: float = 0.3
    bias_torque_sd_nm: float = 0.01
    drift_force_n_per_sqrt_s: float = 0.001
    drift_torque_nm_per_sqrt_s: float = 0.00005


@dataclass(frozen=True)
class WorldConfig:
    scene: str = 'force_bench'
    seed: int = 0
    ft_noise: FtNoise = field(default_factory=FtNoise)
    syringe: SyringeSchedule | None = None
    start_pose: BlindPose | None = None
    """Where the arm starts: None = the scene's home keyframe; a blind pose
    (sim_phantom.blind_poses, bladder phantom only) = the joints the FR5's IK gives for it,
    nearest home, set as the joint positions and servo targets before the first step (the
    probe ``height_mm`` above the gel at rest, not touching it)."""


BENCH = PhantomMechanics(joint='pad_z', surface_site='pad_top', maxwell_k_n_per_m=190.0,
                         maxwell_tau_s=1.5, lift_m_per_ml=4.0e-5, reference_ml=0.0)
PHANTOM = PhantomMechanics(joint='gel_z', surface_site='gel_top', maxwell_k_n_per_m=250.0,
                           maxwell_tau_s=4.0, lift_m_per_ml=4.0e-5, reference_ml=60.0,
                           lumen_geom='lumen', tissue_geom='gel')
MIN_LUMEN_ML = 1.0


def lumen_radii_m(volume_ml: float, aspect: tuple[float, float, float]) -> np.ndarray:
    """Ellipsoid radii [m] of a lumen of ``volume_ml`` with fixed radius ratios."""
    v_m3 = max(volume_ml, MIN_LUMEN_ML) * 1e-6
    ax, ay, az = aspect
    c = (v_m3 / (4.0 / 3.0 * math.pi * ax * ay * az)) ** (1.0 / 3.0)
    return np.array([ax * c, ay * c, az * c])
MECHANICS = {'force_bench': BENCH, 'bladder_phantom': PHANTOM}


def load_model(scene: str) -> mujoco.MjModel:
    """Compile a scene of ``models/``."""
    if scene not in SCENES:
        raise WorldError(f'unknown scene {scene!r} (known: {", ".join(sorted(SCENES))})')
    return mujoco.MjModel.from_xml_path(str(MODEL_DIR / SCENES[scene]))


class World:
    """One scene stepped at 1 kHz; time starts at 0 ns."""

    def __init__(self, config: WorldConfig | None = None) -> None:
        self.config = config or WorldConfig()
        self.model = load_model(self.config.scene)
        if abs(self.model.opt.timestep - DT_S) > 1e-12:
            raise WorldError(f'scene timestep must be {DT_S} s, got {self.model.opt.timestep}')
        self.data = mujoco.MjData(self.model)
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(HOME_KEY).id)
        self.mech = MECHANICS[self.config.scene]
        self.syringe = Syringe(self.config.syringe
                               or SyringeSchedule(self.mech.reference_ml, ()))
        m = self.model
        self._arm_qadr = np.array([m.jnt_qposadr[m.joint(j).id] for j in ARM_JOINTS])
        self._arm_dadr = np.array([m.jnt_dofadr[m.joint(j).id] for j in ARM_JOINTS])
        jid = m.joint(self.mech.joint).id
        self._ph_q = m.jnt_qposadr[jid]
        self._ph_dof = m.jnt_dofadr[jid]
        self._ph_jid = jid
        self._surface_site = m.site(self.mech.surface_site).id
        self._tcp_site = m.site('tcp').id
        self._ft_site = m.site('ft_site').id
        self._flange_site = m.site('flange').id
        self._probe_geom = m.geom('probe_face').id
        self._lumen_geom = m.geom(self.mech.lumen_geom).id if self.mech.lumen_geom else -1
        self._tissue_geom = m.geom(self.mech.tissue_geom).id if self.mech.tissue_geom else -1
        if self._tissue_geom >= 0 and m.geom_type[self._tissue_geom] != mujoco.mjtGeom.mjGEOM_BOX:
            raise WorldError(f'tissue geom {self.mech.tissue_geom!r} must be a box')
        self._force_adr = m.sensor_adr[m.sensor('ft_force').id]
        self._torque_adr = m.sensor_adr[m.sensor('ft_torque').id]
        self._maxwell_n = 0.0
        self._compression_m = 0.0
        self._rng = np.random.default_rng(self.config.seed)
        n = self.config.ft_noise
        sd = np.array([n.bias_force_sd_n] * 3 + [n.bias_torque_sd_nm] * 3)
        self._bias = self._rng.normal(0.0, 1.0, 6) * sd
        self._noise_sd = np.array([n.force_sd_n] * 3 + [n.torque_sd_nm] * 3)
        self._drift_sd = np.array([n.drift_force_n_per_sqrt_s] * 3
                                  + [n.drift_torque_nm_per_sqrt_s] * 3) * math.sqrt(DT_S)
        self.t_ns = 0
        # Per-step constants (the step runs 1000 times a simulated second).
        self._ctrl_lo = m.actuator_ctrlrange[:6, 0].copy()
        self._ctrl_hi = m.actuator_ctrlrange[:6, 1].copy()
        self._decay = math.exp(-DT_S / self.mech.maxwell_tau_s)
        self._lumen_ml = self.syringe.volume_ml(0)
        if self._lumen_geom >= 0:    # the lumen's size from the start, not only after a step
            m.geom_size[self._lumen_geom] = lumen_radii_m(self._lumen_ml, self.mech.lumen_aspect)
        mujoco.mj_forward(m, self.data)
        if self.config.start_pose is not None:
            self._go_to_start(self.config.start_pose)
        self._ft = self._sample_ft()
        self._surface_rest_z = float(self.data.site_xpos[self._surface_site][2])
        ft_T_flange = np.eye(4)
        ft_T_flange[:3, 3] = self._site_in_flange(self._ft_site)
        self._ft_T_flange = ft_T_flange

    def tool_T_flange(self) -> np.ndarray:
        """The probe TCP in the flange frame (4x4, m), from the model's sites."""
        d = self.data
        Rf = d.site_xmat[self._flange_site].reshape(3, 3)
        Rt = d.site_xmat[self._tcp_site].reshape(3, 3)
        T = np.eye(4)
        T[:3, :3] = Rf.T @ Rt
        T[:3, 3] = self._site_in_flange(self._tcp_site)
        return T

    def _go_to_start(self, pose: BlindPose) -> None:
        """Put the arm at a blind start pose (IK nearest the home keyframe), at rest."""
        # pinocchio only when a start pose is asked for
        from fr5_emulator.kinematics import Fr5Kinematics
        if self._lumen_geom < 0:
            raise WorldError(f'start pose {pose.name!r}: scene {self.config.scene!r} has no '
                             f'lumen to start blind from')
        m, d = self.model, self.data
        # The surface where the syringe's starting volume will hold it (it rises there within
        # the first second when that volume is not the model's reference).
        lift = self.mech.lift_m_per_ml * (self.syringe.volume_ml(0) - self.mech.reference_ml)
        target = start_T_world(pose, d.geom_xpos[self._lumen_geom],
                               float(d.site_xpos[self._surface_site][2]) + lift)
        home_deg = np.degrees(d.qpos[self._arm_qadr])
        q = Fr5Kinematics(self.tool_T_flange()).ik(target, home_deg)
        lo, hi = m.jnt_range[[m.joint(j).id for j in ARM_JOINTS]].T
        if q is None or np.any(np.radians(q) < lo) or np.any(np.radians(q) > hi):
            raise WorldError(f'start pose {pose.name!r}: not reachable within the joint limits')
        d.qpos[self._arm_qadr] = np.radians(q)
        d.qvel[self._arm_dadr] = 0.0
        d.ctrl[:6] = np.radians(q)
        mujoco.mj_forward(m, d)

    # --- ArmBackend protocol (fr5_emulator.arm) -------------------------------------
    def joint_positions_deg(self) -> np.ndarray:
        return np.degrees(self.data.qpos[self._arm_qadr])

    def joint_velocities_deg_s(self) -> np.ndarray:
        return np.degrees(self.data.qvel[self._arm_dadr])

    def joint_torques_nm(self) -> np.ndarray:
        return self.data.actuator_force[:6].copy()

    def set_joint_targets_deg(self, q_deg: np.ndarray) -> None:
        q = np.radians(np.asarray(q_deg, dtype=float))
        # (a sum is finite only if every term is)
        if q.shape != (6,) or not math.isfinite(q.sum()):
            raise WorldError(f'joint targets must be 6 finite values, got {q_deg!r}')
        self.data.ctrl[:6] = np.minimum(np.maximum(q, self._ctrl_lo), self._ctrl_hi)

    def ft_raw(self) -> np.ndarray:
        """Latest F/T sample in the sensor frame [N, N m], with bias, drift and noise."""
        return self._ft.copy()

    def ft_sensor_T_flange(self) -> np.ndarray:
        return self._ft_T_flange.copy()

    def step(self, dt_s: float = DT_S) -> None:
        """Advance by ``dt_s`` (a whole number of 1 ms physics steps)."""
        n = max(1, int(round(dt_s / DT_S)))
        for _ in range(n):
            self._step_once()

    # --- physics ---------------------------------------------------------------------------------
    def _step_once(self) -> None:
        m, d, mech = self.model, self.data, self.mech
        volume = self.syringe.volume_ml(self.t_ns)
        lift = mech.lift_m_per_ml * (volume - mech.reference_ml)
        if self._lumen_geom >= 0 and volume != self._lumen_ml:
            m.geom_size[self._lumen_geom] = lumen_radii_m(volume, mech.lumen_aspect)
            self._lumen_ml = volume
        m.qpos_spring[self._ph_q] = lift
        compression = lift - d.qpos[self._ph_q]
        self._maxwell_n = (self._maxwell_n * self._decay
                           + mech.maxwell_k_n_per_m * (compression - self._compression_m))
        self._compression_m = compression
        d.qfrc_applied[self._ph_dof] = self._maxwell_n
        mujoco.mj_step(m, d)
        self.t_ns += int(DT_S * NS_PER_S)
        self._bias = self._bias + self._rng.normal(0.0, 1.0, 6) * self._drift_sd
        self._ft = self._sample_ft()

    def _sample_ft(self) -> np.ndarray:
        d = self.data
        clean = np.concatenate([d.sensordata[self._force_adr:self._force_adr + 3],
                                d.sensordata[self._torque_adr:self._torque_adr + 3]])
        return clean + self._bias + self._rng.normal(0.0, 1.0, 6) * self._noise_sd

    def _site_in_flange(self, site: int) -> np.ndarray:
        d = self.data
        R = d.site_xmat[self._flange_site].reshape(3, 3)
        return R.T @ (d.site_xpos[site] - d.site_xpos[self._flange_site])

    # --- ground truth (scoring only) -------------------------------------------------------------
    def contact_force_world(self) -> np.ndarray:
        """Total contact force on the probe face in the world frame [N] (noise-free)."""
        m, d = self.model, self.data
        total = np.zeros(3)
        f6 = np.zeros(6)
        for i in range(d.ncon):
            c = d.contact[i]
            if self._probe_geom not in (c.geom1, c.geom2):
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            f_world = c.frame.reshape(3, 3).T @ f6[:3]   # force on geom2 from geom1
            total += f_world if c.geom2 == self._probe_geom else -f_world
        return total

    def truth(self) -> dict[str, float]:
        d = self.data
        f = self.contact_force_world()
        tcp = d.site_xpos[self._tcp_site]
        surface_z = float(d.site_xpos[self._surface_site][2])
        rest_z = self._surface_rest_z + float(self.model.qpos_spring[self._ph_q])
        return {
            't_ns': self.t_ns,
            'contact_force_n': float(np.linalg.norm(f)),
            'contact_fz_world_n': float(f[2]),
            'surface_z_m': surface_z,
            'surface_lift_m': float(self.model.qpos_spring[self._ph_q]),
            'syringe_volume_ml': float(self.syringe.volume_ml(self.t_ns)),
            'tcp_x_m': float(tcp[0]), 'tcp_y_m': float(tcp[1]), 'tcp_z_m': float(tcp[2]),
            # probe travel past the unloaded surface: the paper's indentation (Fig. 5d)
            'indentation_m': max(0.0, rest_z - float(tcp[2])),
        }

    def warnings(self) -> dict[str, int]:
        """MuJoCo's warning counters since the reset, by name (``mjWARN_BADQACC``: the
        integration went unstable and MuJoCo reset the state; ``mjWARN_CONTACTFULL``: contacts
        were dropped, ...); empty when none fired."""
        names = {int(getattr(mujoco.mjtWarning, n)): n for n in dir(mujoco.mjtWarning)
                 if n.startswith('mjWARN_')}
        return {names.get(i, str(i)): int(w.number) for i, w in enumerate(self.data.warning)
                if w.number}

    def lumen(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Lumen centre (world, m) and ellipsoid radii (m), or None in a scene without one."""
        if self._lumen_geom < 0:
            return None
        g = self._lumen_geom
        return self.data.geom_xpos[g].copy(), self.model.geom_size[g].copy()

    def tissue_box(self) -> np.ndarray | None:
        """World-axis-aligned corners ((x, y, z) min, (x, y, z) max) of the tissue block, m, as it
        is now (it follows the phantom's slide), or None in a scene without one."""
        if self._tissue_geom < 0:
            return None
        g = self._tissue_geom
        centre = self.data.geom_xpos[g]
        half = np.abs(self.data.geom_xmat[g].reshape(3, 3)) @ self.model.geom_size[g]
        return np.array([centre - half, centre + half])

    def us_scene(self) -> UsScene:
        """The geometry and contact of this instant for the B-mode synthesizer
        (``sim_phantom.ultrasound``): probe TCP pose, phantom surface, lumen, tissue block, true
        contact force."""
        pos, R = self.tcp_pose_world()
        probe_T_world = np.eye(4)
        probe_T_world[:3, :3], probe_T_world[:3, 3] = R, pos
        lumen = self.lumen()
        return UsScene(probe_T_world=probe_T_world,
                       surface_z_m=float(self.data.site_xpos[self._surface_site][2]),
                       lumen_centre_m=lumen[0] if lumen else None,
                       lumen_radii_m=lumen[1] if lumen else None,
                       contact_force_n=float(np.linalg.norm(self.contact_force_world())),
                       t_ns=self.t_ns, tissue_box_m=self.tissue_box())

    def tcp_pose_world(self) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        return d.site_xpos[self._tcp_site].copy(), d.site_xmat[self._tcp_site].reshape(3, 3).copy()


