"""The bare struct codec (autopilot/mavlink/codec.py) is byte-identical to pymavlink and rejects everything else."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from autopilot.mavlink import codec as fast

U8 = st.integers(0, 255)
U32 = st.integers(0, 2**32 - 1)
U64 = st.integers(0, 2**64 - 1)
F32 = st.floats(width=32)  # includes NaN, +-inf, subnormals, +-0
F32_FINITE = st.floats(width=32, allow_nan=False, allow_infinity=False)
# Zeros are common in real traffic and exercise the trailing-zero truncation.
F32_OR_ZERO = st.one_of(st.just(0.0), F32)
VEC3 = st.tuples(F32_OR_ZERO, F32_OR_ZERO, F32_OR_ZERO)
CONTROLS = st.lists(F32_OR_ZERO, min_size=16, max_size=16)
INT_OR_ZERO_U32 = st.one_of(st.just(0), U32)
INT_OR_ZERO_U64 = st.one_of(st.just(0), U64)


def pymavlink_pack(msg: mavlink.MAVLink_message, seq: int, sysid: int, compid: int) -> bytes:
    mav = mavlink.MAVLink(None, sysid, compid)
    mav.seq = seq
    return bytes(msg.pack(mav))


def pymavlink_parse(frame: bytes) -> mavlink.MAVLink_message:
    msgs = mavlink.MAVLink(None).parse_buffer(frame)
    assert msgs is not None and len(msgs) == 1
    return msgs[0]


def f32_bits(values) -> bytes:
    """Compare floats bit-exactly (NaN == NaN here)."""
    return struct.pack(f"<{len(values)}f", *values)


def sensor_frame(seq, sysid, compid, t, acc, gyro, mag, p_abs, p_diff, p_alt, temp, fields, sid) -> bytes:
    return fast.encode_hil_sensor(seq, sysid, compid, t, acc, gyro, mag, p_abs, p_diff, p_alt, temp, fields, sid)


def test_constants_match_the_pymavlink_dialect():
    assert fast.MSG_ID_HIL_SENSOR == mavlink.MAVLINK_MSG_ID_HIL_SENSOR
    assert fast.CRC_EXTRA_HIL_SENSOR == mavlink.MAVLink_hil_sensor_message.crc_extra
    assert fast.MSG_ID_HIL_ACTUATOR_CONTROLS == mavlink.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS
    assert fast.CRC_EXTRA_HIL_ACTUATOR_CONTROLS == mavlink.MAVLink_hil_actuator_controls_message.crc_extra
    assert fast.SENS_PAYLOAD_LEN == mavlink.MAVLink_hil_sensor_message.unpacker.size
    assert fast.ACT_PAYLOAD_LEN == mavlink.MAVLink_hil_actuator_controls_message.unpacker.size


@given(st.binary(max_size=300), st.integers(0, 0xFFFF))
def test_table_crc_equals_fastcrc_and_pymavlink(data, init):
    from pymavlink.generator.mavcrc import x25crc_slow

    ref = x25crc_slow()
    ref.crc = init
    ref.accumulate(data)
    assert fast.crc_mcrf4xx_table(data, init) == ref.crc == fast.crc_mcrf4xx(data, init)


@settings(max_examples=300)
@given(U8, U8, U8, INT_OR_ZERO_U64, VEC3, VEC3, VEC3, F32_OR_ZERO, F32_OR_ZERO, F32_OR_ZERO, F32_OR_ZERO,
       INT_OR_ZERO_U32, st.one_of(st.just(0), U8))
def test_hil_sensor_encoding_is_byte_identical_to_pymavlink(seq, sysid, compid, t, acc, gyro, mag, p_abs,
                                                            p_diff, p_alt, temp, fields, sid):
    ours = sensor_frame(seq, sysid, compid, t, acc, gyro, mag, p_abs, p_diff, p_alt, temp, fields, sid)
    msg = mavlink.MAVLink_hil_sensor_message(t, *acc, *gyro, *mag, p_abs, p_diff, p_alt, temp, fields, sid)
    assert ours == pymavlink_pack(msg, seq, sysid, compid)


@settings(max_examples=300)
@given(U8, U8, U8, INT_OR_ZERO_U64, CONTROLS, st.one_of(st.just(0), U8), INT_OR_ZERO_U64)
def test_hil_actuator_controls_encoding_is_byte_identical_to_pymavlink(seq, sysid, compid, t, controls, mode,
                                                                       flags):
    ours = fast.encode_hil_actuator_controls(seq, sysid, compid, t, controls, mode, flags)
    msg = mavlink.MAVLink_hil_actuator_controls_message(t, controls, mode, flags)
    assert ours == pymavlink_pack(msg, seq, sysid, compid)


@settings(max_examples=200)
@given(U8, U8, U8, INT_OR_ZERO_U64, CONTROLS, st.one_of(st.just(0), U8), INT_OR_ZERO_U64)
def test_actuator_decoder_reads_what_pymavlink_encodes(seq, sysid, compid, t, controls, mode, flags):
    frame = pymavlink_pack(mavlink.MAVLink_hil_actuator_controls_message(t, controls, mode, flags), seq, sysid,
                           compid)
    got = fast.decode_hil_actuator_controls(frame)
    ref = pymavlink_parse(frame)
    assert got is not None
    assert (got.seq, got.sysid, got.compid) == (seq, sysid, compid)
    assert (got.time_usec, got.mode, got.flags) == (ref.time_usec, ref.mode, ref.flags)
    assert f32_bits(got.controls) == f32_bits(ref.controls) == f32_bits(controls)


@settings(max_examples=200)
@given(U8, U8, U8, INT_OR_ZERO_U64, VEC3, VEC3, VEC3, F32_OR_ZERO, F32_OR_ZERO, F32_OR_ZERO, F32_OR_ZERO,
       INT_OR_ZERO_U32, st.one_of(st.just(0), U8))
def test_sensor_decoder_reads_what_pymavlink_encodes(seq, sysid, compid, t, acc, gyro, mag, p_abs, p_diff, p_alt,
                                                     temp, fields, sid):
    msg = mavlink.MAVLink_hil_sensor_message(t, *acc, *gyro, *mag, p_abs, p_diff, p_alt, temp, fields, sid)
    frame = pymavlink_pack(msg, seq, sysid, compid)
    got = fast.decode_hil_sensor(frame)
    assert got is not None
    assert (got.seq, got.sysid, got.compid, got.time_usec) == (seq, sysid, compid, t)
    assert (got.fields_updated, got.sensor_id) == (fields, sid)
    floats = (*got.acc, *got.gyro, *got.mag, got.abs_pressure, got.diff_pressure, got.pressure_alt, got.temperature)
    assert f32_bits(floats) == f32_bits((*acc, *gyro, *mag, p_abs, p_diff, p_alt, temp))


def test_encoder_refuses_what_pymavlink_refuses():
    with pytest.raises((OverflowError, struct.error)):
        fast.encode_hil_sensor(0, 1, 1, 0, (1e39, 0, 0), (0, 0, 0), (0, 0, 0), 0, 0, 0, 0, 0)
    with pytest.raises(ValueError):
        fast.encode_hil_actuator_controls(0, 1, 1, 0, [0.0] * 15, 0, 0)


def test_all_zero_payload_keeps_one_byte_like_pymavlink():
    frame = fast.encode_hil_actuator_controls(0, 1, 1, 0, [0.0] * 16, 0, 0)
    assert frame[1] == 1
    assert fast.decode_hil_actuator_controls(frame) == fast.HilActuatorControls(0, 1, 1, 0, (0.0,) * 16, 0, 0)


ACT_FRAME = fast.encode_hil_actuator_controls(9, 1, 1, 123_456, [0.5, 0.25, 0.75, 1.0] + [0.0] * 12, 128, 1)
SENS_FRAME = sensor_frame(9, 1, 51, 2000, (0.0, 0.0, -9.81), (0.1, 0.2, 0.3), (0.21, 0.0, 0.42), 1013.25, 0.0,
                          0.0, 15.0, 0x1BFF, 0)
DECODERS = [(fast.decode_hil_actuator_controls, ACT_FRAME), (fast.decode_hil_sensor, SENS_FRAME)]


@pytest.mark.parametrize(("decode", "frame"), DECODERS)
@given(data=st.data())
def test_truncated_frames_are_rejected(decode, frame, data):
    cut = data.draw(st.integers(0, len(frame) - 1))
    assert decode(frame[:cut]) is None


@pytest.mark.parametrize(("decode", "frame"), DECODERS)
@given(data=st.data())
def test_any_single_bit_flip_is_rejected(decode, frame, data):
    bit = data.draw(st.integers(0, 8 * len(frame) - 1))
    corrupt = bytearray(frame)
    corrupt[bit // 8] ^= 1 << (bit % 8)
    assert decode(bytes(corrupt)) is None


@pytest.mark.parametrize(("decode", "frame"), DECODERS)
@given(extra=st.binary(min_size=1, max_size=40))
def test_trailing_bytes_are_rejected(decode, frame, extra):
    assert decode(frame + extra) is None


@pytest.mark.parametrize("decode", [fast.decode_hil_actuator_controls, fast.decode_hil_sensor])
@given(junk=st.binary(max_size=120))
def test_random_bytes_are_rejected(decode, junk):
    assert decode(junk) is None


def test_each_decoder_rejects_the_other_message_and_heartbeats():
    mav = mavlink.MAVLink(None, 1, 1)
    heartbeat = bytes(mav.heartbeat_encode(2, 12, 0, 0, 3).pack(mav))
    assert fast.decode_hil_actuator_controls(SENS_FRAME) is None
    assert fast.decode_hil_sensor(ACT_FRAME) is None
    assert fast.decode_hil_actuator_controls(heartbeat) is None
    assert fast.decode_hil_sensor(heartbeat) is None


def signed_pack(msg: mavlink.MAVLink_message, key: bytes) -> bytes:
    mav = mavlink.MAVLink(None, 1, 1)
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.link_id = 3
    return bytes(msg.pack(mav))


SENSOR_MSG = mavlink.MAVLink_hil_sensor_message(4000, 0.1, 0.2, -9.8, 0.01, 0.02, 0.03, 0.2, 0.0, 0.4, 1013.0, 0.0,
                                                10.0, 15.0, 0x1BFF, 0)
ACT_MSG = mavlink.MAVLink_hil_actuator_controls_message(1, [0.5] * 16, 128, 1)


@pytest.mark.parametrize(("decode", "msg"), [(fast.decode_hil_sensor, SENSOR_MSG),
                                             (fast.decode_hil_actuator_controls, ACT_MSG)])
def test_mavlink1_frames_decode_to_what_pymavlink_reads(decode, msg):
    v1 = bytes(msg.pack(mavlink.MAVLink(None, 7, 51), force_mavlink1=True))
    assert v1[0] == fast.MAGIC_V1
    got = decode(v1)
    want = pymavlink_parse(v1)
    assert got is not None and (got.seq, got.sysid, got.compid) == (0, 7, 51)
    assert got.time_usec == want.time_usec
    assert not fast.is_signed(v1)


@pytest.mark.parametrize(("decode", "msg"), [(fast.decode_hil_sensor, SENSOR_MSG),
                                             (fast.decode_hil_actuator_controls, ACT_MSG)])
def test_signed_frames_decode_with_the_signature_stripped_and_checked_against_a_key(decode, msg):
    key = bytes(range(1, 33))
    signed = signed_pack(msg, key)
    assert signed[2] & fast.IFLAG_SIGNED and fast.is_signed(signed)
    got = decode(signed)
    assert got is not None and got.time_usec == msg.time_usec
    assert fast.signature_ok(signed, key)
    assert not fast.signature_ok(signed, bytes(32))
    forged = signed[:-1] + bytes((signed[-1] ^ 1,))
    assert decode(forged) is not None and not fast.signature_ok(forged, key)  # the tag is outside the CRC
    assert not fast.signature_ok(pymavlink_pack(msg, 0, 1, 1), key)  # unsigned: nothing to check


def test_unknown_incompat_flags_and_a_missing_signature_are_refused():
    frame = bytearray(SENS_FRAME)
    frame[2] = 0x02  # no such incompat flag: we cannot know how to read the frame
    assert fast.decode_hil_sensor(bytes(frame)) is None
    frame[2] = fast.IFLAG_SIGNED  # says signed, but carries no signature: truncated
    assert fast.decode_hil_sensor(bytes(frame)) is None


def test_payload_longer_than_the_message_is_left_to_pymavlink():
    # A newer dialect could append extension fields; pymavlink truncates them, we defer to it.
    payload = ACT_FRAME[10:-2] + bytes(fast.ACT_PAYLOAD_LEN - len(ACT_FRAME[10:-2])) + b"\x07"
    head = bytes((0xFD, len(payload), 0, 0, 9, 1, 1)) + fast.MSG_ID_HIL_ACTUATOR_CONTROLS.to_bytes(3, "little")
    crc = fast.crc_mcrf4xx(bytes((fast.CRC_EXTRA_HIL_ACTUATOR_CONTROLS,)), fast.crc_mcrf4xx(head[1:] + payload))
    frame = head + payload + crc.to_bytes(2, "little")
    assert fast.decode_hil_actuator_controls(frame) is None
    assert pymavlink_parse(frame).get_type() == "HIL_ACTUATOR_CONTROLS"


def test_decoded_nan_controls_stay_nan():
    frame = fast.encode_hil_actuator_controls(0, 1, 1, 0, [math.nan] * 4 + [0.0] * 12, 128, 0)
    got = fast.decode_hil_actuator_controls(frame)
    assert got is not None and all(math.isnan(c) for c in got.controls[:4])


def test_decoded_messages_are_ordinary_frozen_dataclasses():
    import dataclasses

    act = fast.decode_hil_actuator_controls(ACT_FRAME)
    assert act == fast.HilActuatorControls(9, 1, 1, 123_456, (0.5, 0.25, 0.75, 1.0) + (0.0,) * 12, 128, 1)
    sens = fast.decode_hil_sensor(SENS_FRAME)
    r = f32_round
    assert sens == fast.HilSensor(9, 1, 51, 2000, (0.0, 0.0, r(-9.81)), (r(0.1), r(0.2), r(0.3)),
                                  (r(0.21), 0.0, r(0.42)), 1013.25, 0.0, 0.0, 15.0, 0x1BFF, 0)
    for msg in (act, sens):
        with pytest.raises(dataclasses.FrozenInstanceError):
            msg.time_usec = 0  # type: ignore[misc]
        assert not hasattr(msg, "__dict__")


def f32_round(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]
