"""rus_dataset on bad input, as a hostile user gives it: one line naming the argument or path and
exit 2, no traceback, nothing overwritten; a run that produced no result (no latency estimate,
no IMU to segment) exits 1 with a one-line reason instead of 0."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from dataset_tools.cli import main
from dataset_tools.errors import OutputError, TableError
from dataset_tools.pipeline import AnalysisConfig, analyze
from dataset_tools.stats import load_chunk_table
from dataset_tools.synthetic import SynthParams, write_corpus
from rus_bag.reader import McapScan

FAST = ['--workers', '1', '--no-progress', '--backend', 'classical']


@pytest.fixture(scope='module')
def corpus(tmp_path_factory) -> Path:
    return write_corpus(tmp_path_factory.mktemp('cli') / 'corpus', SynthParams(seed=3,
                                                                               session_s=8.0),
                        sessions=1)


def _damage_every_chunk(bag: Path) -> None:
    mcap = next(bag.glob('*.mcap'))
    data = bytearray(mcap.read_bytes())
    for g in McapScan(mcap).groups:
        data[g.offset + g.size // 2] ^= 0x10
    mcap.write_bytes(bytes(data))


@pytest.fixture(scope='module')
def damaged(corpus, tmp_path_factory) -> Path:
    """The corpus with every chunk of its one session failing its CRC."""
    out = tmp_path_factory.mktemp('damaged') / 'corpus'
    shutil.copytree(corpus, out)
    _damage_every_chunk(out / 'sessions' / 's000')
    return out


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    got = capsys.readouterr()
    return code, got.out, got.err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert 'Traceback' not in err
    return lines[0]


# --- a run with no result exits 1 -------------------------------------------------------------

def test_latency_without_an_estimate_exits_1(damaged, capsys) -> None:
    code, out, err = run(capsys, 'latency', damaged, *FAST)
    assert code == 1, (out, err)                              # was 0 ('pooled latency nan ms')
    line = one_line(err)
    assert line.startswith('rus_dataset latency: no latency estimate') and '1 session' in line
    assert 's000: skipped (unreadable: no valid message' in out   # was '(no_frames)'
    assert 'damaged chunk' in out


def test_latency_of_a_corpus_without_sessions_exits_1(corpus, tmp_path, capsys) -> None:
    empty = tmp_path / 'empty'
    (empty / 'sessions').mkdir(parents=True)
    shutil.copy(corpus / 'mount.yaml', empty)
    code, _, err = run(capsys, 'latency', empty, *FAST)
    assert code == 1 and 'no latency estimate' in one_line(err)


def test_latency_of_a_good_corpus_exits_0(corpus, capsys) -> None:
    code, out, _ = run(capsys, 'latency', corpus, *FAST)
    assert code == 0 and 'pooled latency' in out and 'over 1 sessions' in out


def test_segment_with_no_readable_imu_exits_1(damaged, capsys) -> None:
    code, out, err = run(capsys, 'segment', damaged / 'sessions' / 's000', '--mount',
                         damaged / 'mount.yaml')
    assert code == 1, (out, err)                               # was 0 ('0 stills, 0 moves')
    line = one_line(err)
    assert 'no IMU samples' in line and 's000' in line and 'damaged chunk' in line
    assert out == ''


# --- stats ------------------------------------------------------------------------------------

HEADER = 'session,split,move,chunk,theta_x,theta_y,theta_z,dx,valid\n'


@pytest.mark.parametrize(('name', 'content', 'expect'), [
    ('missing.csv', None, 'cannot read'),
    ('a_dir', 'DIR', 'cannot read'),
    ('binary.csv', b'\xff\xfe\x00\x81garbage\n', 'not a readable CSV'),
    ('empty.csv', '', "missing column 'theta_x'"),
    ('other.csv', 'a,b\n1,2\n', "missing column 'theta_x'"),
    ('word.csv', HEADER + 's,train,0,0,abc,1,2,0.1,1\n', "row 1, column 'theta_x'"),
    ('inf.csv', HEADER + 's,train,0,0,1,2,3,0.1,1\ns,train,1,0,1,2,3,inf,1\n',
     "row 2, column 'dx'"),
    ('short.csv', HEADER + 's,train,0,0,1,2\n', 'row 1, column'),
])
def test_stats_bad_table_exits_2_naming_it(tmp_path, capsys, name, content, expect) -> None:
    path = tmp_path / name
    if content == 'DIR':
        path.mkdir()
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    code, out, err = run(capsys, 'stats', path)               # was a traceback
    assert code == 2
    line = one_line(err)
    assert line.startswith('rus_dataset stats: ') and str(path) in line and expect in line, line
    with pytest.raises(TableError, match=expect):
        load_chunk_table(path)


def test_stats_with_too_few_chunks_exits_1(tmp_path, capsys) -> None:
    path = tmp_path / 'few.csv'
    path.write_text(HEADER + 's,train,0,0,1,2,3,0.1,1\ns,train,1,0,1,2,3,nan,1\n')
    theta, dx = load_chunk_table(path)
    assert theta.shape == (1, 3) and dx.tolist() == [0.1]
    code, _, err = run(capsys, 'stats', path)
    assert code == 1 and 'too few target-present chunks' in one_line(err)


# --- segment ----------------------------------------------------------------------------------

def test_segment_bad_paths_exit_2_naming_them(corpus, tmp_path, capsys) -> None:
    mount = corpus / 'mount.yaml'
    bag = corpus / 'sessions' / 's000'
    text = tmp_path / 'notes.txt'
    text.write_text('not a bag\n')
    cases = [((tmp_path / 'nowhere', '--mount', mount), 'nowhere'),      # was a traceback
             ((text, '--mount', mount), 'not an MCAP file'),             # was a traceback
             ((corpus, '--mount', mount), 'no .mcap file'),              # was a traceback
             ((bag, '--mount', tmp_path / 'nomount'), 'nomount')]
    for args, expect in cases:
        code, out, err = run(capsys, 'segment', *args)
        assert code == 2, (args, out, err)
        line = one_line(err)
        assert line.startswith('rus_dataset segment: ') and expect in line, line


# --- analyze: outputs checked before any work -------------------------------------------------

def test_analyze_out_an_existing_file_exits_2_and_keeps_it(corpus, tmp_path, capsys) -> None:
    precious = tmp_path / 'results'
    precious.write_text('my notes\n')
    code, out, err = run(capsys, 'analyze', corpus, '--out', precious, *FAST)
    assert code == 2, (out, err)                               # was FileExistsError
    line = one_line(err)
    assert str(precious) in line and 'not a directory' in line
    assert precious.read_text() == 'my notes\n' and out == ''


def test_analyze_unusable_output_paths_exit_2_before_any_work(corpus, tmp_path,
                                                               capsys) -> None:
    a_file = tmp_path / 'a_file'
    a_file.write_text('x\n')
    a_dir = tmp_path / 'a_dir'
    a_dir.mkdir()
    out = tmp_path / 'new_results'
    taken = tmp_path / 'taken'
    (taken / 'chunks.csv').mkdir(parents=True)
    cases = [(['--out', a_file / 'sub'], str(a_file)),                   # NotADirectoryError
             (['--out', out, '--dimc', a_dir], str(a_dir)),              # after the whole run
             (['--out', out, '--work-dir', tmp_path / 'no_such_dir'], 'no_such_dir'),
             (['--out', out, '--work-dir', a_file], str(a_file)),
             (['--out', taken], str(taken / 'chunks.csv')),
             (['--out', out, '--latency-ms', 'nan'], 'latency_ms')]      # was 0 ms, silently
    for args, expect in cases:
        code, stdout, err = run(capsys, 'analyze', corpus, *args, *FAST)
        assert code == 2, (args, stdout, err)
        line = one_line(err)
        assert line.startswith('rus_dataset analyze: ') and expect in line, (args, line)
        assert not out.exists(), args                          # nothing written
    assert a_file.read_text() == 'x\n' and list(a_dir.iterdir()) == []


def test_latency_unusable_work_dir_exits_2(corpus, tmp_path, capsys) -> None:
    code, _, err = run(capsys, 'latency', corpus, '--work-dir', tmp_path / 'gone', *FAST)
    assert code == 2 and 'gone' in one_line(err)


def test_the_library_raises_the_typed_error(corpus, tmp_path) -> None:
    a_file = tmp_path / 'f'
    a_file.write_text('keep\n')
    with pytest.raises(OutputError, match='not a directory'):
        analyze(corpus, a_file, AnalysisConfig(backend='classical', workers=1, progress=False))
    assert a_file.read_text() == 'keep\n'
    with pytest.raises(ValueError, match='latency_ms'):
        AnalysisConfig(latency_ms=float('inf'))


def test_score_of_a_damaged_bag_says_it_is_damaged(damaged, capsys) -> None:
    code, _, err = run(capsys, 'score', damaged / 'sessions' / 's000')
    line = one_line(err)
    assert code == 2 and 'no us/features' in line
    assert 'damaged or cut: 0 messages readable' in line, line    # was only 'no us/features'
