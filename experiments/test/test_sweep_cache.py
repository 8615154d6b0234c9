"""A seed sweep that stops goes on where it stopped: finished episodes are kept, under the
fingerprint of what decides their outcome, and a later call runs only the missing ones."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments import blind_test as bt
from experiments.sweep_cache import SweepCache, episode_key, fingerprint


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)          # MuJoCo writes MUJOCO_LOG.TXT into the cwd on warnings


def test_records_round_trip_and_another_fingerprint_or_a_torn_line_is_not_used(tmp_path):
    path = tmp_path / 'c.jsonl'
    SweepCache(path, 'aaaa').add('0/s0p1/dimc/120', {'score': {'success': True}})
    SweepCache(path, 'bbbb').add('0/s0p1/dimc/120', {'score': {'success': False}})
    with open(path, 'a', encoding='utf-8') as f:
        f.write('{"key": "0/s0p2/dimc/120", "fingerp')          # killed mid-write
    SweepCache(path, 'aaaa').add('0/s0p3/static/120', {'score': {'success': False}})
    loaded = SweepCache(path, 'aaaa').load()
    assert sorted(loaded.records) == ['0/s0p1/dimc/120', '0/s0p3/static/120']
    assert loaded.records['0/s0p1/dimc/120']['score'] == {'success': True}
    assert (loaded.other_fingerprint, loaded.torn) == (1, 1)
    assert SweepCache(tmp_path / 'none.jsonl', 'aaaa').load().records == {}


def test_the_fingerprint_follows_every_file_but_tests_and_prose(tmp_path):
    pkg = tmp_path / 'pkg'
    (pkg / 'test').mkdir(parents=True)
    (pkg / 'a.py').write_text('x = 1\n')
    (pkg / 'm.yaml').write_text('k: 1\n')
    fp = fingerprint(tmp_path, ['pkg'])
    (pkg / 'README.md').write_text('prose')
    (pkg / 'test' / 'test_a.py').write_text('def test(): pass\n')
    assert fingerprint(tmp_path, ['pkg']) == fp
    (pkg / 'a.py').write_text('"""What a does."""\n\nx = 1   # one\n')
    assert fingerprint(tmp_path, ['pkg']) == fp            # a docstring, a comment
    (pkg / 'a.py').write_text('x = 2\n')
    assert fingerprint(tmp_path, ['pkg']) != fp
    (pkg / 'a.py').write_text('x = 1\n')
    (pkg / 'm.yaml').write_text('k: 2\n')
    assert fingerprint(tmp_path, ['pkg']) != fp
    with pytest.raises(FileNotFoundError, match='missing'):
        fingerprint(tmp_path, ['missing'])


def test_the_shipped_fingerprint_covers_the_config_and_the_model():
    # Every listed folder exists (a renamed package would fail here, not silently drop out).
    assert len(fingerprint()) == 16


def _sweep(tmp_path: Path, *extra: str) -> dict:
    code = bt.main(['sweep', '--seeds', '0', '--poses', '1', '--duration-s', '2',
                    '--workers', '1', '--no-figures', '--out', str(tmp_path / 'out'), *extra])
    assert code == 0
    return json.loads((tmp_path / 'out' / 'sweep.json').read_text())


@pytest.mark.timeout(600)
def test_a_stopped_sweep_runs_only_the_missing_episodes(tmp_path, monkeypatch):
    real = bt.run_episode
    ran: list[str] = []
    made: dict[str, bt.EpisodeResult] = {}

    def stops_after_one(spec):
        if len(ran) == 1:
            raise RuntimeError('stopped')
        ran.append(spec.name)
        made[spec.name] = real(spec)
        return made[spec.name]

    monkeypatch.setattr(bt, 'run_episode', stops_after_one)
    with pytest.raises(Exception, match='stopped'):
        _sweep(tmp_path)
    assert ran == ['s0p1_dimc']
    lines = (tmp_path / 'out' / 'sweep_episodes.jsonl').read_text().splitlines()   # the default
    assert [json.loads(x)['key'] for x in lines] == [episode_key(0, 's0p1', 'dimc', 2.0)]

    def goes_on(spec):
        ran.append(spec.name)
        made[spec.name] = real(spec)
        return made[spec.name]

    monkeypatch.setattr(bt, 'run_episode', goes_on)
    first = _sweep(tmp_path)
    assert ran[1:] == ['s0p1_static']
    assert first['from_cache'] == 1
    assert sum(first['per_seed']['0'][c][1] for c in ('dimc', 'static')) == 2

    def must_not_run(spec):
        raise AssertionError(f'{spec.name} ran again')

    monkeypatch.setattr(bt, 'run_episode', must_not_run)
    again = _sweep(tmp_path)
    assert again['from_cache'] == 2
    for k in ('pooled', 'first_view_s', 'per_seed', 'episode_wall_s'):
        assert again[k] == first[k], k
    assert (tmp_path / 'out' / 'sweep.csv').read_text().count('\n') == 3

    # --fresh runs them all again; another fingerprint does not use the old records (the
    # episodes made above stand in for running them again).
    def runs_again(spec):
        ran.append(spec.name)
        return made[spec.name]

    monkeypatch.setattr(bt, 'run_episode', runs_again)
    assert _sweep(tmp_path, '--fresh')['from_cache'] == 0
    monkeypatch.setattr('experiments.sweep_cache.fingerprint', lambda: 'another')
    assert _sweep(tmp_path)['from_cache'] == 0
    assert len(ran) == 1 + 1 + 2 + 2
