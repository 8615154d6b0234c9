"""Train the lumen U-Net on simulator frames and export it (ONNX for the node, a torch checkpoint
for the torch backend), then evaluate it on the held-out split and write the model card.

    us_perception_train                      # the committed model (about 10 min on 2 cores)
    us_perception_train --train 400 --epochs 1 --out /tmp/m    # a smoke run

Recipe: random 96 x 128 crops of the 192 x 256 sector images (the network is fully convolutional;
crops quarter the cost per sample, and 70 % of them are centred near the lumen so that both classes
are well represented), horizontal flips, gain/offset/gamma jitter, additive noise and blur; loss
BCE + soft Dice; AdamW with a cosine schedule; the epoch with the best validation Dice is kept.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from sim_datasets.perception import data
from us_perception.geometry import ScanConverter, SectorGeometry
from us_perception.metrics import dice
from us_perception.segmenters import MODEL_DIR, MODEL_STEM

CROP = (96, 128)
REPO = Path(__file__).resolve().parents[3]


def _augment(rng: np.random.Generator, img: np.ndarray, msk: np.ndarray,
             crop: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    H, W = img.shape
    ch, cw = crop
    ys, xs = np.nonzero(msk)
    if len(ys) and rng.random() < 0.7:
        k = rng.integers(len(ys))
        y0 = int(np.clip(ys[k] - ch // 2 + rng.integers(-ch // 3, ch // 3 + 1), 0, H - ch))
        x0 = int(np.clip(xs[k] - cw // 2 + rng.integers(-cw // 3, cw // 3 + 1), 0, W - cw))
    else:
        y0, x0 = int(rng.integers(0, H - ch + 1)), int(rng.integers(0, W - cw + 1))
    x = img[y0:y0 + ch, x0:x0 + cw].astype(np.float32)
    m = msk[y0:y0 + ch, x0:x0 + cw].astype(np.float32)
    if rng.random() < 0.5:
        x, m = x[:, ::-1], m[:, ::-1]
    inside = x > 0
    gamma = math.exp(rng.uniform(-0.25, 0.25))
    x = 255.0 * (x / 255.0) ** gamma
    x = x * rng.uniform(0.75, 1.25) + rng.uniform(-20.0, 20.0)
    if rng.random() < 0.5:
        x = x + rng.normal(0.0, rng.uniform(1.0, 10.0), x.shape)
    if rng.random() < 0.3:
        import cv2
        x = cv2.GaussianBlur(x, (0, 0), rng.uniform(0.5, 1.2))
    x = np.clip(x, 0.0, 255.0) * inside
    return (np.ascontiguousarray(x / 255.0, dtype=np.float32),
            np.ascontiguousarray(m, dtype=np.float32))


def train(args: argparse.Namespace) -> dict:
    import torch

    from us_perception.unet import DEFAULT_CHANNELS, DEFAULT_DOWNSAMPLE, UNet
    torch.manual_seed(args.seed)
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(args.seed)
    conv = ScanConverter(SectorGeometry())
    cache = Path(args.cache) if args.cache else None
    t0 = time.monotonic()
    tr = data.build('train', 0, args.train, conv, cache, progress=True)
    va = data.build('val', 0, args.val, conv, cache, progress=True)
    render_s = time.monotonic() - t0
    net = UNet(DEFAULT_CHANNELS, DEFAULT_DOWNSAMPLE)
    opt = torch.optim.AdamW(net.parameters(), lr=args.lr, weight_decay=1e-4)
    steps_per_epoch = math.ceil(args.train / args.batch)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=args.lr, total_steps=args.epochs
                                                * steps_per_epoch, pct_start=0.15)
    bce = torch.nn.BCEWithLogitsLoss()
    val_idx = [i for i in range(args.val) if va.coupled[i] and va.masks[i].any()]
    best = (-1.0, None, -1)
    history = []
    t1 = time.monotonic()
    for epoch in range(args.epochs):
        net.train()
        order = rng.permutation(args.train)
        losses = []
        for s in range(steps_per_epoch):
            idx = order[s * args.batch:(s + 1) * args.batch]
            xs, ms = zip(*(_augment(rng, tr.images[i], tr.masks[i], CROP) for i in idx),
                         strict=True)
            x = torch.from_numpy(np.stack(xs)[:, None])
            m = torch.from_numpy(np.stack(ms)[:, None])
            logits = net(x)
            p = torch.sigmoid(logits)
            inter = (p * m).sum(dim=(1, 2, 3))
            soft_dice = 1.0 - (2.0 * inter + 1.0) / (p.sum(dim=(1, 2, 3)) + m.sum(dim=(1, 2, 3))
                                                     + 1.0)
            loss = bce(logits, m) + soft_dice.mean()
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            losses.append(loss.item())
        net.eval()
        with torch.inference_mode():
            d = []
            for i in val_idx:
                x = torch.from_numpy(va.images[i].astype(np.float32) / 255.0)[None, None]
                pred = (net(x)[0, 0].numpy() > 0.0) & conv.sector
                d.append(dice(pred, va.masks[i].astype(bool)))
        vd = float(np.mean(d)) if d else float('nan')
        history.append({'epoch': epoch, 'loss': float(np.mean(losses)), 'val_dice': vd})
        print(f'epoch {epoch + 1}/{args.epochs}: loss {np.mean(losses):.4f}, val Dice {vd:.4f}, '
              f'{time.monotonic() - t1:.0f} s', flush=True)
        if vd > best[0]:
            best = (vd, {k: v.clone() for k, v in net.state_dict().items()}, epoch)
    net.load_state_dict(best[1])
    net.eval()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    shape = conv.sector_shape
    pt = out / f'{MODEL_STEM}.pt'
    torch.save({'channels': list(DEFAULT_CHANNELS), 'downsample': DEFAULT_DOWNSAMPLE,
                'state_dict': net.state_dict(),
                'shape': list(shape)}, pt)
    onnx_path = out / f'{MODEL_STEM}.onnx'
    torch.onnx.export(net, torch.zeros(1, 1, *shape), str(onnx_path), input_names=['image'],
                      output_names=['logits'], opset_version=17, dynamo=False)
    _stamp_onnx(onnx_path, shape)
    return {'train_frames': args.train, 'val_frames': args.val, 'epochs': args.epochs,
            'best_epoch': best[2] + 1, 'best_val_dice': best[0], 'history': history,
            'render_s': render_s, 'train_s': time.monotonic() - t1, 'seed': args.seed,
            'batch': args.batch, 'lr': args.lr, 'crop': list(CROP),
            'parameters': sum(p.numel() for p in net.parameters()),
            'downsample': DEFAULT_DOWNSAMPLE}


def _stamp_onnx(path: Path, shape: tuple[int, int]) -> None:
    """Record the input convention in the model's metadata (read by humans and Netron)."""
    import onnx
    model = onnx.load(str(path))
    for k, v in {'input': f'gray / 255, float32 (1, 1, {shape[0]}, {shape[1]}) sector image',
                 'output': 'lumen logit per pixel; mask = logit > 0',
                 'trained_on': 'sim_phantom synthesizer frames (sim_datasets/perception)'}.items():
        entry = model.metadata_props.add()
        entry.key, entry.value = k, v
    onnx.checker.check_model(model)
    onnx.save(model, str(path))


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--train', type=int, default=4000, help='training frames')
    ap.add_argument('--val', type=int, default=300, help='validation frames')
    ap.add_argument('--test', type=int, default=800, help='held-out test frames')
    ap.add_argument('--epochs', type=int, default=10)
    ap.add_argument('--batch', type=int, default=16)
    ap.add_argument('--lr', type=float, default=3e-3)
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--threads', type=int, default=2)
    ap.add_argument('--out', default=str(MODEL_DIR), help='model directory')
    ap.add_argument('--cache', default=str(REPO / 'build' / 'us_perception_data'),
                    help="rendered-frame cache ('' = none)")
    args = ap.parse_args(argv)
    info = train(args)
    from sim_datasets.perception import evaluate
    out = Path(args.out)
    report = evaluate.evaluate(out / f'{MODEL_STEM}.onnx', count=args.test,
                               cache=Path(args.cache) if args.cache else None)
    files = {p.name: {'sha256': sha256(p), 'bytes': p.stat().st_size}
             for p in (out / f'{MODEL_STEM}.onnx', out / f'{MODEL_STEM}.pt')}
    (out / 'training.json').write_text(json.dumps({'training': info, 'test': report,
                                                   'files': files}, indent=1) + '\n')
    (out / 'MODEL_CARD.md').write_text(evaluate.model_card(info, report, files, sys.argv))
    print(evaluate.summary(report))


if __name__ == '__main__':
    main()
