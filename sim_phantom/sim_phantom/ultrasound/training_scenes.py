"""Random probe-on-phantom scenes for training and held-out evaluation, rendered by the simulator.

A scene: the gel surface at z = 0 (world), a water lumen (an ellipsoid whose radii follow its
volume, as sim_phantom/world.py sizes the phantom's lumen) at some depth and offset, and the probe
pressed on the surface with some force, rotated in-plane (about its y axis: the lumen shifts
laterally), tilted out of plane (about x: the cut through the lumen changes its area) and turned
about the beam. Some scenes have no contact (probe lifted) or no lumen in the plane.

Splits hold out whole bands of the three quantities the issue names, so the test set has lumen
volumes, depths and contact forces never seen in training:

    quantity            train                    test (held out)
    lumen volume, mL    15-55, 85-160            55-85, 160-220
    lumen depth, mm     22-38, 52-70             38-52, 70-85
    contact force, N    0.3-1.0, 1.6-4.0         1.0-1.6
(each test scene draws at least one quantity from a held-out band; 'val' draws like 'train' with
other seeds). Seeds: the scene and speckle seeds of split s, index i are (split id, i), so every
frame is reproducible.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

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


def _band(rng: np.random.Generator, bands: tuple[tuple[float, float], ...]) -> float:
    widths = np.array([b - a for a, b in bands])
    k = rng.choice(len(bands), p=widths / widths.sum())
    return float(rng.uniform(*bands[k]))


def draw_spec(split: str, index: int) -> SceneSpec:
    """The scene of ``split`` number ``index`` (deterministic)."""
    if split not in SPLITS:
        raise ValueError(f'unknown split {split!r} (known: {", ".join(SPLITS)})')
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


def no_contact_spec(index: int) -> SceneSpec:
    """A held-out scene without coupling: the probe lifted 0.5-20 mm off the surface (even
    indices) or resting on it with less than the synthesizer's minimum coupling force (odd)."""
    spec = draw_spec('test', 100_000 + index)
    rng = np.random.default_rng((SPLITS['test'], index, 11))
    if index % 2 == 0:
        return replace(spec, contact=False, force_n=0.0, lift_m=float(rng.uniform(5e-4, 0.02)))
    return replace(spec, contact=True, force_n=float(rng.uniform(0.0, 0.1)))


def _rot(axis: int, deg: float) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(3)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def probe_pose(inplane_deg: float, tilt_deg: float, yaw_deg: float,
               lift_m: float = 0.0) -> np.ndarray:
    """4x4 probe pose over the surface z = 0: beam pointing down (probe z = -world z, x = world x),
    then turned about the beam, tilted about x and rotated in-plane about y, in the probe frame.
    The TCP is at the origin, ``lift_m`` above the surface."""
    base = np.diag([1.0, -1.0, -1.0])
    R = base @ _rot(2, yaw_deg) @ _rot(0, tilt_deg) @ _rot(1, inplane_deg)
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
                   contact_force_n=spec.force_n)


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
