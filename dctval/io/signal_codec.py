"""Vectorised extraction of one DBC signal from a byte matrix, bit-exact with cantools.

The functions here take the payloads of many frames of one message as an ``N × W`` uint8
matrix and return every frame's value of one signal at once, using only numpy shifts and
masks (the approach of asammdf's ``extract_bus_logging``). They reproduce cantools'
``Message.decode(data, decode_choices=False, scaling=True)`` exactly:

* bit numbering: Intel (``little_endian``) signals start at their least significant bit,
  counted LSB-first through the bytes; Motorola (``big_endian``) signals start at their most
  significant bit in DBC "sawtooth" numbering, which :func:`network_start_bit` turns into the
  MSB-first position that cantools' bitstruct codec uses;
* signed integers are two's complement of the signal's own length;
* IEEE float32/float64 signals reinterpret the raw bits (float32 through float32);
* scaling follows the arithmetic of cantools' conversion classes: an identity conversion keeps
  the raw value, an integral scale and offset stay exact integers, anything else is
  ``raw * scale + offset`` in float64 with the same operand types and order as Python.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

_U64_MAX = (1 << 64) - 1
_I64_MIN = -(1 << 63)
_I64_MAX = (1 << 63) - 1


def network_start_bit(start: int, byte_order: str) -> int:
    """Position of a signal's first bit in cantools' sequential numbering.

    Parameters
    ----------
    start
        DBC start bit [bit]: the LSB for Intel, the MSB (sawtooth numbering) for Motorola.
    byte_order
        ``"little_endian"`` or ``"big_endian"``.

    Returns
    -------
    int
        For Intel the start bit itself (LSB-first numbering); for Motorola the MSB's position
        counted MSB-first from byte 0 (``8·(start // 8) + 7 − start % 8``).
    """
    if byte_order == "big_endian":
        return 8 * (start // 8) + (7 - start % 8)
    return start


@dataclass(frozen=True)
class BitLayout:
    """Where a signal's bits lie in the payload.

    Attributes
    ----------
    start
        DBC start bit [bit].
    length
        Number of bits, 1…64.
    byte_order
        ``"little_endian"`` (Intel) or ``"big_endian"`` (Motorola).
    """

    start: int
    length: int
    byte_order: str

    def bits(self) -> list[tuple[int, int, int, int]]:
        """The signal's bits as pieces of single bytes.

        Returns a list of ``(byte_index, lo, n, shift)`` tuples: ``n`` bits of byte
        ``byte_index`` starting at its bit ``lo`` (LSB = 0) form bits ``shift … shift+n−1`` of
        the raw value.
        """
        return list(_pieces(self))

    @property
    def byte_span(self) -> tuple[int, int]:
        """First and last payload byte the signal touches."""
        used = [p[0] for p in _pieces(self)]
        return min(used), max(used)

    def _pieces(self) -> tuple[tuple[int, int, int, int], ...]:
        pieces = []
        if self.byte_order == "little_endian":
            pos, end = self.start, self.start + self.length
            while pos < end:
                byte, lo = divmod(pos, 8)
                n = min(8 - lo, end - pos)
                pieces.append((byte, lo, n, pos - self.start))
                pos += n
        else:
            first = network_start_bit(self.start, self.byte_order)
            pos, end = first, first + self.length
            while pos < end:
                byte, k = divmod(pos, 8)  # k: MSB-first index inside the byte
                n = min(8 - k, end - pos)
                lo = 8 - k - n  # LSB-numbered lowest bit of this piece
                # the piece's last network bit pos+n-1 is value bit length-1-(pos+n-1-first)
                shift = self.length - (pos + n - first)
                pieces.append((byte, lo, n, shift))
                pos += n
        return tuple(pieces)

    def window_start(self, width: int = 64) -> int | None:
        """First byte of an 8-byte window that holds the whole signal; ``None`` for 9 bytes."""
        b0, b1 = self.byte_span
        if b1 - b0 >= 8 or width < 8:
            return None
        aligned = 8 * (b0 // 8)
        if b1 < aligned + 8 and aligned + 8 <= width:
            return aligned  # an aligned window is a free view of the payload matrix
        return max(0, min(b0, width - 8))

    @property
    def end_byte(self) -> int:
        """Number of payload bytes a frame needs to hold the whole signal [bytes]."""
        return max(p[0] for p in _pieces(self)) + 1

    @property
    def sequential_end(self) -> int:
        """One past the last bit in cantools' sequential numbering (its truncation test)."""
        return network_start_bit(self.start, self.byte_order) + self.length


@functools.lru_cache(maxsize=4096)
def _pieces(layout: BitLayout) -> tuple[tuple[int, int, int, int], ...]:
    """:meth:`BitLayout.bits`, computed once per layout (every chunk of a stream asks again)."""
    return layout._pieces()


def window_words(data: np.ndarray, w0: int) -> np.ndarray:
    """Bytes ``w0 … w0+7`` of every row of ``data`` as one little-endian uint64 per row."""
    n_rows = data.shape[0]
    if w0 % 8 == 0 and data.flags.c_contiguous and data.shape[1] % 8 == 0:
        return data.view("<u8")[:, w0 // 8]  # a strided view, no copy
    return np.ascontiguousarray(data[:, w0:w0 + 8]).view("<u8").reshape(n_rows)


def extract_from_window(window: np.ndarray, layout: BitLayout, w0: int,
                        swapped: np.ndarray | None = None) -> np.ndarray:
    """Unsigned raw bit field from 8-byte windows (see :func:`window_words`).

    Parameters
    ----------
    window
        uint64 per row: payload bytes ``w0 … w0+7`` read little-endian.
    layout
        Where the signal lies; it must lie inside the window.
    w0
        The window's first byte.
    swapped
        ``window.byteswap()`` when already computed (Motorola signals read it).

    Returns
    -------
    ndarray
        uint64 raw values.
    """
    if layout.byte_order == "little_endian":
        shift = layout.start - 8 * w0
        source = window
    else:
        source = window.byteswap() if swapped is None else swapped
        first = network_start_bit(layout.start, layout.byte_order) - 8 * w0
        shift = 64 - first - layout.length
    raw = np.right_shift(source, np.uint64(shift)) if shift else source.copy()
    if layout.length < 64:
        np.bitwise_and(raw, np.uint64((1 << layout.length) - 1), out=raw)
    return raw


def extract_bytewise(data: np.ndarray, layout: BitLayout) -> np.ndarray:
    """Unsigned raw bit field assembled byte by byte (any span, e.g. 64 bits over 9 bytes)."""
    raw = np.zeros(data.shape[0], np.uint64)
    for byte, lo, n, shift in _pieces(layout):
        part = (data[:, byte] >> np.uint8(lo)) & np.uint8((1 << n) - 1)
        raw |= part.astype(np.uint64) << np.uint64(shift)
    return raw


def raw_to_number(raw: np.ndarray, length: int, is_signed: bool, is_float: bool) -> np.ndarray:
    """Interpret raw bit fields as the signal's number type.

    Parameters
    ----------
    raw
        uint64 raw values from :func:`extract_from_window` or :func:`extract_bytewise`.
    length
        Signal length [bit].
    is_signed
        Two's complement integer.
    is_float
        IEEE 754 float (16, 32 or 64 bits); overrides ``is_signed``.

    Returns
    -------
    ndarray
        float64 for floats (float32 values converted exactly), int64 for signed integers,
        uint64 for unsigned integers.
    """
    if is_float:
        if length == 64:
            return raw.view(np.float64).copy()
        with np.errstate(invalid="ignore"):  # signalling NaNs become quiet NaNs
            if length == 32:
                return raw.astype(np.uint32).view(np.float32).astype(np.float64)
            if length == 16:
                return raw.astype(np.uint16).view(np.float16).astype(np.float64)
        raise ValueError(f"float signal of {length} bits")
    if not is_signed:
        return raw
    if length == 64:
        return raw.view(np.int64).copy()
    up = np.uint64(64 - length)
    return (raw << up).view(np.int64) >> np.int64(64 - length)


def value_bounds(conversion: object, length: int, is_signed: bool
                 ) -> tuple[float, float] | None:
    """Smallest and largest physical value an integer signal can decode to; ``None`` for floats.
    """
    if conversion.is_float:
        return None
    lo, hi = _int_range(length, is_signed)
    ends = (lo * conversion.scale + conversion.offset, hi * conversion.scale + conversion.offset)
    return min(ends), max(ends)


def _int_range(length: int, is_signed: bool) -> tuple[int, int]:
    if is_signed:
        return -(1 << (length - 1)), (1 << (length - 1)) - 1
    return 0, (1 << length) - 1


def _exact_int_affine(number: np.ndarray, scale: int, offset: int, lo: int, hi: int
                      ) -> np.ndarray:
    """``number * scale + offset`` exactly, in int64 when it fits, else Python ints."""
    ends = (lo * scale + offset, hi * scale + offset)
    if min(ends) >= _I64_MIN and max(ends) <= _I64_MAX and max(abs(lo), abs(hi)) <= _I64_MAX:
        value = number.astype(np.int64)
        if scale != 1:
            value = value * np.int64(scale)
        if offset != 0:
            value = value + np.int64(offset)
        return value
    if min(ends) >= 0 and max(ends) <= _U64_MAX and scale >= 0 and offset >= 0 and lo >= 0:
        value = number.astype(np.uint64)
        if scale != 1:
            value = value * np.uint64(scale)
        if offset != 0:
            value = value + np.uint64(offset)
        return value
    obj = number.astype(object)
    return obj * scale + offset


def scale_values(number: np.ndarray, conversion: object, length: int, is_signed: bool
                 ) -> np.ndarray:
    """Physical values of a signal: cantools' ``raw_to_scaled`` applied to every element.

    Parameters
    ----------
    number
        Output of :func:`raw_to_number`.
    conversion
        The cantools signal's ``conversion`` object (``scale``, ``offset``, ``is_float``).
    length, is_signed
        Signal length [bit] and signedness, to bound integer results.

    Returns
    -------
    ndarray
        Values in the DBC unit: integer dtype where cantools returns ints, float64 otherwise.
    """
    scale = conversion.scale
    offset = conversion.offset
    is_float = bool(conversion.is_float)
    if scale == 1 and offset == 0:  # cantools IdentityConversion: the raw value as it is
        return number
    if is_float:
        values = number * float(scale)
        values += float(offset)
        return values
    lo, hi = _int_range(length, is_signed)
    int_scale = isinstance(scale, int) or float(scale).is_integer()
    int_offset = isinstance(offset, int) or float(offset).is_integer()
    if int_scale and int_offset:  # cantools LinearIntegerConversion: exact ints
        return _exact_int_affine(number, int(scale), int(offset), lo, hi)
    if isinstance(scale, int):
        # Python evaluates int * int exactly, then adds the float offset
        product = _exact_int_affine(number, scale, 0, lo, hi)
        return product.astype(np.float64) + float(offset)
    # float scale: Python converts the int raw value to the nearest float, as numpy does
    if number.dtype == np.uint64 and length < 64:
        number = number.view(np.int64)  # same values (< 2**63); int64 converts faster
    values = number.astype(np.float64)
    values *= float(scale)
    values += float(offset)
    return values


def mux_keys(values: np.ndarray) -> np.ndarray:
    """Multiplexer ids from a multiplexer's physical values, as cantools' ``int(value)``.

    Returns int64 (truncation toward zero); values that are not finite give -1.
    """
    if values.dtype.kind in "iu":
        return values.astype(np.int64)
    if values.dtype == object:
        return np.array([int(v) if -(2**63) <= int(v) < 2**63 else -1 for v in values],
                        dtype=np.int64)
    finite = np.isfinite(values)
    out = np.full(values.shape, -1, np.int64)
    out[finite] = np.trunc(values[finite]).astype(np.int64)
    return out
