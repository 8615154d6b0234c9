"""Rendered scenes as sector-image arrays, cached on disk (the cache is a speed-up only: it is keyed
by everything that changes its content, and rebuilt when missing)."""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sim_phantom.ultrasound import training_scenes as scenes
from us_perception.geometry import ScanConverter

CACHE_VERSION = 2                     # 2: scenes on the gel block (training_scenes.P_BLOCK)


@dataclass(frozen=True)
class SectorSet:
    polar: np.ndarray         # (N, samples, beams) uint8, as published
    images: np.ndarray        # (N, H, W) uint8 sector images
    masks: np.ndarray         # (N, H, W) uint8 0/1 exact sector masks
    coupling: np.ndarray      # (N,) ground-truth coupling level
    coupled: np.ndarray       # (N,) bool
    specs: list[scenes.SceneSpec]


def build(split: str, start: int, count: int, converter: ScanConverter,
          cache_dir: Path | None = None, progress: bool = False) -> SectorSet:
    key = hashlib.sha256(json.dumps([CACHE_VERSION, split, start, count,
                                     asdict(converter.geometry)]).encode()).hexdigest()[:16]
    path = cache_dir / f'{split}_{start}_{count}_{key}.npz' if cache_dir else None
    specs = [scenes.SETS[split](i) for i in range(start, start + count)]
    if path is not None and path.exists():
        z = np.load(path)
        return SectorSet(z['polar'], z['images'], z['masks'], z['coupling'], z['coupled'], specs)
    H, W = converter.sector_shape
    S, B = converter.polar_shape
    polar = np.empty((count, S, B), np.uint8)
    images = np.empty((count, H, W), np.uint8)
    masks = np.empty((count, H, W), np.uint8)
    coupling = np.empty(count)
    coupled = np.empty(count, bool)
    it = scenes.render(split, start, count)
    if progress:
        from tqdm import tqdm
        it = tqdm(it, total=count, desc=f'render {split}', unit='frame', disable=None)
    for k, s in enumerate(it):
        polar[k] = s.polar
        images[k] = converter.convert(s.polar)
        masks[k] = converter.convert_mask(s.polar_mask)
        coupling[k] = s.coupling
        coupled[k] = s.coupled
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix('.tmp.npz')
        np.savez(tmp, polar=polar, images=images, masks=masks, coupling=coupling,
                 coupled=coupled)
        tmp.replace(path)
    return SectorSet(polar, images, masks, coupling, coupled, specs)
