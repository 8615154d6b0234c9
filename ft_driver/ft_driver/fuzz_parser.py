"""Fuzz run of :class:`ft_driver.protocol.FrameParser`: random streams, checked invariants,
cases per second. Pure; not a test (``ft_driver/test/test_protocol.py`` runs 300 cases of it).

    .venv/bin/python -m ft_driver.fuzz_parser [--cases 100000] [--seed 0]

Each case is a stream of intact DATA and ACK frames, garbage bursts (without 0xAA, so the exact
drop is known), and frames with one byte XORed (CRC-8 catches every one), cut into random chunks.
Checked per case: exactly the intact frames come out, in order, with their values; the dropped
bytes are exactly the garbage and the damaged frames; ``frame_bytes + discarded + pending ==
bytes_in``. Every fourth case is arbitrary bytes instead (nothing raises; every byte is
accounted for; no non-finite wrench comes out). Prints the cases, the violations (0 expected)
and cases/s; exits 1 on a violation.
"""

from __future__ import annotations

import argparse
import math
import random
import struct
import sys
import time

from ft_driver.protocol import CMD_DATA, CMD_START, CMD_TARE, FrameParser, encode_ack, encode_wrench


def _case(rng: random.Random) -> tuple[bytes, list[bytes], int]:
    """(stream, intact payload frames in order, bytes that must be dropped)."""
    stream, intact, dropped = bytearray(), [], 0
    for _ in range(rng.randint(0, 12)):
        r = rng.random()
        if r < 0.15:
            g = rng.randbytes(rng.randint(1, 40)).replace(b'\xaa', b'\x00')
            stream += g
            dropped += len(g)
            continue
        if r < 0.25:
            frame = encode_ack(rng.choice((CMD_START, CMD_TARE)))
        else:
            frame = encode_wrench(struct.unpack('<6f', struct.pack(
                '<6f', *(rng.uniform(-500.0, 500.0) for _ in range(6)))))
        if rng.random() < 0.2:
            bad = bytearray(frame)
            bad[rng.randrange(len(bad))] ^= rng.randint(1, 255)
            stream += bad
            dropped += len(bad)
        else:
            stream += frame
            intact.append(frame)
    return bytes(stream), intact, dropped


def _feed(p: FrameParser, stream: bytes, rng: random.Random) -> list:
    out, i = [], 0
    while i < len(stream):
        n = rng.randint(1, 64)
        out += p.feed(stream[i:i + n])
        i += n
    return out


def fuzz(cases: int = 100_000, seed: int = 0) -> dict:
    """Run ``cases`` cases; the counts and the rate."""
    rng = random.Random(seed)
    violations = intact_n = recovered = 0
    t0 = time.perf_counter()
    for k in range(cases):
        p = FrameParser()
        if k % 4 == 3:
            data = rng.randbytes(rng.randint(0, 300))
            out = _feed(p, data, rng)
            ok = all(math.isfinite(v) for f in out if f.command == CMD_DATA for v in f.wrench)
        else:
            data, intact, dropped = _case(rng)
            out = _feed(p, data, rng)
            intact_n += len(intact)
            recovered += len(out)
            want = [(f[3], f[5:-1]) for f in intact]
            ok = ([(f.command, f.payload) for f in out] == want
                  and p.stats.discarded_bytes + p.pending_bytes == dropped)
        s = p.stats
        ok = ok and s.frame_bytes + s.discarded_bytes + p.pending_bytes == s.bytes_in == len(data)
        violations += not ok
    dt = time.perf_counter() - t0
    return {'cases': cases, 'violations': violations, 'intact': intact_n,
            'recovered': recovered, 'seconds': dt, 'cases_per_s': cases / dt if dt else 0.0}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description='Fuzz the PX6D frame parser.')
    ap.add_argument('--cases', type=int, default=100_000)
    ap.add_argument('--seed', type=int, default=0)
    a = ap.parse_args(argv)
    r = fuzz(a.cases, a.seed)
    print(f"{r['cases']} cases in {r['seconds']:.1f} s: {r['cases_per_s']:.0f} cases/s; "
          f"{r['recovered']} of {r['intact']} intact frames recovered; "
          f"{r['violations']} violations")
    return 1 if r['violations'] else 0


if __name__ == '__main__':
    sys.exit(main())
