"""The direct CDR decoders against rclpy's serializer."""

import numpy as np
import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image, Imu

from dataset_tools.decode import DecodeError, decode_image, decode_imu, encode_image, encode_imu


@pytest.mark.parametrize('frame_id', ['', 'a', 'imu_link', 'x' * 13])
def test_imu_matches_rclpy(frame_id):
    m = Imu()
    m.header.stamp.sec, m.header.stamp.nanosec = 1_700_000_123, 456_789
    m.header.frame_id = frame_id
    m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = 0.1, -0.2, 0.3, 0.9
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = 1.5, -2.5, 3.5
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = 0.1, 0.2, 9.8
    s = decode_imu(serialize_message(m))
    assert s.stamp_ns == 1_700_000_123_000_456_789
    assert s.quat_xyzw == (0.1, -0.2, 0.3, 0.9)
    assert s.gyro == (1.5, -2.5, 3.5)
    assert s.accel == (0.1, 0.2, 9.8)
    assert decode_imu(encode_imu(s.stamp_ns, s.quat_xyzw, s.gyro, s.accel, frame_id)) == s


@pytest.mark.parametrize('frame_id', ['', 'us', 'probe_frame'])
def test_image_matches_rclpy(frame_id):
    px = np.random.default_rng(0).integers(0, 256, (6, 5), dtype=np.uint8)
    m = Image(height=6, width=5, encoding='mono8', step=5, data=px.tobytes())
    m.header.stamp.sec, m.header.stamp.nanosec = 12, 34
    m.header.frame_id = frame_id
    raw = serialize_message(m)
    f = decode_image(raw)
    assert (f.stamp_ns, f.encoding, f.height, f.width) == (12_000_000_034, 'mono8', 6, 5)
    np.testing.assert_array_equal(f.pixels, px)
    # Padding bytes are unspecified in CDR (rclpy leaves them uninitialized): compare fields.
    g = decode_image(encode_image(12_000_000_034, px, frame_id))
    assert g[:4] == f[:4]
    np.testing.assert_array_equal(g.pixels, px)
    assert len(encode_image(12_000_000_034, px, frame_id)) == len(raw)


def test_non_mono8_and_damaged():
    m = Image(height=2, width=2, encoding='rgb8', step=6, data=bytes(12))
    assert decode_image(serialize_message(m)).pixels is None
    raw = encode_image(1, np.zeros((4, 4), np.uint8))
    with pytest.raises(DecodeError):
        decode_image(raw[:-3])
    with pytest.raises(DecodeError):
        decode_imu(encode_imu(1, (0, 0, 0, 1), (0, 0, 0), (0, 0, 0))[:60])


def test_imu_batch_matches_one_by_one():
    from dataset_tools.decode import decode_imu_batch
    rng = np.random.default_rng(2)
    datas = [encode_imu(1_000_000_000 * k + 7, tuple(rng.normal(size=4)),
                        tuple(rng.normal(size=3)), tuple(rng.normal(size=3)), 'sonologger_imu')
             for k in range(30)]
    datas += [encode_imu(5, (0, 0, 0, 1), (0, 0, 0), (0, 0, 9.8), 'other_id'), b'\x00\x01\x00']
    stamp, q, w, a, ok = decode_imu_batch(datas)
    assert ok.tolist() == [True] * 31 + [False]
    for i in range(31):
        s = decode_imu(datas[i])
        assert stamp[i] == s.stamp_ns
        assert tuple(q[i]) == s.quat_xyzw and tuple(w[i]) == s.gyro and tuple(a[i]) == s.accel
    assert np.isnan(q[-1]).all()
