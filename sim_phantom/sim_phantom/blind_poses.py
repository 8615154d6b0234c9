"""Blind starting poses on the dynamic bladder phantom (paper Sec. IV-C): the lumen out of view.

The paper's blind test starts DIMC from hand-set poses with the bladder out of view (its seven
pairs come from an eight-pose session, one pose dropped because the phantom moved). These are
eight such poses for the simulated phantom, each an offset of the probe TCP from the reference
pose: the TCP straight above the lumen centre, ``height_mm`` above the gel surface, with the home
orientation (probe z = the beam straight down, probe x = world +y, probe y = world +x; the home
keyframe of ``models/bladder_phantom.xml`` is this reference at 5 mm). The offset is a pose in the
reference probe frame:

    start_T_world = reference_T_world . Trans(x_mm, y_mm, 0) . Rx(rx_deg) . Ry(ry_deg) . Rz(rz_deg)

so x and y move the TCP along the surface (lateral = in the image plane, elevational = out of
it) and the tilts turn the probe about its own axes through the TCP: rx out of plane (the image
plane tilts, the cut through the lumen moves along y with depth), ry in plane (the sector swings
and one face edge lifts). The force loop then brings the probe into contact along its beam axis.

What each pose satisfies (sim_phantom/test/test_blind_poses.py checks it at the 60 mL reference
volume, with the synthesizer's exact mask):

- reachable: the FR5's IK (fr5_emulator.kinematics) finds joints within the limits, near home;
- the probe face (the array's face points and the model's capsule face) is over the gel block's
  top at the start and at contact;
- at contact (the start pose moved along its beam to the surface) the exact lumen mask is empty,
  and stays empty with the lumen radii 8 % larger (a margin of 2-3 mm for the contact geometry
  of the real capsule and for a few mL of volume);
- findable: within DIMC's widest search (+-30 deg about probe x or y, +-60 mm along probe y, one
  axis at a time from the contact pose, the probe kept on the surface) some pose sees the lumen
  with at least ``FINDABLE_AREA`` of the sector (area fraction as us_perception computes it:
  mask area over sector area).

Lengths are mm and angles degrees in the pose fields (as the FR5 speaks); the functions take and
return metres and 4x4 transforms in the world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_phantom.ultrasound.probe import ConvexProbe
from sim_phantom.ultrasound.scene import UsScene, axis_rotation

R_HOME = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""Probe axes in the world at home (columns x, y, z): x = world +y, y = world +x, z = down."""
FINDABLE_AREA = 0.04
"""The smallest sector area fraction a findable pose must reach (the paper's task-relevant view
threshold, the median of 78 labelled views)."""
SEARCH_ROT_DEG = 30.0
"""DIMC's widest sweep about probe x and y, deg."""
SEARCH_Y_MM = 60.0
"""DIMC's widest sweep along probe y, mm."""
CONTACT_FORCE_N = 3.0
"""The force target the start poses are judged at."""
# The model's probe face (fr5_probe.xml 'probe_face'): a capsule across probe x, radius 12 mm,
# 22 mm flat, its lowest line through the TCP.
FACE_HALF_LENGTH_M = 0.023
FACE_HALF_WIDTH_M = 0.012


@dataclass(frozen=True)
class BlindPose:
    """A start pose as an offset from the reference pose (straight above the lumen centre)."""

    name: str
    x_mm: float
    """Lateral offset of the TCP along the reference probe x (in the image plane), mm."""
    y_mm: float
    """Elevational offset of the TCP along the reference probe y (out of the plane), mm."""
    rx_deg: float
    """Tilt about the probe x axis (out of plane), deg, through the TCP."""
    ry_deg: float
    """Rotation about the probe y axis (in plane), deg, after rx."""
    rz_deg: float = 0.0
    """Turn about the beam, deg, after ry (0 for every shipped pose)."""
    height_mm: float = 5.0
    """TCP height above the gel surface at the start, mm (home is 5 mm; the force loop makes
    contact from here)."""

    def __post_init__(self) -> None:
        for name in ('x_mm', 'y_mm', 'rx_deg', 'ry_deg', 'rz_deg', 'height_mm'):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f'BlindPose.{name}: must be a finite number, got {v!r}')
        if not 0.0 <= self.height_mm <= 50.0:
            raise ValueError(f'BlindPose.height_mm: must be in [0, 50], got {self.height_mm!r}')
        if not all(abs(getattr(self, n)) < 90.0 for n in ('rx_deg', 'ry_deg', 'rz_deg')):
            raise ValueError('BlindPose: tilts must be within +-90 deg')

    def offset_T(self) -> np.ndarray:
        """4x4 pose of the start probe frame in the reference probe frame, m."""
        T = np.eye(4)
        T[:3, :3] = (axis_rotation(0, self.rx_deg) @ axis_rotation(1, self.ry_deg)
                     @ axis_rotation(2, self.rz_deg))
        T[:3, 3] = (self.x_mm * 1e-3, self.y_mm * 1e-3, 0.0)
        return T


# Chosen on the 60 mL lumen (radii 30.0 x 23.1 x 20.7 mm along world x, y, z; centre 32 mm
# below the surface). The probe's elevation axis is world x, so an untilted image plane misses
# the lumen once it is more than 30 mm off the centre (32.4 mm with the 8 % margin); an
# out-of-plane tilt away from the lumen lets a smaller offset do (the cut moves further off with
# depth). The lateral offsets (up to 22 mm, the face's edge then 7 mm from the block's side) put
# the found lumen off-centre for Hold. The sector is wider than the block, so a lateral offset or
# an in-plane rotation alone never hides the lumen. Every pose is found by the y sweep (the best
# view: 0.048-0.050 of the sector, 33-45 mm along probe y); the x sweep alone reaches only
# 0.02-0.03 and the y rotation nothing. pose1 is the hydro-distension pose (scenarios/
# hydrodistension.yaml): at 140 mL the lumen's elevation radius is 39.8 mm, still short of it.
POSES: tuple[BlindPose, ...] = (
    BlindPose('pose1', x_mm=0.0, y_mm=42.0, rx_deg=0.0, ry_deg=0.0),
    BlindPose('pose2', x_mm=0.0, y_mm=-36.0, rx_deg=0.0, ry_deg=0.0),
    BlindPose('pose3', x_mm=18.0, y_mm=40.0, rx_deg=0.0, ry_deg=0.0),
    BlindPose('pose4', x_mm=-22.0, y_mm=-42.0, rx_deg=0.0, ry_deg=0.0),
    BlindPose('pose5', x_mm=0.0, y_mm=26.0, rx_deg=-15.0, ry_deg=0.0),
    BlindPose('pose6', x_mm=0.0, y_mm=-24.0, rx_deg=18.0, ry_deg=0.0),
    BlindPose('pose7', x_mm=12.0, y_mm=40.0, rx_deg=0.0, ry_deg=8.0),
    BlindPose('pose8', x_mm=-14.0, y_mm=-30.0, rx_deg=8.0, ry_deg=-6.0),
)
BY_NAME: dict[str, BlindPose] = {p.name: p for p in POSES}


def names() -> tuple[str, ...]:
    return tuple(BY_NAME)


def get(name: str) -> BlindPose:
    """The shipped pose of this name; ValueError naming the known ones otherwise."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise ValueError(f'unknown blind pose {name!r} (known: {", ".join(BY_NAME)})') from None


# -- poses in the world ---------------------------------------------------------------------------

def reference_T_world(lumen_centre_m: np.ndarray, surface_z_m: float,
                      height_m: float) -> np.ndarray:
    """The TCP straight above the lumen centre, ``height_m`` above the surface, home axes."""
    T = np.eye(4)
    T[:3, :3] = R_HOME
    T[:3, 3] = (float(lumen_centre_m[0]), float(lumen_centre_m[1]), surface_z_m + height_m)
    return T


def start_T_world(pose: BlindPose, lumen_centre_m: np.ndarray, surface_z_m: float) -> np.ndarray:
    """The TCP pose of ``pose`` (the reference pose times its offset), world, m."""
    return reference_T_world(lumen_centre_m, surface_z_m, pose.height_mm * 1e-3) @ pose.offset_T()


def seat_on_surface(T: np.ndarray, surface_z_m: float) -> np.ndarray:
    """``T`` moved along its beam axis (probe z) until the TCP lies on the surface plane (what
    the force loop does, up to the few tenths of a mm the face sinks in)."""
    R, t = T[:3, :3], T[:3, 3]
    if R[2, 2] > -0.1:
        raise ValueError('seat_on_surface: the beam must point down')
    out = T.copy()
    out[:3, 3] = t + (surface_z_m - t[2]) / R[2, 2] * R[:, 2]
    return out


def search_T_world(T: np.ndarray, axis: str, amount: float, surface_z_m: float) -> np.ndarray:
    """One search move from the contact pose ``T``: 'rx' or 'ry' turns the probe about its own
    x or y axis through the TCP by ``amount`` deg, 'y' slides it along its y axis by ``amount``
    mm; the result is kept on the surface (seat_on_surface)."""
    out = T.copy()
    if axis == 'rx':
        out[:3, :3] = T[:3, :3] @ axis_rotation(0, amount)
    elif axis == 'ry':
        out[:3, :3] = T[:3, :3] @ axis_rotation(1, amount)
    elif axis == 'y':
        out[:3, 3] = T[:3, 3] + amount * 1e-3 * T[:3, 1]
    else:
        raise ValueError(f"search axis must be 'rx', 'ry' or 'y', got {axis!r}")
    return seat_on_surface(out, surface_z_m)


def area_fraction(mask: np.ndarray, probe: ConvexProbe = ConvexProbe()) -> float:
    """Lumen area over sector area of a (beams, samples) polar mask: each sample weighted by the
    image area it stands for, so this is what us_perception's mask px / sector px measures on the
    scan-converted image (without its pixel rounding)."""
    areas = probe.sample_areas_m2()
    return float((mask * areas).sum() / areas.sum())


def face_points_xy(T: np.ndarray, probe: ConvexProbe = ConvexProbe()) -> np.ndarray:
    """(beams + 4, 2) world x, y of the array's face points and of the model's capsule face
    corners (+-23 mm along probe x, +-12 mm along probe y from the TCP)."""
    R, t = T[:3, :3], T[:3, 3]
    face = probe.points_probe()[:, 0, :] @ R.T + t
    corners = np.array([[sx * FACE_HALF_LENGTH_M, sy * FACE_HALF_WIDTH_M, 0.0]
                        for sx in (-1, 1) for sy in (-1, 1)]) @ R.T + t
    return np.vstack([face, corners])[:, :2]


def face_over_block(T: np.ndarray, box: np.ndarray, probe: ConvexProbe = ConvexProbe(),
                    margin_m: float = 0.002) -> bool:
    """Whether every face point (face_points_xy) lies over the block's top, ``margin_m`` inside
    its edges."""
    xy = face_points_xy(T, probe)
    box = np.asarray(box, float)
    return bool(np.all(xy >= box[0, :2] + margin_m) and np.all(xy <= box[1, :2] - margin_m))


def contact_scene(template: UsScene, T: np.ndarray,
                  force_n: float = CONTACT_FORCE_N) -> UsScene:
    """``template`` (the World's scene: surface, lumen, block) with the probe at ``T`` pressing
    ``force_n``."""
    return UsScene(probe_T_world=T, surface_z_m=template.surface_z_m,
                   lumen_centre_m=template.lumen_centre_m, lumen_radii_m=template.lumen_radii_m,
                   contact_force_n=force_n, t_ns=template.t_ns,
                   tissue_box_m=template.tissue_box_m)


@dataclass(frozen=True)
class BestView:
    """The best single-axis search move from a contact pose: axis ('rx', 'ry' deg or 'y' mm),
    amount, and the area fraction it sees (0.0 and axis '' when nothing is seen)."""

    axis: str
    amount: float
    area: float


def best_view(T_contact: np.ndarray, template: UsScene, synth, *,
              rot_step_deg: float = 2.0, y_step_mm: float = 3.0,
              require_on_block: bool = True) -> BestView:
    """Sweep each search axis over DIMC's widest range from the contact pose and return the move
    with the largest exact-mask area (moves whose face leaves the block are skipped unless told
    otherwise). ``synth`` is a BModeSynthesizer (its ``truth``: geometry only, no speckle)."""
    best = BestView('', 0.0, 0.0)
    box = template.tissue_box_m
    sweeps = (('rx', np.arange(-SEARCH_ROT_DEG, SEARCH_ROT_DEG + 1e-9, rot_step_deg)),
              ('ry', np.arange(-SEARCH_ROT_DEG, SEARCH_ROT_DEG + 1e-9, rot_step_deg)),
              ('y', np.arange(-SEARCH_Y_MM, SEARCH_Y_MM + 1e-9, y_step_mm)))
    for axis, amounts in sweeps:
        for a in amounts:
            T = search_T_world(T_contact, axis, float(a), template.surface_z_m)
            if require_on_block and box is not None and not face_over_block(T, box, synth.probe,
                                                                              0.0):
                continue
            mask, _, coupled = synth.truth(contact_scene(template, T))
            area = area_fraction(mask, synth.probe) if coupled else 0.0
            if area > best.area:
                best = BestView(axis, float(a), area)
    return best


# -- poses drawn from a seed (the blind test's seven, written down before any run) ----------------

HOME_DEG = (0.0, -90.0, 90.0, -90.0, -90.0, 0.0)
DRAW_RANGES = {'x_mm': (-22.0, 22.0), 'y_abs_mm': (24.0, 45.0), 'rx_deg': (-18.0, 18.0),
               'ry_deg': (-8.0, 8.0)}
"""Where drawn poses come from: the span of the shipped eight (the elevation offset's sign is
drawn too). A draw is kept only if it passes :func:`vet`."""


def vet(pose: BlindPose, template: UsScene, tool_T_flange: np.ndarray, synth) -> str:
    """'' when ``pose`` is a valid blind start pose on the phantom of ``template`` (the World's
    scene at rest), else why not: reachable (FR5 IK within the joint limits), the face over the
    gel block at the start and at contact, imaging tissue but no lumen at contact, also with the
    lumen radii 8 % larger, and findable within DIMC's widest search (:func:`best_view` >=
    ``FINDABLE_AREA``, the face still over the block)."""
    from fr5_emulator.kinematics import Fr5Kinematics, within_limits
    start = start_T_world(pose, template.lumen_centre_m, template.surface_z_m)
    q = Fr5Kinematics(tool_T_flange).ik(start, HOME_DEG)
    if q is None or not within_limits(q):
        return 'not reachable within the joint limits'
    contact = seat_on_surface(start, template.surface_z_m)
    box = template.tissue_box_m
    if box is not None and not (face_over_block(start, box, synth.probe)
                                and face_over_block(contact, box, synth.probe)):
        return 'the probe face is not over the gel block'
    mask, coupling, coupled = synth.truth(contact_scene(template, contact))
    if not coupled or coupling <= 0.9:
        return 'not imaging tissue at contact'
    if mask.sum() > 0:
        return 'the lumen is in view at contact'
    larger = UsScene(probe_T_world=contact, surface_z_m=template.surface_z_m,
                     lumen_centre_m=template.lumen_centre_m,
                     lumen_radii_m=np.asarray(template.lumen_radii_m) * 1.08,
                     contact_force_n=CONTACT_FORCE_N, t_ns=template.t_ns,
                     tissue_box_m=template.tissue_box_m)
    if synth.truth(larger)[0].sum() > 0:
        return 'the lumen is within the 8 % margin of the view at contact'
    if best_view(contact, template, synth).area < FINDABLE_AREA:
        return 'not findable within the search range'
    return ''


def draw(seed: int, n: int, template: UsScene, tool_T_flange: np.ndarray, synth, *,
         max_tries: int = 500) -> tuple[BlindPose, ...]:
    """``n`` blind start poses drawn from ``seed`` (uniform over :data:`DRAW_RANGES`, each
    passing :func:`vet`), named ``s<seed>p<k>``. Deterministic in the seed; ValueError if
    ``max_tries`` draws did not give ``n``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f'draw: seed must be an integer >= 0, got {seed!r}')
    rng = np.random.default_rng([int(seed), 0x626C696E64])     # 'blind'
    out: list[BlindPose] = []
    r = DRAW_RANGES
    for _ in range(max_tries):
        if len(out) == n:
            break
        sign = 1.0 if rng.random() < 0.5 else -1.0
        pose = BlindPose(f's{seed}p{len(out) + 1}',
                         x_mm=round(float(rng.uniform(*r['x_mm'])), 1),
                         y_mm=round(sign * float(rng.uniform(*r['y_abs_mm'])), 1),
                         rx_deg=round(float(rng.uniform(*r['rx_deg'])), 1),
                         ry_deg=round(float(rng.uniform(*r['ry_deg'])), 1))
        if not vet(pose, template, tool_T_flange, synth):
            out.append(pose)
    if len(out) < n:
        raise ValueError(f'draw: only {len(out)} of {n} poses passed the checks in '
                         f'{max_tries} draws (seed {seed})')
    return tuple(out)


def to_dict(pose: BlindPose) -> dict:
    return {'name': pose.name, 'x_mm': pose.x_mm, 'y_mm': pose.y_mm, 'rx_deg': pose.rx_deg,
            'ry_deg': pose.ry_deg, 'rz_deg': pose.rz_deg, 'height_mm': pose.height_mm}


def from_dict(d: dict) -> BlindPose:
    try:
        return BlindPose(str(d['name']), float(d['x_mm']), float(d['y_mm']),
                         float(d['rx_deg']), float(d['ry_deg']), float(d.get('rz_deg', 0.0)),
                         float(d.get('height_mm', 5.0)))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f'blind pose {d!r}: {exc}') from None


def parse(text: str) -> BlindPose:
    """A pose from text: a shipped name (``pose3``) or ``NAME:x_mm,y_mm,rx_deg,ry_deg[,rz_deg]``
    (a drawn pose, as the blind test's poses file gives it; see :func:`spec`)."""
    name, sep, values = text.strip().partition(':')
    if not sep:
        return get(name)
    try:
        v = [float(x) for x in values.split(',')]
    except ValueError:
        raise ValueError(f'blind pose {text!r}: values must be numbers') from None
    if len(v) not in (4, 5) or not name:
        raise ValueError(f'blind pose {text!r}: NAME:x_mm,y_mm,rx_deg,ry_deg[,rz_deg]')
    return BlindPose(name, *v)


def spec(pose: BlindPose) -> str:
    """The text :func:`parse` reads back as ``pose`` (the start height is the default)."""
    return (f'{pose.name}:{pose.x_mm:g},{pose.y_mm:g},{pose.rx_deg:g},{pose.ry_deg:g},'
            f'{pose.rz_deg:g}')
