"""Random probe-on-phantom scenes for training and held-out evaluation, rendered by the simulator.

A scene: the gel surface at z = 0 (world), a water lumen (an ellipsoid whose radii follow its
volume, as sim_phantom/world.py sizes the phantom's lumen) at some depth and offset, and the probe
pressed on the surface with some force, rotated in-plane (about its y axis: the lumen shifts
laterally), tilted out of plane (about x: the cut through the lumen changes its area) and turned
about the beam. Some scenes have no contact (probe lifted) or no lumen in the plane.

A share of the scenes (P_BLOCK) has the bladder phantom's gel block (UsScene.tissue_box_m, as
World.us_scene() fills it from the gel geom of models/bladder_phantom.xml): a 160 x 120 x 60 mm box
whose top is the surface, tissue only inside it, a bright table line under its bottom and nothing
beyond its bottom or sides. The probe sits anywhere over the block's top out to its edges, tilted
in-plane and out of plane up to BLOCK_TILT_DEG, turned about the beam with the block's long side
along or across the image plane; the lumen (40-160 mL, as the phantom's syringe fills it) lies
inside the block near its centre, in the image plane or out of it. The rest keep the infinite
tissue of the force bench (no box); those scenes are the same as before the block was added (the
block's draws use their own generator).

Splits hold out whole bands of the three quantities the issue names, so the test set has lumen
volumes, depths and contact forces never seen in training:

    quantity            train                    test (held out)
    lumen volume, mL    15-55, 85-160            55-85, 160-220
    lumen depth, mm     22-38, 52-70             38-52, 70-85
    contact force, N    0.3-1.0, 1.6-4.0         1.0-1.6
(each test scene draws at least one quantity from a held-out band; 'val' draws like 'train' with
other seeds). Seeds: the scene and speckle seeds of split s, index i are (split id, i), so every
frame is reproducible. Block scenes draw volume and depth from the same bands cut to the block
(BLOCK_VOLUME_ML, BLOCK_DEPTH_M).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from sim_phantom.ultrasound.scene import axis_rotation
from sim_phantom.world import LUMEN_ASPECT, lumen_radii_m

SPLITS = {'train': 1, 'val': 2, 'test': 3}
TRAIN_BANDS = {
    'volume_ml': ((15.0, 55.0), (85.0, 160.0)),
    'depth_m': ((0.022, 0.038), (0.052, 0.070)),
    'force_n': ((0.3, 1.0), (1.6, 4.0)),
}
TEST_BANDS = {
    'volume_ml': ((55.0, 85.0), (160.0, 220.0)),
    'depth_m': ((0.038, 0.052), (0.070, 0.085)),
    'force_n': ((1.0, 1.6),),
}
P_NO_CONTACT = 0.08                     # probe lifted off the surface
P_NO_LUMEN = 0.08                       # lumen far outside the image plane
P_BLOCK = 0.6                           # scenes with the phantom's gel block
BLOCK_SIZE_M = (0.16, 0.12, 0.06)       # models/bladder_phantom.xml, geom 'gel' (full extents)
BLOCK_VOLUME_ML = (40.0, 160.0)
BLOCK_DEPTH_M = (0.022, 0.045)          # lumen centre below the block's top
BLOCK_TILT_DEG = 30.0
BLOCK_LUMEN_OFFSET_M = (0.02, 0.015)    # lumen centre within +- this of the block's centre


@dataclass(frozen=True)
class SceneSpec:
    """The drawn quantities of one scene (SI units, angles in degrees)."""

    split: str
    index: int
    volume_ml: float
    depth_m: float            # lumen centre below the surface
    force_n: float            # 0 when lifted
    contact: bool
    lateral_m: float          # lumen centre offset along world x from under the TCP
    elevation_m: float        # lumen centre offset along world y (out of plane)
    inplane_deg: float        # rotation about the probe's y axis
    tilt_deg: float           # rotation about the probe's x axis (out of plane)
    yaw_deg: float            # rotation about the beam axis
    aspect: tuple[float, float, float]
    lift_m: float = 0.005     # TCP height above the surface when not in contact
    block_m: tuple[float, float, float] | None = None
    """The gel block's extents along world x, y, z (its top is the surface), None = infinite
    tissue."""
    block_offset_m: tuple[float, float] = (0.0, 0.0)
    """The TCP's offset from the block's centre along world x, y."""


def _band(rng: np.random.Generator, bands: tuple[tuple[float, float], ...]) -> float:
    widths = np.array([b - a for a, b in bands])
    k = rng.choice(len(bands), p=widths / widths.sum())
    return float(rng.uniform(*bands[k]))


def _cut(bands: tuple[tuple[float, float], ...],
         limits: tuple[float, float]) -> tuple[tuple[float, float], ...]:
    """The parts of ``bands`` inside ``limits`` (empty pieces dropped)."""
    out = tuple((max(a, limits[0]), min(b, limits[1])) for a, b in bands)
    return tuple((a, b) for a, b in out if b > a)


def draw_spec(split: str, index: int) -> SceneSpec:
    """The scene of ``split`` number ``index`` (deterministic)."""
    if split not in SPLITS:
        raise ValueError(f'unknown split {split!r} (known: {", ".join(SPLITS)})')
    if np.random.default_rng((SPLITS[split], index, 13)).random() < P_BLOCK:
        return _draw_block_spec(split, index)
    rng = np.random.default_rng((SPLITS[split], index, 7))
    quantities = {}
    if split == 'test':
        held = set(rng.choice(list(TEST_BANDS), size=int(rng.integers(1, 4)), replace=False))
    else:
        held = set()
    for name in TRAIN_BANDS:
        quantities[name] = _band(rng, TEST_BANDS[name] if name in held else TRAIN_BANDS[name])
    contact = rng.random() >= P_NO_CONTACT
    no_lumen = rng.random() < P_NO_LUMEN
    r = lumen_radii_m(quantities['volume_ml'], LUMEN_ASPECT)
    lateral = float(rng.uniform(-0.06, 0.06))
    elevation = float(rng.normal(0.0, 0.35 * r[1]))
    if no_lumen:
        elevation = float(rng.choice([-1.0, 1.0]) * rng.uniform(1.5 * r[1] + 0.01, 0.08))
    aspect = tuple(float(a * rng.uniform(0.85, 1.15)) for a in LUMEN_ASPECT)
    return SceneSpec(split=split, index=index, volume_ml=quantities['volume_ml'],
                     depth_m=quantities['depth_m'],
                     force_n=quantities['force_n'] if contact else 0.0, contact=contact,
                     lateral_m=lateral, elevation_m=elevation,
                     inplane_deg=float(rng.uniform(-15.0, 15.0)),
                     tilt_deg=float(rng.normal(0.0, 4.0)), yaw_deg=float(rng.uniform(-10, 10)),
                     aspect=aspect)


def _draw_block_spec(split: str, index: int) -> SceneSpec:
    """A scene on the gel block (its own generator, so the infinite-tissue scenes are unchanged)."""
    rng = np.random.default_rng((SPLITS[split], index, 17))
    limits = {'volume_ml': BLOCK_VOLUME_ML, 'depth_m': BLOCK_DEPTH_M, 'force_n': (0.0, 1e9)}
    train = {k: _cut(v, limits[k]) for k, v in TRAIN_BANDS.items()}
    test = {k: _cut(v, limits[k]) for k, v in TEST_BANDS.items()}
    if split == 'test':
        held = set(rng.choice(list(test), size=int(rng.integers(1, 4)), replace=False))
    else:
        held = set()
    q = {name: _band(rng, test[name] if name in held else train[name]) for name in train}
    contact = rng.random() >= P_NO_CONTACT
    aspect = tuple(float(a * rng.uniform(0.85, 1.15)) for a in LUMEN_ASPECT)
    r = lumen_radii_m(q['volume_ml'], aspect)
    # The phantom's image plane (probe x) runs along the block's short side at home; the
    # controller may turn it either way, so the block's long side lies along world x or y.
    sx, sy, sz = BLOCK_SIZE_M
    if rng.random() < 0.5:
        sx, sy = sy, sx
    # The lumen near the block's centre, the probe anywhere over the block's top (a controller's
    # search reaches the edges), half of them aimed at the lumen's centre plane.
    lumen_xy = np.array([rng.uniform(-1.0, 1.0) * BLOCK_LUMEN_OFFSET_M[0],
                         rng.uniform(-1.0, 1.0) * BLOCK_LUMEN_OFFSET_M[1]])
    if rng.random() < 0.5:
        probe_xy = np.array([rng.uniform(-sx / 2, sx / 2), rng.uniform(-sy / 2, sy / 2)])
    else:
        probe_xy = lumen_xy + np.array([rng.normal(0.0, 0.02), rng.normal(0.0, 0.4 * r[1])])
        probe_xy = np.clip(probe_xy, [-sx / 2, -sy / 2], [sx / 2, sy / 2])
    big = rng.random() < 0.6
    t = BLOCK_TILT_DEG if big else 10.0
    return SceneSpec(split=split, index=index, volume_ml=q['volume_ml'], depth_m=q['depth_m'],
                     force_n=q['force_n'] if contact else 0.0, contact=contact,
                     lateral_m=float(lumen_xy[0] - probe_xy[0]),
                     elevation_m=float(lumen_xy[1] - probe_xy[1]),
                     inplane_deg=float(rng.uniform(-t, t)),
                     tilt_deg=float(np.clip(rng.normal(0.0, t / 2), -t, t)),
                     yaw_deg=float(rng.uniform(-20.0, 20.0)), aspect=aspect,
                     block_m=(float(sx), float(sy), float(sz)),
                     block_offset_m=(float(probe_xy[0]), float(probe_xy[1])))


def block_box_m(spec: SceneSpec) -> np.ndarray | None:
    """The spec's tissue box (UsScene.tissue_box_m: world corners, the TCP at the origin above
    the block's top z = 0), or None without a block."""
    if spec.block_m is None:
        return None
    sx, sy, sz = spec.block_m
    cx, cy = -spec.block_offset_m[0], -spec.block_offset_m[1]
    return np.array([[cx - sx / 2, cy - sy / 2, -sz], [cx + sx / 2, cy + sy / 2, 0.0]])


def no_contact_spec(index: int) -> SceneSpec:
    """A held-out scene without coupling: the probe lifted 0.5-20 mm off the surface (even
    indices) or resting on it with less than the synthesizer's minimum coupling force (odd)."""
    spec = draw_spec('test', 100_000 + index)
    rng = np.random.default_rng((SPLITS['test'], index, 11))
    if index % 2 == 0:
        return replace(spec, contact=False, force_n=0.0, lift_m=float(rng.uniform(5e-4, 0.02)))
    return replace(spec, contact=True, force_n=float(rng.uniform(0.0, 0.1)))


def probe_pose(inplane_deg: float, tilt_deg: float, yaw_deg: float,
               lift_m: float = 0.0) -> np.ndarray:
    """4x4 probe pose over the surface z = 0: beam pointing down (probe z = -world z, x = world x),
    then turned about the beam, tilted about x and rotated in-plane about y, in the probe frame.
    The TCP is at the origin, ``lift_m`` above the surface."""
    base = np.diag([1.0, -1.0, -1.0])
    R = (base @ axis_rotation(2, yaw_deg) @ axis_rotation(0, tilt_deg)
         @ axis_rotation(1, inplane_deg))
    T = np.eye(4)
    T[:3, :3] = R
    T[2, 3] = lift_m
    return T


def scene_of(spec: SceneSpec):
    """The simulator's UsScene for a spec (imports sim_phantom: training and evaluation only)."""
    from sim_phantom.ultrasound import UsScene
    T = probe_pose(spec.inplane_deg, spec.tilt_deg, spec.yaw_deg,
                   lift_m=0.0 if spec.contact else spec.lift_m)
    r = lumen_radii_m(spec.volume_ml, spec.aspect)
    # The lumen's top stays under the surface (a bladder is never cut open by the gel's top).
    depth = max(spec.depth_m, r[2] + 0.004)
    centre = np.array([spec.lateral_m, spec.elevation_m, -depth])
    return UsScene(probe_T_world=T, surface_z_m=0.0, lumen_centre_m=centre, lumen_radii_m=r,
                   contact_force_n=spec.force_n, tissue_box_m=block_box_m(spec))


@dataclass(frozen=True)
class Sample:
    """A rendered scene: the polar frame (samples x beams, as published), its exact polar mask
    (same layout, 0/1), the ground-truth coupling and the spec."""

    spec: SceneSpec
    polar: np.ndarray
    polar_mask: np.ndarray
    coupling: float
    coupled: bool


SETS = {**{s: partial(draw_spec, s) for s in SPLITS}, 'no_contact': no_contact_spec}


def render(split: str, start: int, count: int) -> Iterator[Sample]:
    """Scenes ``start`` .. ``start + count - 1`` of ``split`` (a split or 'no_contact'),
    rendered (one synthesizer per set; the frame index picks the speckle)."""
    from sim_phantom.ultrasound import BModeSynthesizer, ConvexProbe
    synth = BModeSynthesizer(ConvexProbe(), seed=SPLITS.get(split, 4))
    for i in range(start, start + count):
        spec = SETS[split](i)
        f = synth.render(scene_of(spec), frame_index=i)
        yield Sample(spec=spec, polar=np.ascontiguousarray(f.polar.T),
                     polar_mask=np.ascontiguousarray(f.mask.T), coupling=f.coupling,
                     coupled=f.coupled)
