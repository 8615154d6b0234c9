"""The blind pose-paired test, shortened, through the lockstep runner: two blind poses, DIMC and
static hold from each, on the local process pool. Each episode's bag is the live graph's topics
and types and is scored by dataset_tools.episode; DIMC finds and holds the task-relevant view
where the static hold never sees it; Table III's statistics and files come out. And: the same
seed gives a byte-identical bag, another seed does not."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments import blind_test as bt
from experiments.episode_bag import TOPICS
from rus_bag import BagReader
from sim_phantom import blind_poses as bp

# Two of seed 0's seven poses (results/blind_test/poses_seed0.yaml), drawn again here: in the
# full 120 s test DIMC found them at 15.4 and 16.0 s, well inside the shortened episode.
CI_SEED, CI_POSES = 0, ('s0p6', 's0p7')
CI_DURATION_S = 45.0


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)          # MuJoCo writes MUJOCO_LOG.TXT into the cwd on warnings


@pytest.mark.timeout(900)
def test_two_poses_both_conditions_dimc_finds_and_holds_static_does_not(tmp_path):
    poses = {p['name']: p for p in bt.draw_poses(CI_SEED, 7)}
    specs = [bt.EpisodeSpec(CI_SEED, poses[p], c, CI_DURATION_S,
                            str(tmp_path / 'bags' / f'{p}_{c}'))
             for p in CI_POSES for c in bt.CONDITIONS]
    results = bt.run_specs(specs, workers=2, cluster=None)
    by = {r.spec.name: r for r in results}
    for p in CI_POSES:
        dimc, static = by[f'{p}_dimc'].score, by[f'{p}_static'].score
        assert dimc['success'], dimc
        assert dimc['held_fraction_after_first_view'] >= 0.8, dimc
        assert dimc['start_from'] == 'metadata' and dimc['find_to_hold'] >= 1
        assert not static['success'] and static['held_s'] == 0.0, static
        assert static['dimc_mode_end'] is None            # nothing commanded the image axes
        for s in (dimc, static):
            assert s['duration_s'] == pytest.approx(CI_DURATION_S, abs=0.2)
            assert 2.0 < s['force_mean_n'] < 4.0 and s['force_peak_n'] < 5.5, s
            if s['force_peak_n'] >= 5.0:
                assert s['forced_retreats'] >= 1, s
        # The bag is the live graph's: its topics and types, readable by the scorer.
        with BagReader(by[f'{p}_dimc'].bag) as r:
            topics = {t.lstrip('/'): ty for t, ty in r.topics.items()}
            assert int(r.metadata['control_start_ns']) > 0 and not r.truncated
        assert topics == TOPICS
    table = bt.pair_table(results)
    assert table['conditions']['dimc']['successes'] == 2
    assert table['conditions']['static']['successes'] == 0
    assert table['mcnemar'] == {'dimc_only': 2, 'static_only': 0, 'p': pytest.approx(0.5)}
    md = bt.table_markdown(table, 'CI', 'pytest')
    assert '| dimc | 2/2 | 100.0 % [34.2-100.0]' in md
    out = tmp_path / 'fig.png'
    bt.episode_figure(by['s0p6_dimc'], out)
    assert out.stat().st_size > 10_000
    assert set(by['s0p6_dimc'].images) == {'start', 'first_view', 'end'}


@pytest.mark.timeout(300)
def test_the_same_seed_gives_a_byte_identical_bag(tmp_path):
    def bag(seed: int, where: str) -> bytes:
        spec = bt.EpisodeSpec(seed, bp.to_dict(bp.get('pose2')), 'dimc', 2.0,
                              str(tmp_path / where / 'episode'), frames=False)
        bt.run_episode(spec)
        return next((tmp_path / where / 'episode').glob('*.mcap')).read_bytes()
    a = bag(4, 'a')
    assert a == bag(4, 'b')
    assert a != bag(5, 'c')


def test_the_poses_file_is_written_before_the_runs(tmp_path):
    poses = bt.draw_poses(2, 3)
    bt.write_poses(tmp_path / 'poses.yaml', 2, poses)
    import yaml
    doc = yaml.safe_load((tmp_path / 'poses.yaml').read_text())
    assert doc['seed'] == 2 and [bp.from_dict(p) for p in doc['poses']] == \
        [bp.from_dict(p) for p in poses]
    assert json.dumps(poses) == json.dumps(bt.draw_poses(2, 3))
    assert bt._seeds('0-2,5') == [0, 1, 2, 5]


def test_blind_stats_match_the_papers_numbers():
    from experiments.blind_stats import mcnemar_exact, spread, wilson
    lo, hi = wilson(7, 7)
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (64.6, 100.0)
    lo, hi = wilson(1, 7)
    assert (round(100 * lo, 1), round(100 * hi, 1)) == (2.6, 51.3)
    b, c, p = mcnemar_exact([True] * 7, [True] + [False] * 6)
    assert (b, c, round(p, 3)) == (6, 0, 0.031)
    s = spread([13.0, 7.8, 50.7, None])
    assert (s.n, s.median, s.low, s.high) == (3, 13.0, 7.8, 50.7)
    with pytest.raises(ValueError):
        wilson(3, 2)
    with pytest.raises(ValueError):
        mcnemar_exact([True], [True, False])


def test_bad_arguments_stop_with_a_clear_message(tmp_path, capsys):
    with pytest.raises(SystemExit):
        bt.main(['table3', '--duration-s', '0'])
    assert '--duration-s' in capsys.readouterr().err
    with pytest.raises(ValueError, match='condition'):
        bt.run_episode(bt.EpisodeSpec(0, bp.to_dict(bp.get('pose2')), 'hover', 1.0))
    (tmp_path / 'bags' / 'seed0').mkdir(parents=True)
    (tmp_path / 'bags' / 'seed0' / 'x').write_text('')
    assert bt.main(['table3', '--bags', str(tmp_path / 'bags'), '--out',
                    str(tmp_path / 'out')]) == 2
    assert Path(tmp_path / 'out').exists() is False


@pytest.mark.timeout(300)
def test_episodes_on_a_dask_cluster_score_as_on_the_local_pool(tmp_path):
    import distributed
    specs = [bt.EpisodeSpec(s, bp.to_dict(bp.get('pose2')), c, 2.0, None, frames=False)
             for s in (1, 2) for c in bt.CONDITIONS]
    local = [r.score for r in bt.run_specs(specs, workers=2, cluster=None)]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host='127.0.0.1', dashboard_address=None) as cluster:
        remote = [r.score for r in bt.run_specs(specs, workers=2,
                                                cluster=cluster.scheduler_address)]
    assert remote == local
    assert local[0] != local[2]          # another seed, another episode
