"""The compiled inner loop of the BLF fast path: objects of a decompressed container stream.

A BLF file is a file header followed by ``LOG_CONTAINER`` objects whose (usually zlib
compressed) payload is a byte stream of further objects; an object may start in one container
and end in the next. :func:`parse_objects` walks such a stream once, the same way python-can's
``BLFReader._parse_data`` does (find ``b"LOBJ"`` within the next 8 bytes, object header version
1 or 2, timestamp flags ``1`` = 10 µs else 1 ns, remote frames carry no data as in
``can.Message``), and writes every CAN frame straight into the preallocated columns of a
:class:`~dctval.io.frames.FrameTable`. Nothing per frame is built in Python.

Object layouts (offsets from the end of the object header) follow python-can 4.6
(``can/io/blf.py``) and Tobias Lorenz' ``vector_blf`` for the object types python-can skips.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import njit

from dctval.core.kernel_cache import install as _install_kernel_cache

# the kernels below are cached in the user cache, not in the package (before any @njit)
_install_kernel_cache("io", [Path(__file__)])

# Object types (vector_blf ObjectType numbering).
CAN_MESSAGE = 1
CAN_ERROR = 2
CAN_OVERLOAD = 3
LOG_CONTAINER = 10
CAN_ERROR_EXT = 73
CAN_MESSAGE2 = 86
CAN_FD_MESSAGE = 100
CAN_FD_MESSAGE_64 = 101
CAN_FD_ERROR_64 = 104

#: Names of object types that appear in counts.
OBJECT_NAMES = {
    CAN_MESSAGE: "CAN_MESSAGE",
    CAN_ERROR: "CAN_ERROR",
    CAN_OVERLOAD: "CAN_OVERLOAD",
    4: "CAN_STATISTIC",
    5: "APP_TRIGGER",
    LOG_CONTAINER: "LOG_CONTAINER",
    31: "CAN_DRIVER_ERROR",
    65: "APP_TEXT",
    CAN_ERROR_EXT: "CAN_ERROR_EXT",
    74: "CAN_DRIVER_ERROR_EXT",
    CAN_MESSAGE2: "CAN_MESSAGE2",
    96: "GLOBAL_MARKER",
    CAN_FD_MESSAGE: "CAN_FD_MESSAGE",
    CAN_FD_MESSAGE_64: "CAN_FD_MESSAGE_64",
    CAN_FD_ERROR_64: "CAN_FD_ERROR_64",
    115: "RESTORE_POINT_CONTAINER",
}

# Indices into the ``stats`` array returned by parse_objects.
ST_CAN = 0               # CAN_MESSAGE / CAN_MESSAGE2 rows
ST_CAN_FD = 1            # CAN_FD_MESSAGE rows
ST_CAN_FD64 = 2          # CAN_FD_MESSAGE_64 rows
ST_ERROR_EXT = 3         # CAN_ERROR_EXT rows (is_error)
ST_ERROR = 4             # CAN_ERROR rows (is_error; python-can drops them)
ST_FD_ERROR64 = 5        # CAN_FD_ERROR_64 rows (is_error; python-can drops them)
ST_OVERLOAD = 6          # CAN_OVERLOAD objects (counted, no row)
ST_UNKNOWN_HEADER = 7    # objects with a header version other than 1 or 2 (skipped)
ST_BAD_SIZE = 8          # object sizes smaller than a header (corruption)
ST_SKIPPED_BYTES = 9     # bytes skipped while searching the next b"LOBJ"
ST_RESYNCS = 10          # times the next object was not where it should be
ST_DLC_OVER_8 = 11       # classic / error frames with a DLC byte > 8 (dlc clipped to 8)
ST_FD_OVER_64 = 12       # FD frames claiming > 64 valid bytes (clipped to 64)
ST_OTHER = 13            # objects of other types (their types are in ``other_types``)
ST_OVERSIZED = 14        # objects declaring more than MAX_FRAME_OBJECT / MAX_OBJECT bytes,
                         # or a skipped object whose declared size missed the next object
N_STATS = 15

#: Largest size a frame object may declare [bytes]: a CAN_FD_MESSAGE_64 with a v2 header,
#: 64 data bytes and its extended frame data is below 200; beyond this the size is corrupt.
MAX_FRAME_OBJECT = 1024
#: Largest size any other object inside a container may declare [bytes] (text, Ethernet and
#: MOST objects stay far below). A larger size is corrupt: resync on the next ``b"LOBJ"``
#: instead of waiting for (and re-joining) megabytes of following containers.
MAX_OBJECT = 1 << 20

# parse_objects status.
DONE = 0        # the stream was used up; ``consumed`` is where the incomplete tail starts
NEED_ROOM = 1   # the output table is full; grow it and call again from ``consumed``

_FD_DLC = np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64], np.uint8)


@njit(cache=True, inline="always")
def _u16(buf, pos):
    return np.uint32(buf[pos]) | (np.uint32(buf[pos + 1]) << np.uint32(8))


@njit(cache=True, inline="always")
def _u32(buf, pos):
    return (np.uint32(buf[pos]) | (np.uint32(buf[pos + 1]) << np.uint32(8))
            | (np.uint32(buf[pos + 2]) << np.uint32(16))
            | (np.uint32(buf[pos + 3]) << np.uint32(24)))


@njit(cache=True, inline="always")
def _u64(buf, pos):
    return np.uint64(_u32(buf, pos)) | (np.uint64(_u32(buf, pos + 4)) << np.uint64(32))


@njit(cache=True, inline="always")
def _is_lobj(buf, k):
    return buf[k] == 76 and buf[k + 1] == 79 and buf[k + 2] == 66 and buf[k + 3] == 74


@njit(cache=True, inline="always")
def _fd_len(dlc):
    return _FD_DLC[dlc] if dlc <= 15 else np.uint8(64)


@njit(cache=True, nogil=True)
def parse_objects(buf, start_timestamp, row, timestamp, channel, arbitration_id, is_extended,
                  is_fd, is_remote, is_error, dlc, data, big_ts_rows, big_ts_raw, big_ts_ten_us,
                  other_types, stats):
    """Parse the objects of one decompressed stream into preallocated frame columns.

    Parameters
    ----------
    buf
        uint8 stream: the incomplete tail of the previous call followed by decompressed
        container data.
    start_timestamp
        The file header's measurement start [s, POSIX].
    row
        First row of the output columns to fill.
    timestamp, channel, arbitration_id, is_extended, is_fd, is_remote, is_error, dlc, data
        The output columns (``data`` is ``N × 64``; it must be zero where not written).
    big_ts_rows, big_ts_raw, big_ts_ten_us, other_types
        Scratch outputs: rows whose raw timestamp is ≥ 2**53 (not exact in float64; the caller
        converts them exactly) with their raw value and 10 µs flag, and the object types that
        are not frames (counted by the caller).
    stats
        int64 counters, indexed by the ``ST_*`` constants (added to).

    Returns
    -------
    status, consumed, row, n_big, n_other
        ``consumed`` [bytes] is where the unparsed tail starts; ``row`` the next free row.

    Notes
    -----
    A corrupt object size never loses the rest of the stream: a frame declaring more than
    :data:`MAX_FRAME_OBJECT` bytes is read from its fixed part and parsing goes on right
    after it; any other object declaring more than :data:`MAX_OBJECT` bytes is skipped
    by 4 bytes; and a skipped object whose declared end is not followed by the next object
    is searched again from just inside itself (the frames it seemed to cover are found). All
    three are counted in ``ST_OVERSIZED``, the bytes passed over in ``ST_SKIPPED_BYTES``.
    """
    n = buf.size
    cap = timestamp.size
    pos = 0
    n_big = 0
    n_other = 0
    last_skip = np.int64(-1)  # start of the last object skipped by its declared size
    last_kind = 0             # how it was counted: 1 overload, 2 other type, 3 unknown header
    while True:
        consumed = pos
        # python-can: data.index(b"LOBJ", pos, pos + 8) -- padding is at most 4 bytes.
        found = -1
        for k in range(pos, min(pos + 5, n - 3)):
            if _is_lobj(buf, k):
                found = k
                break
        if found < 0:
            if pos + 8 > n:
                return DONE, consumed, row, n_big, n_other
            # Corruption: search forward for the next object, keeping a possible split b"LOBJ".
            stats[ST_RESYNCS] += 1
            base = pos      # skipped bytes are counted from here
            k0 = pos + 1    # the search starts here
            if last_skip >= 0:
                # The skipped object's size was wrong: un-count it, search inside it.
                stats[ST_OVERSIZED] += 1
                if last_kind == 1:
                    stats[ST_OVERLOAD] -= 1
                elif last_kind == 2:
                    stats[ST_OTHER] -= 1
                    n_other -= 1
                else:
                    stats[ST_UNKNOWN_HEADER] -= 1
                base = last_skip
                k0 = last_skip + 4
                last_skip = -1
            k = k0
            while k < n - 3 and not _is_lobj(buf, k):
                k += 1
            stats[ST_SKIPPED_BYTES] += k - base
            pos = k
            continue
        last_skip = -1
        pos = found
        if pos + 16 > n:
            return DONE, pos, row, n_big, n_other
        header_size = _u16(buf, pos + 4)
        header_version = _u16(buf, pos + 6)
        obj_size = _u32(buf, pos + 8)
        obj_type = _u32(buf, pos + 12)
        if obj_size < 16:
            stats[ST_BAD_SIZE] += 1
            pos += 4
            continue
        is_frame = (obj_type == CAN_MESSAGE or obj_type == CAN_MESSAGE2
                    or obj_type == CAN_FD_MESSAGE or obj_type == CAN_FD_MESSAGE_64
                    or obj_type == CAN_ERROR_EXT or obj_type == CAN_ERROR
                    or obj_type == CAN_FD_ERROR_64)
        oversized = obj_size > (MAX_FRAME_OBJECT if is_frame else MAX_OBJECT)
        if oversized and not is_frame:
            stats[ST_OVERSIZED] += 1
            pos += 4
            continue
        next_pos = pos + np.int64(obj_size)
        if next_pos > n and not oversized:
            return DONE, pos, row, n_big, n_other
        if header_version == 1:
            body = pos + 32
        elif header_version == 2:
            body = pos + 40
        else:
            if oversized:  # an unknown header on a frame type with a corrupt size
                stats[ST_OVERSIZED] += 1
                pos += 4
                continue
            stats[ST_UNKNOWN_HEADER] += 1
            last_skip = pos
            last_kind = 3
            pos = next_pos
            continue
        if body > n:
            return DONE, pos, row, n_big, n_other
        flags = _u32(buf, pos + 16)
        raw_ts = _u64(buf, pos + 24)

        if obj_type == CAN_MESSAGE or obj_type == CAN_MESSAGE2:
            need = 16
        elif obj_type == CAN_FD_MESSAGE:
            need = 84
        elif obj_type == CAN_FD_MESSAGE_64:
            need = 40
        elif obj_type == CAN_ERROR_EXT:
            need = 32
        elif obj_type == CAN_ERROR:
            need = 2
        elif obj_type == CAN_FD_ERROR_64:
            need = 44
        else:
            if obj_type == CAN_OVERLOAD:
                stats[ST_OVERLOAD] += 1
                last_kind = 1
            else:
                stats[ST_OTHER] += 1
                other_types[n_other] = obj_type
                n_other += 1
                last_kind = 2
            last_skip = pos
            pos = next_pos
            continue
        if oversized:
            # A frame's fixed part (and its data) is all we trust: read it, go on right after.
            stats[ST_OVERSIZED] += 1
            extra = 0
            if obj_type == CAN_FD_MESSAGE_64 or obj_type == CAN_FD_ERROR_64:
                if body + 3 > n:
                    return DONE, pos, row, n_big, n_other
                extra = min(np.int64(buf[body + 2]), 64)
            next_pos = body + need + extra
            obj_size = np.uint32(next_pos - pos)
            if next_pos > n:
                return DONE, pos, row, n_big, n_other
        if body + need > n:
            # python-can: struct.error -> the object is kept as tail for the next container.
            return DONE, pos, row, n_big, n_other
        if row >= cap:
            return NEED_ROOM, pos, row, n_big, n_other

        if raw_ts >= np.uint64(9007199254740992):
            big_ts_rows[n_big] = row
            big_ts_raw[n_big] = raw_ts
            big_ts_ten_us[n_big] = flags == 1
            n_big += 1
        if flags == 1:
            timestamp[row] = np.float64(raw_ts) / 1e5 + start_timestamp
        else:
            timestamp[row] = np.float64(raw_ts) / 1e9 + start_timestamp

        if obj_type == CAN_MESSAGE or obj_type == CAN_MESSAGE2:
            can_id = _u32(buf, body + 4)
            length = np.int64(buf[body + 3])
            if length > 8:
                stats[ST_DLC_OVER_8] += 1
                length = 8
            channel[row] = np.int32(_u16(buf, body)) - 1
            arbitration_id[row] = can_id & np.uint32(0x1FFFFFFF)
            is_extended[row] = (can_id & np.uint32(0x80000000)) != 0
            is_remote[row] = (buf[body + 2] & 0x80) != 0
            is_fd[row] = False
            is_error[row] = False
            dlc[row] = length
            if is_remote[row]:  # python-can: a remote frame carries no data
                length = 0
            for j in range(length):
                data[row, j] = buf[body + 8 + j]
            stats[ST_CAN] += 1
        elif obj_type == CAN_FD_MESSAGE:
            can_id = _u32(buf, body + 4)
            fd_flags = buf[body + 13]
            valid = np.int64(buf[body + 14])
            if valid > 64:
                stats[ST_FD_OVER_64] += 1
                valid = 64
            channel[row] = np.int32(_u16(buf, body)) - 1
            arbitration_id[row] = can_id & np.uint32(0x1FFFFFFF)
            is_extended[row] = (can_id & np.uint32(0x80000000)) != 0
            is_remote[row] = (buf[body + 2] & 0x80) != 0
            is_fd[row] = (fd_flags & 0x1) != 0
            is_error[row] = False
            dlc[row] = _fd_len(buf[body + 3])
            if is_remote[row]:
                valid = 0
            for j in range(valid):
                data[row, j] = buf[body + 20 + j]
            stats[ST_CAN_FD] += 1
        elif obj_type == CAN_FD_MESSAGE_64:
            can_id = _u32(buf, body + 4)
            fd_flags = _u32(buf, body + 12)
            valid = np.int64(buf[body + 2])
            ext_data_offset = np.int64(buf[body + 35])
            end = ext_data_offset if ext_data_offset else np.int64(obj_size)
            field = min(valid, end - np.int64(header_size) - 40)
            field = min(field, n - (body + 40))
            if valid > 64:
                stats[ST_FD_OVER_64] += 1
                field = min(field, 64)
            channel[row] = np.int32(buf[body]) - 1
            arbitration_id[row] = can_id & np.uint32(0x1FFFFFFF)
            is_extended[row] = (can_id & np.uint32(0x80000000)) != 0
            is_remote[row] = (fd_flags & np.uint32(0x0010)) != 0
            is_fd[row] = (fd_flags & np.uint32(0x1000)) != 0
            is_error[row] = False
            dlc[row] = _fd_len(buf[body + 1])
            if is_remote[row]:
                field = 0
            for j in range(field):
                data[row, j] = buf[body + 40 + j]
            stats[ST_CAN_FD64] += 1
        elif obj_type == CAN_ERROR_EXT:
            can_id = _u32(buf, body + 16)
            length = np.int64(buf[body + 10])
            if length > 8:
                stats[ST_DLC_OVER_8] += 1
                length = 8
            channel[row] = np.int32(_u16(buf, body)) - 1
            arbitration_id[row] = can_id & np.uint32(0x1FFFFFFF)
            is_extended[row] = (can_id & np.uint32(0x80000000)) != 0
            is_remote[row] = False
            is_fd[row] = False
            is_error[row] = True
            dlc[row] = length
            for j in range(length):
                data[row, j] = buf[body + 24 + j]
            stats[ST_ERROR_EXT] += 1
        elif obj_type == CAN_ERROR:
            channel[row] = np.int32(_u16(buf, body)) - 1
            arbitration_id[row] = 0
            is_extended[row] = False
            is_remote[row] = False
            is_fd[row] = False
            is_error[row] = True
            dlc[row] = 0
            stats[ST_ERROR] += 1
        else:  # CAN_FD_ERROR_64
            can_id = _u32(buf, body + 12)
            valid = np.int64(buf[body + 2])
            if valid > 64:
                valid = 64
            valid = min(valid, next_pos - (body + 44))
            channel[row] = np.int32(buf[body]) - 1
            arbitration_id[row] = can_id & np.uint32(0x1FFFFFFF)
            is_extended[row] = (can_id & np.uint32(0x80000000)) != 0
            is_remote[row] = False
            is_fd[row] = False
            is_error[row] = True
            dlc[row] = _fd_len(buf[body + 1])
            for j in range(valid):
                data[row, j] = buf[body + 44 + j]
            stats[ST_FD_ERROR64] += 1
        row += 1
        pos = next_pos
