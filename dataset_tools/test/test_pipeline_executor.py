"""The pipeline through rus_common.executor: the same small synthetic corpus analysed in this
process, on the local pool of two workers and on a Dask cluster of two worker processes
(``--cluster dask-local:2``) writes byte-identical outputs; a bad cluster address is a usage
error naming it."""

from __future__ import annotations

from pathlib import Path

import pytest

from dataset_tools.cli import main
from dataset_tools.pipeline import AnalysisConfig, analyze
from dataset_tools.synthetic import SynthParams, write_corpus

SMALL = SynthParams(latency_s=0.20, axis=1, sign=-1, dead_band=0.03, p_correct=0.92,
                    session_s=12.0, still_s=(0.6, 1.2), move_s=(0.5, 3.0), seed=11)


@pytest.fixture(scope='module')
def corpus(tmp_path_factory) -> Path:
    return write_corpus(tmp_path_factory.mktemp('small') / 'corpus', SMALL, sessions=4)


def outputs(out: Path) -> dict[str, bytes]:
    return {f.name: f.read_bytes() for f in sorted(out.iterdir())}


@pytest.mark.timeout(120)
def test_inline_pool_and_dask_write_the_same_outputs(corpus: Path, tmp_path: Path) -> None:
    analyze(corpus, tmp_path / 'inline',
            AnalysisConfig(backend='classical', workers=1, progress=False))
    common = [str(corpus), '--backend', 'classical', '--no-progress', '--workers', '2']
    assert main(['analyze', *common, '--out', str(tmp_path / 'pool')]) == 0
    work = tmp_path / 'work'
    work.mkdir()
    assert main(['analyze', *common, '--out', str(tmp_path / 'dask'),
                 '--cluster', 'dask-local:2', '--work-dir', str(work)]) == 0
    assert not any(work.iterdir())                 # the run's work directory is gone
    inline = outputs(tmp_path / 'inline')
    assert {'chunks.csv', 'sessions.csv', 'latency.csv', 'stats.json'} <= set(inline)
    assert outputs(tmp_path / 'pool') == inline
    assert outputs(tmp_path / 'dask') == inline


def test_a_bad_cluster_address_is_a_usage_error(corpus: Path, capsys) -> None:
    assert main(['latency', str(corpus), '--no-progress', '--cluster', 'nonsense']) == 2
    assert "'nonsense'" in capsys.readouterr().err
