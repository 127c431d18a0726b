"""CDR codecs for the sensor stream encodings and the JSON string topics.

No rclpy import: the same bytes are published raw by live nodes
(``publisher.publish(raw)``), received by raw subscriptions and stored in
bags.  The hot paths (block, imu, string) are hand-written little-endian CDR
with numpy; the tests check byte equality with rosbags' own serializer for the
Jazzy type store.

Layouts (offsets after the 4-byte CDR encapsulation header; CDR aligns each
primitive to its size relative to that point):

- ``sensor_msgs/msg/PointCloud2`` (block): header, height=1, width=N, fields
  t,x,y,z float32 at 0,4,8,12, is_bigendian=False, point_step=16,
  row_step=16N, data, is_dense=True.
- ``sensor_msgs/msg/Imu`` (imu): header, orientation (0,0,0,1), covariance
  [-1, 0...], angular velocity 0 with covariance [-1, 0...] (REP-145: absent),
  linear acceleration in m/s^2 with zero covariance (unknown).
- ``std_msgs/msg/String``: uint32 length (incl. NUL), UTF-8 bytes, NUL.
"""
from __future__ import annotations

import struct
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Iterable, List, Optional, Sequence, Tuple

import numpy as np

from racket_impact_ros.streams import BLOCK_TYPE, IMU_TYPE, STRING_TYPE, SampleBlock

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

__all__ = [
    'EncodingError', 'encode_block', 'decode_block', 'encode_imu', 'decode_imu',
    'decode_imu_many', 'decode_imu_arrays', 'encode_string', 'decode_string',
    'normalize_typename', 'jazzy_typestore', 'deserialize', 'encoding_of_type',
    'peek_frame_id', 'peek_stamp_ns', 'CDR_LE_HEADER', 'BLOCK_FIELDS',
]

CDR_LE_HEADER = b'\x00\x01\x00\x00'   # CDR_LE, no options
_CDR_BE_HEADER = b'\x00\x00\x00\x00'

#: PointField.datatype value for float32.
FLOAT32 = 7
#: Field names of the block encoding, in their canonical order (offsets 0, 4, 8, 12).
BLOCK_FIELDS = ('t', 'x', 'y', 'z')
BLOCK_POINT_STEP = 16


class EncodingError(ValueError):
    """A message does not have the layout of the expected encoding (reason in the text)."""


# --------------------------------------------------------------------------- type names
def normalize_typename(name: str) -> str:
    """Map old/alternative type names to ROS 2 ``pkg/msg/Type`` form.

    ``std_msgs/String`` -> ``std_msgs/msg/String``;
    ``std_msgs::msg::String`` -> ``std_msgs/msg/String``;
    ``std_msgs/msg/dds_/String_`` -> ``std_msgs/msg/String``.
    Names already in the ``pkg/{msg,srv,action}/Type`` form are unchanged.
    """
    name = name.strip().replace('::', '/')
    parts = [p for p in name.split('/') if p]
    if len(parts) == 4 and parts[2] == 'dds_' and parts[3].endswith('_'):
        parts = [parts[0], parts[1], parts[3][:-1]]
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    return '/'.join(parts)


def encoding_of_type(typename: str) -> str:
    """Encoding guess from a topic's type: 'block', 'imu', 'string' or 'other'."""
    typename = normalize_typename(typename)
    return {BLOCK_TYPE: 'block', IMU_TYPE: 'imu', STRING_TYPE: 'string'}.get(typename, 'other')


@lru_cache(maxsize=1)
def jazzy_typestore() -> Typestore:
    """The rosbags type store with the ROS 2 Jazzy message definitions."""
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def deserialize(raw: bytes, typename: str, typestore: Optional[Typestore] = None) -> object:
    """Deserialize any CDR message of the Jazzy store (or of ``typestore``).

    Old type names are normalised.  Raises EncodingError with the reason when
    the type is unknown or the bytes do not fit its definition.
    """
    store = typestore if typestore is not None else jazzy_typestore()
    typename = normalize_typename(typename)
    if typename not in store.fielddefs:
        raise EncodingError(f'unknown message type {typename!r}')
    try:
        return store.deserialize_cdr(bytes(raw), typename)
    except Exception as exc:  # rosbags raises several exception types on bad data
        raise EncodingError(f'cannot deserialize {typename}: {exc}') from None


# --------------------------------------------------------------------------- CDR helpers
def _pad(n: int, align: int) -> int:
    return (-n) % align


def _cdr_string(out: bytearray, text: bytes) -> None:
    """Append an aligned CDR string (uint32 length incl. NUL, bytes, NUL)."""
    out += b'\x00' * _pad(len(out) - 4, 4)
    out += struct.pack('<I', len(text) + 1)
    out += text
    out += b'\x00'


def stamp_bytes(stamp_ns: int) -> bytes:
    """builtin_interfaces/Time of ``stamp_ns`` (ns) as little-endian CDR (int32 sec, uint32
    nanosec); EncodingError outside the int32 seconds range."""
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    if not -2**31 <= sec < 2**31:
        raise EncodingError(f'stamp {stamp_ns} ns out of the int32 seconds range')
    return struct.pack('<iI', sec, nsec)


def _header_bytes(stamp_ns: int, frame_id: str) -> bytearray:
    """CDR encapsulation + std_msgs/Header (stamp, frame_id)."""
    out = bytearray(CDR_LE_HEADER)
    out += stamp_bytes(stamp_ns)
    _cdr_string(out, frame_id.encode('utf-8'))
    return out


class _Cursor:
    """Minimal little-endian CDR reader with bounds checks."""

    __slots__ = ('buf', 'pos')

    def __init__(self, raw: bytes, what: str):
        if len(raw) < 4:
            raise EncodingError(f'{what}: {len(raw)} bytes, shorter than the CDR header')
        if raw[1] == 0:
            raise EncodingError(f'{what}: big-endian CDR encapsulation is not supported')
        if raw[1] != 1:
            raise EncodingError(f'{what}: unknown CDR encapsulation 0x{raw[0]:02x}{raw[1]:02x}')
        self.buf = raw
        self.pos = 4

    def align(self, n: int) -> None:
        """Advance the read position to the next multiple of ``n`` bytes after the CDR header."""
        self.pos += _pad(self.pos - 4, n)

    def take(self, fmt: str, size: int, align: int) -> Tuple[Any, ...]:
        """The values of struct format ``fmt`` (``size`` bytes, aligned to ``align`` bytes) at the read
        position, which moves past them; EncodingError when the message is too short."""
        self.align(align)
        end = self.pos + size
        if end > len(self.buf):
            raise EncodingError('message truncated')
        vals = struct.unpack_from(fmt, self.buf, self.pos)
        self.pos = end
        return vals

    def string(self) -> str:
        """The CDR string (uint32 length incl. NUL, UTF-8 bytes, NUL) at the read position."""
        (n,) = self.take('<I', 4, 4)
        end = self.pos + n
        if n == 0 or end > len(self.buf):
            raise EncodingError('bad string length in message')
        text = self.buf[self.pos:end - 1]
        self.pos = end
        return bytes(text).decode('utf-8', errors='replace')


def _read_header(cur: _Cursor) -> Tuple[int, str]:
    sec, nsec = cur.take('<iI', 8, 4)
    frame = cur.string()
    return sec * 1_000_000_000 + nsec, frame


def peek_stamp_ns(raw: bytes) -> int:
    """header.stamp (ns) of any message that starts with a std_msgs/Header."""
    cur = _Cursor(raw, 'message')
    sec, nsec = cur.take('<iI', 8, 4)
    return sec * 1_000_000_000 + nsec


def peek_frame_id(raw: bytes) -> str:
    """header.frame_id of any message that starts with a std_msgs/Header."""
    return _read_header(_Cursor(raw, 'message'))[1]


# --------------------------------------------------------------------------- block
@lru_cache(maxsize=1)
def _block_fields_bytes() -> bytes:
    """The constant ``fields`` sequence of the block encoding (alignment-neutral:
    it starts and ends 4-byte aligned)."""
    out = bytearray(struct.pack('<I', len(BLOCK_FIELDS)))
    for i, name in enumerate(BLOCK_FIELDS):
        out += struct.pack('<I', 2) + name.encode() + b'\x00'
        out += b'\x00' * _pad(len(out), 4)
        out += struct.pack('<IB', 4 * i, FLOAT32)
        out += b'\x00' * _pad(len(out), 4)
        out += struct.pack('<I', 1)
    return bytes(out)


_BLOCK_DTYPE = np.dtype({'names': list(BLOCK_FIELDS), 'formats': ['<f4'] * 4,
                         'offsets': [0, 4, 8, 12], 'itemsize': 16})


def encode_block(block: SampleBlock) -> bytes:
    """Serialize a SampleBlock as sensor_msgs/msg/PointCloud2 (block encoding)."""
    n = len(block)
    accel = np.asarray(block.accel)
    if accel.shape != (n, 3):
        raise EncodingError(f'block accel shape {accel.shape} does not match {n} offsets')
    data = np.empty(n, dtype=_BLOCK_DTYPE)
    data['t'] = block.t_offset_s
    data['x'] = accel[:, 0]
    data['y'] = accel[:, 1]
    data['z'] = accel[:, 2]
    out = _header_bytes(block.stamp_ns, block.frame_id)
    out += b'\x00' * _pad(len(out) - 4, 4)
    out += struct.pack('<II', 1, n)
    out += _block_fields_bytes()
    out += struct.pack('<?', False)
    out += b'\x00' * _pad(len(out) - 4, 4)
    out += struct.pack('<III', BLOCK_POINT_STEP, BLOCK_POINT_STEP * n, BLOCK_POINT_STEP * n)
    out += data.tobytes()
    out += b'\x01'   # is_dense
    return bytes(out)


def _parse_pointcloud(raw: bytes):
    """Parse a PointCloud2's scalar parts; returns (stamp_ns, frame_id, height,
    width, fields[(name, offset, datatype, count)], is_bigendian, point_step,
    row_step, data_start, data_len, is_dense)."""
    cur = _Cursor(raw, 'PointCloud2')
    stamp_ns, frame = _read_header(cur)
    height, width, nfields = cur.take('<III', 12, 4)
    if nfields > 1024:
        raise EncodingError(f'PointCloud2 with {nfields} fields')
    fields = []
    for _ in range(nfields):
        name = cur.string()
        offset, = cur.take('<I', 4, 4)
        datatype, = cur.take('<B', 1, 1)
        count, = cur.take('<I', 4, 4)
        fields.append((name, offset, datatype, count))
    is_big, = cur.take('<?', 1, 1)
    point_step, row_step, data_len = cur.take('<III', 12, 4)
    data_start = cur.pos
    if data_start + data_len + 1 > len(raw):
        raise EncodingError(f'PointCloud2 data ({data_len} bytes) runs past the message end')
    is_dense = raw[data_start + data_len] != 0
    rest = len(raw) - (data_start + data_len + 1)
    if rest > 3:
        raise EncodingError(f'PointCloud2 has {rest} trailing bytes')
    return (stamp_ns, frame, height, width, fields, is_big, point_step, row_step,
            data_start, data_len, is_dense)


_UNPACK_HDR = struct.Struct('<iII').unpack_from
_UNPACK_3I = struct.Struct('<III').unpack_from


def _decode_block_canonical(raw: bytes, sensor: str):
    """Fast path for the layout encode_block writes; None when it does not apply
    (the general parser then decides, with reasons)."""
    if len(raw) < 16 or raw[:4] != CDR_LE_HEADER:
        return None
    sec, nsec, flen = _UNPACK_HDR(raw, 4)
    pos = 16 + flen
    pos += (-(pos - 4)) % 4
    fields = _block_fields_bytes()
    fstart = pos + 8
    fend = fstart + len(fields)
    if raw[fstart:fend] != fields or raw[fend] != 0:
        return None
    height, width = struct.unpack_from('<II', raw, pos)
    point_step, row_step, data_len = _UNPACK_3I(raw, fend + 4)
    n = width * height
    start = fend + 16
    if (height != 1 or point_step != 16 or row_step != 16 * width or data_len != row_step
            or not 0 <= len(raw) - (start + data_len) - 1 <= 3):
        return None
    frame = raw[16:16 + flen - 1].decode('utf-8', errors='replace') if flen else ''
    arr = np.frombuffer(raw, dtype='<f4', count=4 * n, offset=start).reshape(n, 4)
    return SampleBlock(sensor, frame, sec * 1_000_000_000 + nsec, arr[:, 0], arr[:, 1:4])


def decode_block(raw: bytes, sensor: str = '') -> SampleBlock:
    """Decode a block-encoded PointCloud2 into a SampleBlock.

    Any field order and offsets are accepted as long as t, x, y, z are
    single float32 fields inside point_step.  Inconsistent layouts raise
    EncodingError with the reason.  t_offset_s and accel are read-only float32
    views into ``raw`` (copy them to modify).
    """
    fast = _decode_block_canonical(raw, sensor)
    if fast is not None:
        return fast
    (stamp_ns, frame, height, width, fields, is_big, point_step, row_step,
     data_start, data_len, _dense) = _parse_pointcloud(raw)
    if is_big:
        raise EncodingError('big-endian point data is not supported')
    byname = {f[0]: f for f in fields}
    missing = [n for n in BLOCK_FIELDS if n not in byname]
    if missing:
        raise EncodingError(f'missing field(s) {", ".join(missing)} (has {[f[0] for f in fields]})')
    for name in BLOCK_FIELDS:
        _, offset, datatype, count = byname[name]
        if datatype != FLOAT32:
            raise EncodingError(f'field {name!r} has datatype {datatype}, expected float32 (7)')
        if count != 1:
            raise EncodingError(f'field {name!r} has count {count}, expected 1')
        if offset + 4 > point_step:
            raise EncodingError(f'field {name!r} at offset {offset} does not fit point_step {point_step}')
    if point_step < 16:
        raise EncodingError(f'point_step {point_step} is smaller than four float32 fields')
    if row_step != point_step * width:
        raise EncodingError(f'row_step {row_step} != point_step {point_step} x width {width}')
    if data_len != row_step * height:
        raise EncodingError(f'data length {data_len} != row_step {row_step} x height {height}')
    n = width * height
    if (byname['t'][1], byname['x'][1], byname['y'][1], byname['z'][1]) == (0, 4, 8, 12) \
            and point_step == 16:
        arr = np.frombuffer(raw, dtype='<f4', count=4 * n, offset=data_start).reshape(n, 4)
        t = arr[:, 0]
        accel = arr[:, 1:4]
    else:
        dtype = np.dtype({'names': list(BLOCK_FIELDS), 'formats': ['<f4'] * 4,
                          'offsets': [byname[k][1] for k in BLOCK_FIELDS],
                          'itemsize': point_step})
        rec = np.frombuffer(raw, dtype=dtype, count=n, offset=data_start)
        t = rec['t']
        accel = np.stack([rec['x'], rec['y'], rec['z']], axis=1)
    return SampleBlock(sensor, frame, stamp_ns, t, accel)


def decode_blocks_arrays(raws: Sequence[bytes]) -> Tuple[np.ndarray, np.ndarray, List[str], List[Tuple[int, str]]]:
    """Vectorised decode of many block messages of one topic.

    Returns (times_ns int64 (S,), accel float64 (S, 3), frame_ids, bad) where
    bad lists (message index, reason) of messages that were skipped.  Messages
    of equal length whose bytes before the data equal the first one's except
    for the stamp share its (validated) layout and are decoded by one
    ``np.frombuffer``; the others go through :func:`decode_block` one by one.
    Sample order follows message order.
    """
    n = len(raws)
    bad: List[Tuple[int, str]] = []
    frames: List[str] = []
    if not n:
        return np.zeros(0, np.int64), np.zeros((0, 3)), frames, bad
    lengths = np.fromiter((len(r) for r in raws), dtype=np.int64, count=n)
    pieces: List[Tuple[int, np.ndarray, np.ndarray]] = []    # (first msg index, times, accel) in msg order

    def single(i: int) -> None:
        try:
            blk = decode_block(raws[i])
        except EncodingError as exc:
            bad.append((i, str(exc)))
            return
        if blk.frame_id not in frames:
            frames.append(blk.frame_id)
        times = blk.stamp_ns + np.rint(blk.t_offset_s.astype(np.float64) * 1e9).astype(np.int64)
        pieces.append((i, times[None, :], np.asarray(blk.accel, np.float64)[None, :, :]))

    for length in np.unique(lengths):
        idx = np.flatnonzero(lengths == length)
        for i in _decode_same_length(raws, idx, int(length), pieces, frames):
            single(int(i))
    pieces.sort(key=lambda p: p[0])
    if not pieces:
        return np.zeros(0, np.int64), np.zeros((0, 3)), frames, bad
    times = np.concatenate([p[1].reshape(-1) for p in pieces])
    accel = np.concatenate([p[2].reshape(-1, 3) for p in pieces])
    bad.sort()
    return times, accel, frames, bad


def _decode_same_length(raws: Sequence[bytes], idx: np.ndarray, length: int,
                        pieces: List[Tuple[int, np.ndarray, np.ndarray]], frames: List[str]) -> np.ndarray:
    """Decode the messages ``idx`` (all ``length`` bytes) that share the first one's
    canonical layout with one strided view of their joined bytes, appending (first message
    index, times ns, accel m/s^2) runs of consecutive messages to ``pieces`` and the frame id
    to ``frames``; returns the indices left for one-by-one decoding."""
    first = bytes(raws[idx[0]])
    try:
        layout = _parse_pointcloud(first)
        blk0 = decode_block(first)
    except EncodingError:
        return idx
    data_start, data_len = layout[8], layout[9]
    canonical = (layout[6] == 16 and layout[2] == 1 and
                 [(f[0], f[1]) for f in layout[4]] == [(k, 4 * j) for j, k in enumerate(BLOCK_FIELDS)])
    if not canonical or len(idx) == 1:
        return idx
    joined = b''.join(raws[i] for i in idx) if len(idx) < len(raws) else b''.join(raws)
    mat = np.frombuffer(joined, dtype=np.uint8).reshape(len(idx), length)
    tail = data_start + data_len
    same = ((mat[:, 12:data_start] == mat[0, 12:data_start]).all(axis=1)
            & (mat[:, :4] == mat[0, :4]).all(axis=1) & (mat[:, tail:] == mat[0, tail:]).all(axis=1))
    if blk0.frame_id not in frames:
        frames.append(blk0.frame_id)
    good = np.flatnonzero(same)
    if not len(good):
        return idx[~same]
    m = len(idx)
    npts = data_len // 16
    # strided (possibly unaligned) views straight into the joined bytes: no copies
    sec = np.ndarray((m,), '<i4', joined, 4, (length,))
    nsec = np.ndarray((m,), '<u4', joined, 8, (length,))
    pts = np.ndarray((m, npts, 4), '<f4', joined, data_start, (length, 16, 4))
    stamps = sec.astype(np.int64) * 1_000_000_000 + nsec
    times = np.rint(pts[:, :, 0] * np.float64(1e9)).astype(np.int64)
    times += stamps[:, None]
    accel = pts[:, :, 1:4].astype(np.float64)
    if len(good) < m:
        times, accel = times[good], accel[good]
    # keep message order: split into runs of consecutive message indices
    gidx = idx[good]
    breaks = np.flatnonzero(np.diff(gidx) != 1) + 1
    for run in np.split(np.arange(len(gidx)), breaks):
        pieces.append((int(gidx[run[0]]), times[run], accel[run]))
    return idx[~same]


# --------------------------------------------------------------------------- imu
_IMU_ORIENT = struct.pack('<4d', 0.0, 0.0, 0.0, 1.0) + struct.pack('<9d', -1.0, *([0.0] * 8))
_IMU_GYRO = struct.pack('<3d', 0.0, 0.0, 0.0) + struct.pack('<9d', -1.0, *([0.0] * 8))
_IMU_ACCEL_COV = struct.pack('<9d', *([0.0] * 9))
#: float64 index of linear_acceleration.x counted from the start of orientation.
_IMU_ACC_INDEX = 4 + 9 + 3 + 9


def encode_imu(sensor: str, frame_id: str, stamp_ns: int, accel_xyz: Sequence[float]) -> bytes:
    """Serialize one sample as sensor_msgs/msg/Imu (REP-145: orientation and
    angular velocity absent, covariance[0] = -1).  ``sensor`` is informational."""
    del sensor
    out = _header_bytes(stamp_ns, frame_id)
    out += b'\x00' * _pad(len(out) - 4, 8)
    ax, ay, az = (float(v) for v in accel_xyz)
    out += _IMU_ORIENT + _IMU_GYRO + struct.pack('<3d', ax, ay, az) + _IMU_ACCEL_COV
    return bytes(out)


def _imu_layout(raw: bytes) -> Tuple[int, str]:
    """Return (offset of orientation.x, frame_id) after checking the size."""
    cur = _Cursor(raw, 'Imu')
    _, frame = _read_header(cur)
    cur.align(8)
    body = cur.pos
    need = body + 8 * (_IMU_ACC_INDEX + 3 + 9)
    if len(raw) != need:
        raise EncodingError(f'Imu message is {len(raw)} bytes, expected {need}')
    return body, frame


def decode_imu(raw: bytes, sensor: str = '') -> SampleBlock:
    """Decode one sensor_msgs/msg/Imu into a SampleBlock with N = 1."""
    body, frame = _imu_layout(raw)
    cur = _Cursor(raw, 'Imu')
    stamp_ns = _read_header(cur)[0]
    acc = np.frombuffer(raw, dtype='<f8', count=3, offset=body + 8 * _IMU_ACC_INDEX)
    return SampleBlock(sensor, frame, stamp_ns, np.zeros(1), acc.reshape(1, 3).copy())


def imu_covariance_markers(raw: bytes) -> Tuple[float, float, float]:
    """covariance[0] of orientation, angular velocity and linear acceleration of an Imu
    message that :func:`decode_imu` accepted (REP-145: -1 = that quantity is absent)."""
    body = len(raw) - 8 * (_IMU_ACC_INDEX + 3 + 9)
    orientation, = struct.unpack_from('<d', raw, body + 8 * 4)
    gyro, = struct.unpack_from('<d', raw, body + 8 * (4 + 9 + 3))
    accel, = struct.unpack_from('<d', raw, body + 8 * (_IMU_ACC_INDEX + 3))
    return orientation, gyro, accel


def encode_imu_many(frame_id: str, times_ns: np.ndarray, accel: np.ndarray) -> List[bytes]:
    """Vectorised encode_imu for a run of samples of one frame (same bytes)."""
    times_ns = np.asarray(times_ns, dtype=np.int64)
    accel = np.asarray(accel, dtype='<f8')
    n = len(times_ns)
    if accel.shape != (n, 3):
        raise EncodingError(f'accel shape {accel.shape} does not match {n} stamps')
    template = np.frombuffer(encode_imu('', frame_id, 0, (0.0, 0.0, 0.0)), dtype=np.uint8)
    body, _ = _imu_layout(template.tobytes())
    mat = np.tile(template, (n, 1))
    sec, nsec = np.divmod(times_ns, 1_000_000_000)
    if n and (sec.min() < -2**31 or sec.max() >= 2**31):
        raise EncodingError('stamp out of the int32 seconds range')
    mat[:, 4:8] = sec.astype('<i4').view(np.uint8).reshape(n, 4)
    mat[:, 8:12] = nsec.astype('<u4').view(np.uint8).reshape(n, 4)
    a0 = body + 8 * _IMU_ACC_INDEX
    mat[:, a0:a0 + 24] = np.ascontiguousarray(accel).view(np.uint8).reshape(n, 24)
    flat = mat.tobytes()
    length = mat.shape[1]
    return [flat[i * length:(i + 1) * length] for i in range(n)]


def decode_imu_arrays(raws: Iterable[bytes]) -> Tuple[np.ndarray, np.ndarray, List[str]]:
    """Vectorised decode of many Imu messages.

    Returns (times_ns int64 (N,), accel float64 (N, 3), frame_ids of the
    distinct layouts).  Messages of equal length share one layout (frame_id
    length fixes every offset), so each group is decoded by one
    ``np.frombuffer`` over the joined bytes.
    """
    raws = [bytes(r) for r in raws]
    n = len(raws)
    times = np.empty(n, dtype=np.int64)
    accel = np.empty((n, 3), dtype=np.float64)
    frames: List[str] = []
    if not n:
        return times, accel, frames
    lengths = np.fromiter((len(r) for r in raws), dtype=np.int64, count=n)
    for length in np.unique(lengths):
        idx = np.flatnonzero(lengths == length)
        first = raws[idx[0]]
        body, frame = _imu_layout(first)
        if frame not in frames:
            frames.append(frame)
        joined = b''.join(raws[i] for i in idx) if len(idx) < n else b''.join(raws)
        mat = np.frombuffer(joined, dtype=np.uint8).reshape(len(idx), int(length))
        if not (mat[:, 1] == 1).all():
            raise EncodingError('Imu message with a non little-endian CDR header')
        sec = mat[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64)
        nsec = mat[:, 8:12].copy().view('<u4')[:, 0].astype(np.int64)
        times[idx] = sec * 1_000_000_000 + nsec
        a0 = body + 8 * _IMU_ACC_INDEX
        accel[idx] = mat[:, a0:a0 + 24].copy().view('<f8')
    return times, accel, frames


def decode_imu_many(raws: Iterable[bytes], sensor: str = '') -> SampleBlock:
    """Vectorised decode of many Imu messages into one SampleBlock.

    stamp_ns is the first message's stamp; t_offset_s are float64 seconds
    (float32 would lose microseconds over a long recording).
    """
    times, accel, frames = decode_imu_arrays(raws)
    if not len(times):
        return SampleBlock(sensor, '', 0, np.zeros(0), np.zeros((0, 3)))
    stamp = int(times[0])
    return SampleBlock(sensor, frames[0], stamp, (times - stamp) * 1e-9, accel)


# --------------------------------------------------------------------------- string
def encode_string(text: str) -> bytes:
    """Serialize std_msgs/msg/String."""
    data = text.encode('utf-8')
    if b'\x00' in data:
        raise EncodingError('string contains a NUL character')
    return CDR_LE_HEADER + struct.pack('<I', len(data) + 1) + data + b'\x00'


def decode_string(raw: bytes) -> str:
    """Deserialize std_msgs/msg/String."""
    cur = _Cursor(bytes(raw), 'String')
    text = cur.string()
    if len(raw) - cur.pos > 3:
        raise EncodingError(f'String message has {len(raw) - cur.pos} trailing bytes')
    return text


def block_type_for(encoding: str) -> str:
    """Message type of a sensor stream encoding ('block' or 'imu')."""
    try:
        return {'block': BLOCK_TYPE, 'imu': IMU_TYPE}[encoding]
    except KeyError:
        raise ValueError(f"unknown sensor encoding {encoding!r} (expected 'block' or 'imu')") from None


def msgdef_for(typename: str) -> Tuple[str, str]:
    """(message definition text, RIHS01 hash) of a Jazzy type, for bag writers."""
    store = jazzy_typestore()
    typename = normalize_typename(typename)
    msgdef, _ = store.generate_msgdef(typename, ros_version=2)
    return msgdef, store.hash_rihs01(typename)
