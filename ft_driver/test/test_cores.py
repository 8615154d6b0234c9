"""The small pure cores: receive stamps, the tare sequence, the parameter schema and the shipped
configuration files."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ft_driver.clock import ReceiveStamper
from ft_driver.params import FtDriverParams
from ft_driver.tare import COLLECT, IDLE, WAIT_ACK, Tare
from rus_common.schema import ConfigError, ParameterValueError, from_params_file

CONFIG = Path(__file__).resolve().parents[2] / 'config'
MS = 1_000_000


def test_a_batch_is_spread_back_at_the_period() -> None:
    s = ReceiveStamper(1000.0)
    assert s.stamps(3, 10 * MS) == [8 * MS, 9 * MS, 10 * MS]
    assert s.stamps(1, 11 * MS) == [11 * MS]
    assert s.stamps(0, 12 * MS) == []


@settings(deadline=None)
@given(st.lists(st.tuples(st.integers(0, 20), st.integers(0, 5 * MS)), max_size=50))
def test_stamps_strictly_increase_and_are_never_after_their_receive_time(batches) -> None:
    s = ReceiveStamper(1000.0)
    t, out = 0, []
    for n, dt in batches:
        t += dt
        got = s.stamps(n, t)
        assert len(got) == n
        out += got
        if got:
            # later than the receive time only by the nanoseconds that keep the order
            assert got[-1] <= t + len(out)
    assert all(b > a for a, b in zip(out, out[1:], strict=False))


def test_tare_with_ack_averages_the_next_samples() -> None:
    tare = Tare(samples=4, ack_timeout_s=0.1, timeout_s=1.0)
    tare.request(0)
    assert tare.state == WAIT_ACK and tare.running
    assert tare.on_sample((9.0,) * 6, 1 * MS) is None        # before the ACK: not used
    tare.on_ack(2 * MS)
    assert tare.state == COLLECT
    for k in range(3):
        assert tare.on_sample((1.0, 2.0, 3.0 + k, 0.0, 0.0, 0.1), (3 + k) * MS) is None
    result = tare.on_sample((1.0, 2.0, 6.0, 0.0, 0.0, 0.1), 6 * MS)
    assert result.startswith('tared (sensor acked') and tare.valid and tare.state == IDLE
    assert tare.offset == pytest.approx((1.0, 2.0, 4.5, 0.0, 0.0, 0.1))
    assert tare.apply((1.0, 2.0, 10.0, 0.0, 0.0, 0.1)) == pytest.approx((0, 0, 5.5, 0, 0, 0))


def test_tare_without_ack_zeroes_in_the_host_alone() -> None:
    tare = Tare(samples=2, ack_timeout_s=0.01, timeout_s=1.0)
    tare.request(0)
    assert tare.on_sample((5.0,) * 6, 5 * MS) is None and tare.state == WAIT_ACK
    assert tare.on_sample((1.0,) * 6, 20 * MS) is None and tare.state == COLLECT
    assert tare.on_sample((3.0,) * 6, 21 * MS).startswith('tared (no sensor ack')
    assert tare.offset == pytest.approx((2.0,) * 6)


def test_tare_fails_on_timeout_and_when_the_sensor_goes() -> None:
    tare = Tare(samples=10, ack_timeout_s=0.01, timeout_s=0.05)
    tare.request(0)
    assert tare.poll(60 * MS).startswith('tare failed') and not tare.valid
    assert tare.failed == 1 and not tare.running
    tare.request(100 * MS)
    tare.on_ack(101 * MS)
    tare.invalidate()
    assert tare.failed == 2 and not tare.running and not tare.valid


def test_the_shipped_config_files_load() -> None:
    p = from_params_file(FtDriverParams, CONFIG / 'ft_driver.yaml', 'ft_driver')
    assert (p.transport, p.baudrate, p.rate_hz, p.frame_id) == ('serial', 921600, 1000.0,
                                                                  'probe')
    e = from_params_file(FtDriverParams, CONFIG / 'ft_driver_emulated.yaml', 'ft_driver')
    assert e.transport == 'pty_emulator'
    with pytest.raises(ConfigError, match='axez'):
        from_params_file(FtDriverParams, CONFIG / 'ft_driver.yaml', 'ft_driver',
                         {'axez': 'x,y,z'})


@pytest.mark.parametrize(('name', 'value'), [
    ('transport', 'usb'), ('axes', 'x,y,-z'), ('axes', 'x,y'), ('emulator_mount', 'q,y,z'),
    ('baudrate', 115200), ('rate_hz', 0.0), ('data_timeout_s', 0.001), ('frame_id', ''),
    ('reconnect_max_s', 0.05), ('tare_samples', 0), ('tare_ack_timeout_s', 2.0),
    ('tare_timeout_s', 0.15)])
def test_bad_values_name_the_parameter(name: str, value) -> None:
    with pytest.raises(ParameterValueError, match=f"'{name}'"):
        FtDriverParams(**{name: value})
