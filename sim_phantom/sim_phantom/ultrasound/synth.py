"""B-mode synthesizer core: a polar frame (beams x samples) and its exact lumen mask from a scene.

Pure numpy + scipy, no ROS, no clock (the scene carries t_ns). The model, per sample:

    I = S * (w_b * G + (1 - w_b) * R) + N

- S: fully developed speckle intensity, |complex Gaussian noise * kernel|^2 with a short axial and
  a wider lateral Gaussian kernel on the polar grid (mean 1). A constant kernel in (angle, depth)
  is what a fixed aperture gives: lateral resolution ~ lambda F#, so the speckle's angular size is
  about constant with depth. Fresh for every (seed, frame_index).
- G: the pose-dependent tissue image: echogenicity (tissue 0 dB, lumen anechoic, a bright wall
  shell at the ellipsoid boundary, gel/air above the surface ~ nothing) times the round-trip
  attenuation exp(-2 alpha f path) along the beam, where the path counts tissue at alpha and the
  lumen's fluid at the fluid's (much smaller) alpha (that difference is the posterior acoustic
  enhancement), times a depth-only time-gain compensation that undoes a fraction of the tissue
  attenuation.
- The tissue block (UsScene.tissue_box_m; None = the whole half-space below the surface): a
  sample outside the box is not tissue (no echo, no attenuation). A beam that leaves the block
  through its bottom meets the table under it: a bright specular line (table_echo_db, about
  normal incidence) and nothing beyond (the table reflects or absorbs the rest). A beam that
  leaves through a side meets gel/air at an oblique angle, which sends the echo away from the
  probe: nothing from there on. Each beam's stretch of tissue is one ray-box interval (slab
  method, per beam), so the block costs a few (beams x samples) comparisons.
- R: the face-air reverberation of an uncoupled beam: bands at multiples of the lens thickness,
  decaying per bounce ("horizontal" bands = constant depth rows of the polar frame).
- w_b = q^2 c_b: the coupling quality q = 1 - exp(-(F - F_min) / F0) (0 below F_min or with the
  face lifted off the surface), squared because the wetted face transmits and receives, times
  c_b = 1 for a beam whose face point is on, under or within the gel gap of the surface, and over
  the block's top when there is a block.
- N: electronic noise after TGC (exponential intensity at noise_db).

Then log compression: gray = (10 log10 I + gain_db) * 255 / dynamic_range_db, clipped to uint8.
The mask is exact: a sample is 1 when it is inside the ellipsoid, in tissue (below the surface and
inside the block) and on a coupled beam of a coupled frame.

Frame of every geometric quantity: docs/architecture.md §2 (probe x lateral, y elevational, z into
the tissue; TCP = centre of the face's contact point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np
from scipy.ndimage import correlate1d

from sim_phantom.ultrasound.probe import ConvexProbe
from sim_phantom.ultrasound.scene import UsScene

_DB_TO_NP = math.log(10.0) / 10.0   # intensity: 10^(dB/10) = exp(dB * _DB_TO_NP)
_NOTHING_DB = -200.0                # no echo at all (outside the block: even full TGC leaves 0)


@dataclass(frozen=True)
class SynthParams:
    """Tunables of the synthesizer. Defaults: a 3.5 MHz convex probe on a tissue-mimicking phantom
    with a water-filled lumen."""

    frequency_mhz: float = 3.5
    """Centre frequency, MHz (abdominal convex band; lambda = 0.44 mm at 1540 m/s)."""
    attenuation_db_cm_mhz: float = 0.6
    """Tissue amplitude attenuation, dB/cm/MHz, one way (gelatin/agar phantoms 0.5-0.7)."""
    lumen_attenuation_db_cm_mhz: float = 0.002
    """Lumen fluid attenuation, dB/cm/MHz (water 0.002); the difference to tissue is the
    posterior enhancement (about 4 dB per cm of lumen crossed at the defaults)."""
    tgc_fraction: float = 0.8
    """Fraction of the tissue's round-trip attenuation that the depth-only TGC gives back, 0..1."""
    speckle_axial_sigma_m: float = 0.0004
    """Axial speckle correlation length (Gaussian sigma of the kernel), m (~ pulse length)."""
    speckle_lateral_sigma_deg: float = 0.6
    """Lateral speckle correlation (Gaussian sigma of the kernel), degrees of beam angle."""
    tissue_echo_db: float = 0.0
    """Background tissue backscatter intensity, dB."""
    lumen_echo_db: float = -40.0
    """Lumen interior backscatter, dB (anechoic)."""
    wall_echo_db: float = 12.0
    """Lumen wall backscatter, dB (bright, specular-ish)."""
    wall_thickness_m: float = 0.001
    """Wall shell thickness, m; the shell is 1 <= rho < 1 + wall_thickness_m / mean(radii), with
    rho = |(p - c) / r| the normalised ellipsoid radius."""
    gel_echo_db: float = -60.0
    """Backscatter of coupling gel / air above the surface, and of anything outside the tissue
    block, on a coupled beam, dB."""
    table_echo_db: float = 15.0
    """The table interface under the block's bottom, dB (a specular reflector met about normally:
    brighter than the lumen wall)."""
    table_thickness_m: float = 0.002
    """Thickness of the bright table line along the beam, m."""
    reverb_spacing_m: float = 0.003
    """Depth between face-air reverberation bands, m (apparent lens thickness)."""
    reverb_first_db: float = -3.0
    """Intensity of the first reverberation band, dB."""
    reverb_decay_db: float = 6.0
    """Loss per further bounce, dB."""
    reverb_count: int = 8
    """Number of reverberation bands."""
    reverb_width_m: float = 0.0004
    """Gaussian sigma of one band along the beam, m."""
    noise_db: float = -38.0
    """Electronic noise intensity after TGC, dB."""
    gain_db: float = 35.0
    """Display gain: tissue at 0 dB maps to gray 255 * gain_db / dynamic_range_db."""
    dynamic_range_db: float = 60.0
    """Log-compression dynamic range, dB (gray 0..255)."""
    min_contact_force_n: float = 0.1
    """Below this contact force, N, the probe is not coupled (dark frame)."""
    force_scale_n: float = 0.7
    """F0, N: quality q = 1 - exp(-(F - F_min) / F0); q = 0.93 at 2 N, 0.98 at 3 N."""
    contact_tolerance_m: float = 0.003
    """The array face's lowest point (the TCP or a face point) may be this far above the surface
    plane and still count as touching, m. Not 0: the probe that presses is the physical face,
    not this arc. In the MuJoCo model it is a 12 mm-radius capsule, flatter than the 50 mm arc
    and round in elevation; pressed on the gel it holds the arc's lowest point above the surface
    by up to 1.6 mm in plane (at about 15 deg of rotation about y) and by 12 (1 - cos rx) out of
    plane (1.6 mm at 30 deg). With 0.5 mm (before), a probe rotated 3 deg in plane at 3 N read
    uncoupled. A probe lifted off reads no force anyway (the force gates coupling too)."""
    gel_gap_m: float = 0.012
    """A beam couples while its face point is at most this far above the surface plane, m (soft
    tissue conforms and gel fills the wedge; the 70 deg face's edge is 9.1 mm above its tangent
    plane, so an untilted probe couples every beam and one rocked by > ~5 deg loses an edge)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type == 'int' or f.name == 'reverb_count':
                if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                    raise ValueError(f'SynthParams.{f.name}: must be an integer >= 0, got {v!r}')
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f'SynthParams.{f.name}: must be a finite number, got {v!r}')
        positive = ('frequency_mhz', 'attenuation_db_cm_mhz', 'speckle_axial_sigma_m',
                    'speckle_lateral_sigma_deg', 'reverb_spacing_m', 'reverb_width_m',
                    'dynamic_range_db', 'force_scale_n', 'table_thickness_m')
        for name in positive:
            if getattr(self, name) <= 0.0:
                raise ValueError(f'SynthParams.{name}: must be > 0, got {getattr(self, name)!r}')
        non_negative = ('lumen_attenuation_db_cm_mhz', 'wall_thickness_m', 'reverb_decay_db',
                        'min_contact_force_n', 'contact_tolerance_m', 'gel_gap_m')
        for name in non_negative:
            if getattr(self, name) < 0.0:
                raise ValueError(f'SynthParams.{name}: must be >= 0, got {getattr(self, name)!r}')
        if not 0.0 <= self.tgc_fraction <= 1.0:
            raise ValueError(f'SynthParams.tgc_fraction: must be in [0, 1], got '
                             f'{self.tgc_fraction!r}')

    def quality(self, contact_force_n: float) -> float:
        """Coupling quality q in [0, 1] for a probe that touches the surface (force in N)."""
        if contact_force_n < self.min_contact_force_n:
            return 0.0
        return 1.0 - math.exp(-(contact_force_n - self.min_contact_force_n) / self.force_scale_n)


@dataclass(frozen=True)
class UsFrame:
    """One synthetic frame. Arrays are (beams, samples), read-only: beam 0 is the -x (left) side,
    sample 0 the array surface.

    polar: log-compressed B-mode, uint8. mask: 1 = inside the lumen and in coupled tissue, uint8.
    coupling: the ground-truth quality level in [0, 1] (q times the fraction of coupled beams).
    coupled: the probe touches the surface with at least the minimum force and some beam couples.
    t_ns: the scene's time stamp, ns.
    """

    polar: np.ndarray
    mask: np.ndarray
    coupling: float
    coupled: bool
    t_ns: int = 0


def _gauss_kernel(sigma: float) -> np.ndarray:
    """1-D Gaussian kernel (sigma in samples) normalised to unit energy (sum of squares 1), so
    filtered unit-variance white noise keeps unit variance."""
    half = max(1, int(math.ceil(2.5 * sigma)))
    x = np.arange(-half, half + 1, dtype=np.float64)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    return (k / math.sqrt(np.sum(k * k))).astype(np.float32)


class BModeSynthesizer:
    """Renders UsScene -> UsFrame for one probe. Deterministic: the same (seed, frame_index, scene)
    gives the same bytes. Not thread-safe (it reuses its work buffers)."""

    def __init__(self, probe: ConvexProbe = ConvexProbe(), seed: int = 0,
                 params: SynthParams = SynthParams()) -> None:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f'BModeSynthesizer.seed: must be an integer >= 0, got {seed!r}')
        self.probe = probe
        self.seed = int(seed)
        self.params = params
        p = params
        B, S = probe.beams, probe.samples
        depths = probe.sample_depths_m()
        self._dz_m = probe.depth_m / (S - 1)
        # Round-trip tissue attenuation per metre of path, dB/m (alpha is per cm, one way).
        self._att_db_m = 2.0 * p.attenuation_db_cm_mhz * p.frequency_mhz * 100.0
        self._lumen_path_w = p.lumen_attenuation_db_cm_mhz / p.attenuation_db_cm_mhz
        self._tgc_db = (p.tgc_fraction * self._att_db_m * depths).astype(np.float32)
        bounces = np.arange(1, p.reverb_count + 1)[:, None]
        band = np.exp(-0.5 * ((depths[None, :] - bounces * p.reverb_spacing_m)
                              / p.reverb_width_m) ** 2)
        amp = 10.0 ** ((p.reverb_first_db - (bounces - 1) * p.reverb_decay_db) / 10.0)
        self._reverb = (amp * band).sum(axis=0).astype(np.float32)   # (S,) intensity
        self._k_ax = _gauss_kernel(p.speckle_axial_sigma_m / self._dz_m)
        dth_deg = probe.fov_deg / (B - 1)
        self._k_lat = _gauss_kernel(p.speckle_lateral_sigma_deg / dth_deg)
        self._noise_lin = np.float32(10.0 ** (p.noise_db / 10.0))
        # Intensity -> gray: 10 log10(0.5 |z|^2) = (10/ln10) ln|z|^2 - 3.01 dB, since the filtered
        # complex field has unit-variance parts (E|z|^2 = 2); the 0.5 is folded into the offset.
        scale = 255.0 / p.dynamic_range_db
        self._gray_a = np.float32(10.0 / math.log(10.0) * scale)
        self._gray_b = np.float32(p.gain_db * scale + 0.5)   # +0.5: astype truncates
        th = probe.beam_angles_rad()
        self._sin, self._cos = np.sin(th), np.cos(th)
        self._rr = probe.radius_m + depths
        self._sample_idx = np.arange(S, dtype=np.int16)[None, :]
        # Per sample class (0 gel/air above the surface, 1 tissue, 2 wall, 3 lumen, 4 the table
        # line under the block, 5 below the surface but outside the block): echo dB and
        # attenuation weight (only tissue and the lumen's fluid attenuate).
        self._echo_lut = np.array([p.gel_echo_db, p.tissue_echo_db, p.wall_echo_db,
                                   p.lumen_echo_db, p.table_echo_db, _NOTHING_DB], np.float32)
        self._path_lut = np.array([0.0, 1.0, 1.0, self._lumen_path_w, 0.0, 0.0], np.float32)
        # Work buffers, reused every frame.
        self._white = np.empty((2, B, S), np.float32)
        self._tmp = np.empty((2, B, S), np.float32)
        self._speck = np.empty((B, S), np.float32)
        self._noise = np.empty((B, S), np.float32)
        self._geom_key: bytes | None = None
        self._geom: tuple[np.ndarray, np.ndarray, float, bool] | None = None

    # -- pose-dependent part (cached while the scene's geometry and force do not change) --------

    def _geometry(self, scene: UsScene) -> tuple[np.ndarray, np.ndarray, float, bool]:
        """(weight W = w_b G + (1 - w_b) R (B, S) float32, mask (B, S) uint8, coupling, coupled)."""
        T = scene.probe_T_world
        has_lumen = scene.lumen_centre_m is not None
        box = scene.tissue_box_m
        key = b''.join((T.tobytes(), np.float64(scene.surface_z_m).tobytes(),
                        np.float64(scene.contact_force_n).tobytes(),
                        scene.lumen_centre_m.tobytes() if has_lumen else b'-',
                        scene.lumen_radii_m.tobytes() if has_lumen else b'-',
                        box.tobytes() if box is not None else b'-'))
        if key == self._geom_key and self._geom is not None:
            return self._geom
        p = self.params
        B, S = self.probe.beams, self.probe.samples
        R, t = T[:3, :3], T[:3, 3]
        z_surf = scene.surface_z_m
        o = t - self.probe.radius_m * R[:, 2]                               # arc centre, world
        u = self._sin[:, None] * R[:, 0] + self._cos[:, None] * R[:, 2]     # (B, 3) beam dirs
        face_height = o[2] + self.probe.radius_m * u[:, 2] - z_surf        # (B,)
        lowest = min(float(face_height.min()), t[2] - z_surf)               # face's lowest point
        q = p.quality(scene.contact_force_n) if lowest <= p.contact_tolerance_m else 0.0
        beam_ok = face_height <= p.gel_gap_m
        if box is not None:
            # The block: per beam, the stretch rr in (t_in, t_out) of the ray o + rr u inside the
            # box, whose top is the surface plane (slab method; a beam parallel to a face gets a
            # huge but finite t), as sample indices [lo, hi).
            top = np.array([box[1, 0], box[1, 1], min(box[1, 2], z_surf)])
            u_safe = np.where(np.abs(u) < 1e-12, 1e-12, u)
            t1, t2 = (box[0] - o) / u_safe, (top - o) / u_safe                 # (B, 3)
            t_near, t_far = np.minimum(t1, t2), np.maximum(t1, t2)
            t_in, t_out = t_near.max(axis=1), t_far.min(axis=1)               # (B,)
            hit = t_out > t_in
            # Leaves through the bottom: going down, the z slab ends first.
            bottom = hit & (u[:, 2] < 0.0) & (t_far[:, 2] <= t_far[:, :2].min(axis=1))
            r0, dr = self.probe.radius_m, self._dz_m
            lo = np.floor(np.clip((t_in - r0) / dr, -1.0, S)) + 1.0          # first rr > t_in
            hi = np.ceil(np.clip((t_out - r0) / dr, 0.0, S))                 # first rr >= t_out
            lo, hi = np.where(hit, lo, S), np.where(hit, hi, S)
            end = np.where(bottom, np.ceil(np.clip((t_out + p.table_thickness_m - r0) / dr,
                                                   0.0, S)), hi)             # table line end
            lo, hi, end = (a.astype(np.int16)[:, None] for a in (lo, hi, end))
            face_xy = o[:2] + self.probe.radius_m * u[:, :2]                   # (B, 2)
            beam_ok &= np.all((face_xy >= box[0, :2]) & (face_xy <= box[1, :2]), axis=1)
        frac = float(beam_ok.mean())
        coupled = q > 0.0 and frac > 0.0
        wb = (q * q * beam_ok).astype(np.float32)                        # (B,)

        # A sample is p = o + rr u_b (rr = radius + depth): o the arc centre, u_b the beam's unit
        # direction, both in world. Everything below is an outer product over (beam, depth), so
        # no (B*S, 3) point cloud is built per pose.
        if box is None:
            z = np.multiply.outer(u[:, 2], self._rr)
            z += o[2] - z_surf                                              # height above surface
            code = (z < 0.0).view(np.uint8)                                 # 0 gel, 1 tissue
        else:
            idx = self._sample_idx
            code = (idx >= lo).view(np.uint8)                               # 1 tissue
            code &= (idx < hi).view(np.uint8)
        if has_lumen:
            c, r = scene.lumen_centre_m, scene.lumen_radii_m
            # rho^2 = |(o - c) / r + rr u_b / r|^2 = A + 2 B_b rr + C_b rr^2
            a0 = (o - c) / r
            ub = u / r
            rho2 = np.multiply.outer(np.einsum('ij,ij->i', ub, ub), self._rr)
            rho2 += 2.0 * (ub @ a0)[:, None]
            rho2 *= self._rr
            rho2 += a0 @ a0
            wall_rho = 1.0 + p.wall_thickness_m / float(np.mean(r))
            # Class per sample: 0 gel/air, 1 tissue, 2 wall, 3 lumen (wall and lumen only in
            # tissue): (1 + in shell + inside) * tissue.
            cls = (rho2 < wall_rho * wall_rho).view(np.uint8) + (rho2 < 1.0).view(np.uint8)
            cls += np.uint8(1)
            code *= cls
            inside = code == 3
        else:
            inside = np.zeros((B, S), bool)
        if box is not None:
            # Past the block's exit: class 5 (nothing), except the table line just past a bottom
            # exit: class 4 (5 - 1).
            past = idx >= hi
            code += past.view(np.uint8) * np.uint8(5)
            past &= idx < end
            code -= past.view(np.uint8)
        echo_db = self._echo_lut[code]
        path_w = self._path_lut[code]
        # Round-trip attenuation along the beam minus the TGC, dB; then to an intensity factor.
        net_db = np.cumsum(path_w, axis=1, dtype=np.float32)
        net_db *= np.float32(-self._att_db_m * self._dz_m)
        net_db += self._tgc_db
        net_db += echo_db
        net_db *= np.float32(_DB_TO_NP)
        G = np.exp(net_db, out=net_db)
        # Mix with the reverberation of uncoupled beams: W = wb G + (1 - wb) R.
        G *= wb[:, None]
        G += (1.0 - wb)[:, None] * self._reverb[None, :]
        mask = (inside & beam_ok[:, None]).astype(np.uint8) if coupled \
            else np.zeros((B, S), np.uint8)
        mask.flags.writeable = False
        geom = (G, mask, q * frac if coupled else 0.0, coupled)
        self._geom_key, self._geom = key, geom
        return geom

    def truth(self, scene: UsScene) -> tuple[np.ndarray, float, bool]:
        """(mask, coupling, coupled) of this scene as render() gives them, without the image (no
        speckle: about a fifth of a render), for searches over poses."""
        _, mask, coupling, coupled = self._geometry(scene)
        return mask, coupling, coupled

    # -- per-frame part ---------------------------------------------------------------------------

    def speckle(self, frame_index: int) -> np.ndarray:
        """(B, S) float32 speckle intensity 2 S (E = 2) for this frame; a work buffer, overwritten
        by the next call."""
        if isinstance(frame_index, bool) or not isinstance(frame_index, (int, np.integer)) \
                or frame_index < 0:
            raise ValueError(f'frame_index: must be an integer >= 0, got {frame_index!r}')
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(
            (self.seed, int(frame_index)))))
        rng.standard_normal(dtype=np.float32, out=self._white)
        rng.standard_exponential(dtype=np.float32, out=self._noise)
        correlate1d(self._white, self._k_ax, axis=2, output=self._tmp, mode='reflect')
        correlate1d(self._tmp, self._k_lat, axis=1, output=self._white, mode='reflect')
        re, im = self._white[0], self._white[1]
        np.multiply(re, re, out=self._speck)
        self._speck += im * im
        return self._speck

    def render(self, scene: UsScene, frame_index: int) -> UsFrame:
        """The frame for this scene; frame_index (>= 0) picks the speckle and noise realisation."""
        W, mask, coupling, coupled = self._geometry(scene)
        inten = self.speckle(frame_index)
        inten *= W                                   # 2 S W
        self._noise *= np.float32(2.0) * self._noise_lin
        self._noise += np.float32(1e-30)             # keeps log() finite where S = N = 0
        inten += self._noise                         # 2 (S W + N)
        np.log(inten, out=inten)
        inten *= self._gray_a
        inten += self._gray_b - self._gray_a * np.float32(math.log(2.0))
        np.clip(inten, 0.0, 255.0, out=inten)
        polar = inten.astype(np.uint8)
        polar.flags.writeable = False
        return UsFrame(polar=polar, mask=mask, coupling=float(coupling), coupled=bool(coupled),
                       t_ns=int(scene.t_ns))
