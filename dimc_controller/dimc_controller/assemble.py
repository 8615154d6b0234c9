"""``dimc_assemble``: build ``config/dimc_controller.yaml`` from its three sources.

    dimc_assemble                         # the committed sources -> config/dimc_controller.yaml
    dimc_assemble --check                 # exit 1 if the committed file is not what they give

Sources (each recorded in the output with its sha256):

- demonstrations: ``rus_dataset analyze``'s ``dimc_demonstration.yaml`` (corrective axis, sign,
  dead band);
- self-probe: ``dimc_self_probe``'s ``self_probe.yaml`` (centring axis, dx gain, search axes);
- envelope: ``config/dimc_envelope.yaml`` (ranges, rates, caps, hysteresis).

The result is validated with the node's schema, so a sign or axis that disagrees between the
demonstrations and the self-probe fails here, naming the parameter, as it would at start-up.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import sys
from pathlib import Path

import yaml

from dimc_controller.params import DimcParams
from rus_common.schema import ConfigError, ParameterValueError

NODE = 'dimc_controller'
ROOT = Path(__file__).resolve().parents[2]
DEMONSTRATION_KEYS = ('corrective_axis', 'corrective_sign', 'dead_band')
SELF_PROBE_KEYS = ('centring_axis', 'dx_gain', 'search_axes')
SOURCE_KEYS = ('demonstration_source', 'self_probe_source', 'envelope_source')


def _read(path: Path) -> tuple[dict, str]:
    data = path.read_bytes()
    doc = yaml.safe_load(data) or {}
    try:
        rel = path.resolve().relative_to(ROOT)
    except ValueError:
        rel = path
    return doc, f'{rel} sha256:{hashlib.sha256(data).hexdigest()[:16]}'


def assemble(demonstration: Path, self_probe: Path, envelope: Path) -> dict:
    """The parameter values (flat, in schema order), validated."""
    demo_doc, demo_src = _read(demonstration)
    probe_doc, probe_src = _read(self_probe)
    env_doc, env_src = _read(envelope)
    demo = (demo_doc.get(NODE) or {}).get('ros__parameters') or {}
    probe = probe_doc.get('self_probe') or {}
    env = env_doc.get('dimc_envelope') or {}
    values: dict = {}
    for keys, src, name in ((DEMONSTRATION_KEYS, demo, demonstration),
                            (SELF_PROBE_KEYS, probe, self_probe)):
        missing = [k for k in keys if k not in src]
        if missing:
            raise ConfigError(f'{name}: missing {", ".join(missing)}')
        values.update({k: src[k] for k in keys})
    fields = {f.name: f for f in dataclasses.fields(DimcParams)}
    unknown = [k for k in env if k not in fields or k in DEMONSTRATION_KEYS + SELF_PROBE_KEYS
               + SOURCE_KEYS]
    if unknown:
        raise ConfigError(f'{envelope}: not envelope parameters: {", ".join(unknown)}')
    values.update(env)
    values.update(demonstration_source=demo_src, self_probe_source=probe_src,
                  envelope_source=env_src)
    for k, v in values.items():
        if isinstance(fields[k].default, float) and isinstance(v, int) \
                and not isinstance(v, bool):
            values[k] = float(v)
    try:
        DimcParams(**values)
    except ParameterValueError as exc:
        raise ConfigError(str(exc)) from exc
    return {k: values[k] for k in fields if k in values}


def render(values: dict) -> str:
    head = ('# DIMC parameters, assembled by dimc_assemble from three sources (do not edit:\n'
            '# edit a source and re-run it). Schema and hard limits: dimc_controller/params.py.\n')
    return head + yaml.safe_dump({NODE: {'ros__parameters': values}}, sort_keys=False,
                                 width=100)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--demonstration', type=Path,
                    default=ROOT / 'results' / 'demonstrations' / 'dimc_demonstration.yaml')
    ap.add_argument('--self-probe', type=Path, default=ROOT / 'config' / 'self_probe.yaml')
    ap.add_argument('--envelope', type=Path, default=ROOT / 'config' / 'dimc_envelope.yaml')
    ap.add_argument('--out', type=Path, default=ROOT / 'config' / 'dimc_controller.yaml')
    ap.add_argument('--check', action='store_true',
                    help='compare with --out instead of writing it')
    args = ap.parse_args(argv)
    try:
        text = render(assemble(args.demonstration, args.self_probe, args.envelope))
    except (ConfigError, OSError) as exc:
        print(f'dimc_assemble: {exc}', file=sys.stderr)
        return 2
    if args.check:
        same = args.out.is_file() and args.out.read_text(encoding='utf-8') == text
        print(f'{args.out}: {"up to date" if same else "differs from its sources"}')
        return 0 if same else 1
    args.out.write_text(text, encoding='utf-8')
    print(f'wrote {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
