"""Held-out evaluation of a segmentation backend and of the gates, against the simulator's exact
ground truth.

    us_perception_eval                               # the committed ONNX model, 800 test frames
    us_perception_eval --backend classical --out results/perception_eval_classical.md

What it measures (the issue's acceptance numbers):
- Dice of the segmenter on every held-out frame that is coupled and shows a lumen (ground-truth
  mask area >= the gate's minimum), also per held-out quantity (volume, depth, force band);
- on frames that the pipeline passes and whose ground-truth mask passes the same plausibility
  gate: |dx - dx_true| and |area - area_true| / area_true, with dx and area computed from the
  ground-truth sector mask by the same feature code;
- Dice on the scenes with the phantom's gel block and on those with infinite tissue apart, and the
  false-lumen rate: the share of coupled frames without a lumen in view (ground-truth area below
  the gate's minimum) that the pipeline passes as valid, on the block (where the dark region under
  the table line and beyond the block's sides is not lumen) and without it;
- the coupling gate: the share of no-contact frames (lifted, or resting below the minimum
  coupling force; their own scene set) it rejects, and the share of well-coupled held-out frames
  (ground-truth coupling >= 0.8) it rejects.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path

import numpy as np

from sim_datasets.perception import data
from sim_phantom.ultrasound import training_scenes as scenes
from us_perception.geometry import ScanConverter, SectorGeometry
from us_perception.metrics import dice
from us_perception.pipeline import PerceptionPipeline, PipelineConfig
from us_perception.segmenters import default_model_path, make_segmenter

WELL_COUPLED = 0.8
REPO = Path(__file__).resolve().parents[3]


def _held(spec: scenes.SceneSpec) -> list[str]:
    """Which quantities of a test scene fall in a held-out band."""
    out = []
    for name, bands in scenes.TEST_BANDS.items():
        v = getattr(spec, name)
        if any(a <= v <= b for a, b in bands) and not (name == 'force_n' and not spec.contact):
            out.append(name)
    return out


def _stats(x: list[float]) -> dict:
    a = np.asarray(x, float)
    if a.size == 0:
        return {'n': 0}
    return {'n': int(a.size), 'mean': float(a.mean()), 'median': float(np.median(a)),
            'p5': float(np.percentile(a, 5)), 'p95': float(np.percentile(a, 95)),
            'max': float(a.max()), 'min': float(a.min())}


def _shown(path: Path | None) -> str:
    """A path as the results show it: relative to the working directory when inside it (the
    committed results then name no machine's folders)."""
    if path is None:
        return ''
    p = Path(path).resolve()
    try:
        return str(p.relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(p)


def evaluate(model_path: Path | None, *, backend: str = 'onnx', count: int = 800,
             no_contact: int = 300, cache: Path | None = None, threads: int = 2) -> dict:
    conv = ScanConverter(SectorGeometry())
    cfg = PipelineConfig()
    seg = make_segmenter(backend, model_path=model_path, threads=threads,
                         shape=conv.sector_shape, sector_mask=conv.sector)
    pipe = PerceptionPipeline(cfg, seg)
    test = data.build('test', 0, count, conv, cache, progress=True)
    nc = data.build('no_contact', 0, no_contact, conv, cache, progress=True)
    dice_all, dice_by = [], {k: [] for k in scenes.TEST_BANDS}
    dice_kind = {'block': [], 'open': []}
    empty = {'block': [0, 0], 'open': [0, 0]}            # [frames, passed as valid]
    dx_err, area_err = [], []
    well, well_rejected = 0, 0
    seg_s = []
    for i, spec in enumerate(test.specs):
        gt = test.masks[i]
        gtf = pipe.extractor.extract(gt, 1.0, True)
        res = pipe.process(test.polar[i])
        if test.coupling[i] >= WELL_COUPLED:
            well += 1
            well_rejected += res.features.gate_reason == 'no_coupling'
        if test.coupled[i] and gtf.area >= cfg.gate.min_area:
            pred = pipe.segmenter.segment(test.images[i]) & conv.sector
            d = dice(pred, gt)
            dice_all.append(d)
            dice_kind['block' if spec.block_m is not None else 'open'].append(d)
            for k in _held(spec):
                dice_by[k].append(d)
            if res.features.valid:
                seg_s.append(res.times.segment_s)
        if test.coupled[i] and gtf.area < cfg.gate.min_area:
            e = empty['block' if spec.block_m is not None else 'open']
            e[0] += 1
            e[1] += res.features.valid
        if res.features.valid and gtf.valid:
            dx_err.append(abs(res.features.dx - gtf.dx))
            area_err.append(abs(res.features.area - gtf.area) / gtf.area)
    nc_rejected = sum(pipe.process(p).features.gate_reason == 'no_coupling' for p in nc.polar)
    return {
        'backend': backend, 'model': _shown(model_path) if backend != 'classical' else '',
        'test_frames': count, 'dice': _stats(dice_all),
        'dice_held_out': {k: _stats(v) for k, v in dice_by.items()},
        'dice_by_tissue': {k: _stats(v) for k, v in dice_kind.items()},
        'false_lumen': {k: {'frames': n, 'passed': v, 'rate': v / n if n else None}
                        for k, (n, v) in empty.items()},
        'dx_abs_error': _stats(dx_err), 'area_rel_error': _stats(area_err),
        'coupling': {'no_contact_frames': no_contact,
                     'no_contact_rejected': nc_rejected / no_contact,
                     'well_coupled_frames': well,
                     'well_coupled_rejected': well_rejected / max(well, 1)},
        'segment_ms_median': 1e3 * float(np.median(seg_s)) if seg_s else None,
    }


def summary(r: dict) -> str:
    c = r['coupling']
    return (f"{r['backend']}: Dice mean {r['dice']['mean']:.3f} (p5 {r['dice']['p5']:.3f}, "
            f"n {r['dice']['n']}); |dx| error mean {r['dx_abs_error']['mean']:.4f} p95 "
            f"{r['dx_abs_error']['p95']:.4f} max {r['dx_abs_error']['max']:.4f}; area error "
            f"mean {100 * r['area_rel_error']['mean']:.1f} % p95 "
            f"{100 * r['area_rel_error']['p95']:.1f} % (n {r['area_rel_error']['n']}); coupling "
            f"gate rejects {100 * c['no_contact_rejected']:.1f} % of {c['no_contact_frames']} "
            f"no-contact and {100 * c['well_coupled_rejected']:.1f} % of "
            f"{c['well_coupled_frames']} well-coupled frames")


def _table(r: dict) -> list[str]:
    rows = ['| metric | value |', '|---|---|']
    d = r['dice']
    rows.append(f"| Dice, all held-out lumen frames (n {d['n']}) | mean {d['mean']:.3f}, median "
                f"{d['median']:.3f}, p5 {d['p5']:.3f}, min {d['min']:.3f} |")
    for k, v in r['dice_held_out'].items():
        if v['n']:
            rows.append(f"| Dice, {k} in a held-out band (n {v['n']}) | mean {v['mean']:.3f}, "
                        f"p5 {v['p5']:.3f} |")
    names = {'block': "on the phantom's gel block", 'open': 'infinite tissue'}
    for k, v in r.get('dice_by_tissue', {}).items():
        if v['n']:
            rows.append(f"| Dice, {names[k]} (n {v['n']}) | mean {v['mean']:.3f}, p5 "
                        f"{v['p5']:.3f}, min {v['min']:.3f} |")
    for k, v in r.get('false_lumen', {}).items():
        if v['frames']:
            rows.append(f"| false lumen: frames without a lumen in view passed as valid, "
                        f"{names[k]} (n {v['frames']}) | {100 * v['rate']:.1f} % |")
    e = r['dx_abs_error']
    rows.append(f"| abs dx error, valid frames (n {e['n']}) | mean {e['mean']:.4f}, p95 "
                f"{e['p95']:.4f}, max {e['max']:.4f} |")
    a = r['area_rel_error']
    rows.append(f"| relative area error, valid frames (n {a['n']}) | mean "
                f"{100 * a['mean']:.1f} %, p95 {100 * a['p95']:.1f} %, max "
                f"{100 * a['max']:.1f} % |")
    c = r['coupling']
    rows.append(f"| coupling gate: no-contact frames rejected (n {c['no_contact_frames']}) | "
                f"{100 * c['no_contact_rejected']:.1f} % |")
    rows.append(f"| coupling gate: well-coupled frames rejected (n {c['well_coupled_frames']}) | "
                f"{100 * c['well_coupled_rejected']:.1f} % |")
    return rows


def report_markdown(r: dict, argv: list[str]) -> str:
    return '\n'.join([f"# Perception on held-out synthetic frames: {r['backend']}", '',
                      f"Command: `{' '.join(['us_perception_eval', *argv[1:]])}`  ",
                      f'Generated {datetime.date.today().isoformat()}.', '', *_table(r), ''])


def model_card(info: dict, r: dict, files: dict, argv: list[str]) -> str:
    tr = '; '.join(f'{k} {" and ".join(f"{a:g}-{b:g}" for a, b in v)}'
                   for k, v in scenes.TRAIN_BANDS.items())
    te = '; '.join(f'{k} {" and ".join(f"{a:g}-{b:g}" for a, b in v)}'
                   for k, v in scenes.TEST_BANDS.items())
    lines = [
        '# Model card: unet_bladder', '',
        'Lumen (bladder) segmentation of convex-probe B-mode sector images for `us_perception`.',
        '',
        '## Model',
        f"- U-Net (`us_perception/unet.py`), channels 8-16-32-64-128, {info['parameters']:,} "
        'parameters, batch norm, one logit per pixel; mask = logit > 0. It runs at 1/'
        f"{info.get('downsample', 1)} of the sector image's resolution (average pooling in, "
        'bilinear upsampling of the logits out, both inside the exported graph).',
        '- Input: the 256 x 192 sector image of `us_perception.geometry.SectorGeometry()` '
        '(1.03 mm pixels), gray / 255, float32 (1, 1, 192, 256).',
        *[f"- `{n}`: {v['bytes'] / 1e6:.2f} MB, sha256 `{v['sha256']}`" for n, v in files.items()],
        '',
        '## Data',
        '- Frames rendered by the simulator (`sim_phantom.ultrasound.BModeSynthesizer`, its '
        'default C10UR-like probe and tissue parameters) from random scenes of '
        '`sim_phantom/ultrasound/training_scenes.py`: a water lumen (ellipsoid, radii from its '
        'volume, '
        'aspect 1.3:1:0.9 with 15 % jitter) under a gel surface, the probe pressed with some '
        'force, '
        'rotated in-plane up to 15 deg, tilted out of plane (SD 4 deg), turned about the beam up '
        'to 10 deg, the lumen up to 60 mm to the side; 8 % of scenes lifted off the surface, 8 % '
        'with the lumen out of the plane. '
        f"{100 * scenes.P_BLOCK:.0f} % of the scenes have the bladder phantom's gel block "
        f"({' x '.join(f'{1e3 * v:g}' for v in scenes.BLOCK_SIZE_M)} mm, its top the surface: "
        'tissue only inside it, a bright table line under it, nothing beyond its bottom or '
        'sides): the probe anywhere over its top out to the edges (half of the scenes aimed at '
        f'the lumen), tilted in-plane and out of plane up to {scenes.BLOCK_TILT_DEG:g} deg, '
        "turned up to 20 deg about the beam, the block's long side along or across the image "
        f'plane, the lumen {scenes.BLOCK_VOLUME_ML[0]:g}-{scenes.BLOCK_VOLUME_ML[1]:g} mL near '
        "the block's centre, in view or not; the rest infinite tissue (as the force bench). "
        "Labels: the synthesizer's exact masks.",
        f"- Train: {info['train_frames']} frames ({tr}). Validation: {info['val_frames']} frames "
        'drawn like train with other seeds (model selection).',
        f"- Test (held out): {r['test_frames']} frames; every test scene draws at least one of "
        f'volume, depth and force from bands never seen in training ({te}); plus '
        f"{r['coupling']['no_contact_frames']} no-contact frames for the coupling gate.",
        '',
        '## Training',
        f"- torch, {info['epochs']} epochs, batch {info['batch']}, random {info['crop'][0]} x "
        f"{info['crop'][1]} crops, flips, gain/offset/gamma jitter, noise, blur; BCE + soft Dice; "
        f"AdamW, one-cycle lr {info['lr']:g}; seed {info['seed']}; best validation epoch "
        f"{info['best_epoch']} (val Dice {info['best_val_dice']:.3f}).",
        f"- Rendering {info['render_s']:.0f} s, training {info['train_s'] / 60:.1f} min on 2 CPU "
        'cores.',
        '',
        '## Held-out results (ONNX Runtime)', '', *_table(r), '',
        '## Regenerate', '',
        f"    {' '.join(['us_perception_train', *argv[1:]])}", '',
        'It renders the frames (cached under build/us_perception_data), trains, exports '
        '`unet_bladder.onnx` and `unet_bladder.pt`, evaluates and rewrites this card. '
        '`us_perception_eval` re-runs the evaluation alone. Training on CPU is not bit-exact '
        "across machines; the numbers above are this run's.", '',
        '## Limits',
        '- Trained on simulated frames only: a real probe needs fine-tuning on its own labelled '
        'frames (the paper fine-tunes a pelvic-floor model on demonstration and phantom data).',
        '- One anechoic lumen per frame; other anechoic structures (vessels, cysts, shadows) are '
        'not in the training data.', '']
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--backend', default='onnx', choices=['onnx', 'torch', 'classical'])
    ap.add_argument('--model', default='', help='model file (default: the committed one)')
    ap.add_argument('--test', type=int, default=800)
    ap.add_argument('--no-contact', type=int, default=300)
    ap.add_argument('--cache', default=str(REPO / 'build' / 'us_perception_data'))
    ap.add_argument('--out', default='', help='write a markdown report and a .json beside it')
    args = ap.parse_args(argv)
    model = Path(args.model) if args.model else default_model_path(args.backend)
    r = evaluate(model, backend=args.backend, count=args.test, no_contact=args.no_contact,
                 cache=Path(args.cache) if args.cache else None)
    print(summary(r))
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(report_markdown(r, sys.argv if argv is None else ['', *argv]))
        out.with_suffix('.json').write_text(json.dumps(r, indent=1) + '\n')


if __name__ == '__main__':
    main()
