"""The ``.npz`` container of a saved result, written whole and read as possibly hostile.

A result file is a zip archive of ``.npy`` members, as :func:`numpy.savez_compressed` writes
(``numpy.load`` reads it). :func:`write_npz` adds one member, ``checksums.npy``: a JSON text
``{"sha256": {"<member>.npy": "<hex digest of its bytes>", ...}}`` over every other member,
and writes the archive atomically (:func:`snaketutor._files.atomic_write`), with fixed
timestamps so that the same arrays give the same bytes.

:func:`read_npz` trusts nothing in the file. Before anything is inflated it checks that the
file is a regular file of bounded size, that the archive's directory is small (at most
:data:`MAX_MEMBERS` entries, :data:`MAX_DIRECTORY_BYTES`), that every member has an expected
name, appears once, is not encrypted, is stored or deflated, and that the declared inflated
sizes add up to at most ``max_bytes``. It inflates each member up to its declared size only
(the zip's CRC-32 is checked), verifies the checksums when the member is there, and parses
each ``.npy`` header (at most :data:`MAX_HEADER_BYTES`, plain numbers or text only, no
objects) and requires its data to have exactly the length the header promises before an
array is made (a view of the bytes: nothing is allocated from a header's word). Every failure
is a ``ValueError`` saying what is wrong.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import re
import struct
import zipfile
import zlib

import numpy as np

from ._files import atomic_write, open_regular, parse_json

__all__ = ["write_npz", "read_npz", "CHECKSUMS", "MAX_MEMBERS", "MAX_DIRECTORY_BYTES",
           "MAX_HEADER_BYTES", "MAX_JSON_DEPTH"]

CHECKSUMS = "checksums.npy"
"""The member holding the SHA-256 of every other member."""

MAX_MEMBERS = 64
"""Entries an archive's directory may have (a result has at most 18)."""

MAX_DIRECTORY_BYTES = 1 << 20
"""[bytes] The largest central directory read (a result's is about 2 KiB)."""

MAX_HEADER_BYTES = 10_000
"""[bytes] The largest ``.npy`` header parsed (numpy's own default bound)."""

MAX_JSON_DEPTH = 32
"""The deepest nesting of the JSON texts in a result (its meta: about 5)."""

class _Refusal(ValueError):
    """A check of this module failed (its message says which)."""


_DATE = (1980, 1, 1, 0, 0, 0)       # the zip format's epoch: the same arrays, the same bytes
_HEX = re.compile(r"[0-9a-f]{64}")


def _npy_bytes(array) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asanyarray(array), allow_pickle=False)
    return buf.getvalue()


def write_npz(path, arrays: dict, *, max_bytes: int) -> None:
    """Write ``arrays`` (name -> array; plain numbers or text) as an ``.npz`` file with a
    checksum member, atomically.

    Raises
    ------
    ValueError
        When the members would hold more than ``max_bytes`` bytes (nothing is written).
    """
    members = {f"{name}.npy": _npy_bytes(value) for name, value in arrays.items()}
    digests = {name: hashlib.sha256(data).hexdigest() for name, data in members.items()}
    members[CHECKSUMS] = _npy_bytes(np.array(json.dumps({"sha256": digests}, sort_keys=True)))
    total = sum(len(data) for data in members.values())
    if total > max_bytes:
        raise ValueError(f"the result needs {total} bytes, more than max_bytes = {max_bytes} "
                         "(give a larger max_bytes to save it, and the same to load it)")
    with atomic_write(path, "wb") as fh, \
            zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED, allowZip64=True) as zf:
        for name, data in members.items():
            info = zipfile.ZipInfo(name, date_time=_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, data)


def read_npz(path, *, names, max_bytes: int) -> tuple[dict, bool]:
    """The arrays of an ``.npz`` file, read with every check of this module.

    Parameters
    ----------
    path : str or os.PathLike
    names : collection of str
        The member names (without ``.npy``) the file may hold; any other is refused.
    max_bytes : int
        The most the members may hold in all, inflated.

    Returns
    -------
    (dict, bool)
        Name -> array (read-only views of the file's bytes), and whether the checksums were
        there and verified.

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        Anything else, saying what is wrong (without the file's name).
    """
    fh, size = open_regular(path, max_bytes=max_bytes + MAX_DIRECTORY_BYTES + (1 << 16))
    try:
        with fh:
            raw = _read_members(fh, size, {f"{n}.npy" for n in names}, max_bytes)
    except _Refusal:
        raise
    except (zipfile.BadZipFile, ValueError, zlib.error, EOFError, struct.error) as exc:
        raise ValueError(f"it is not an intact zip archive ({_first_line(exc)})") from None
    except (NotImplementedError, RuntimeError) as exc:   # compression or encryption zipfile lacks
        raise ValueError(f"it cannot be read as a result file ({_first_line(exc)})") from None
    except UnicodeDecodeError:
        raise ValueError("its archive holds a member name that is not text") from None
    except OSError as exc:           # a seek outside the file, from a damaged directory
        raise ValueError(f"it is not an intact zip archive, or cannot be read "
                         f"({exc.strerror or _first_line(exc)})") from None
    verified = CHECKSUMS in raw
    if verified:
        _verify(raw)
    arrays = {}
    for name, data in raw.items():
        if name != CHECKSUMS:
            try:
                arrays[name[:-4]] = _parse_npy(data)
            except (ValueError, TypeError, SyntaxError, RecursionError, OverflowError,
                    MemoryError, KeyError) as exc:
                raise ValueError(f"its member {name} is not a valid .npy array "
                                 f"({_first_line(exc)})") from None
    return arrays, verified


def text_of(array: np.ndarray, what: str) -> str:
    """The string held by a 0-d text array (a result's meta), or a ValueError."""
    if array.dtype.kind != "U" or array.shape != ():
        raise ValueError(f"its {what} must be one text, got an array of dtype {array.dtype} "
                         f"and shape {array.shape}")
    return str(array[()])


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return (text.splitlines()[0][:160] if text else type(exc).__name__)


def _directory(fh, size: int) -> None:
    """Refuse an archive whose end record announces too many entries or too large a central
    directory, before zipfile reads it."""
    tail_start = max(0, size - (22 + 0xFFFF))
    fh.seek(tail_start)
    tail = fh.read()
    pos = tail.rfind(b"PK\x05\x06")
    if pos < 0 or len(tail) - pos < 22:
        raise _Refusal("it is not a zip archive (no end-of-archive record)")
    _, _, _, _, entries, cd_size, cd_offset, _ = struct.unpack("<4s4H2LH", tail[pos:pos + 22])
    if 0xFFFF in (entries,) or 0xFFFFFFFF in (cd_size, cd_offset):      # zip64
        loc = tail_start + pos - 20
        if loc < 0:
            raise _Refusal("it is not an intact zip archive (a zip64 record is missing)")
        fh.seek(loc)
        sig, _, record, _ = struct.unpack("<4sLQL", fh.read(20))
        if sig != b"PK\x06\x07" or record > size - 56:
            raise _Refusal("it is not an intact zip archive (a zip64 record is missing)")
        fh.seek(record)
        fields = struct.unpack("<4sQ2H2L4Q", fh.read(56))
        if fields[0] != b"PK\x06\x06":
            raise _Refusal("it is not an intact zip archive (a zip64 record is damaged)")
        entries, cd_size = fields[7], fields[8]
    if entries > MAX_MEMBERS:
        raise _Refusal(f"its archive has {entries} entries, more than the {MAX_MEMBERS} a "
                         "result file may have")
    if cd_size > MAX_DIRECTORY_BYTES:
        raise _Refusal(f"its archive's directory has {cd_size} bytes, more than the "
                         f"{MAX_DIRECTORY_BYTES} a result file may have")
    fh.seek(0)


def _read_members(fh, size: int, allowed: set, max_bytes: int) -> dict:
    _directory(fh, size)
    with zipfile.ZipFile(fh) as zf:
        infos = zf.infolist()
        if len(infos) > MAX_MEMBERS:
            raise _Refusal(f"its archive has {len(infos)} entries, more than the "
                             f"{MAX_MEMBERS} a result file may have")
        seen, total = set(), 0
        for info in infos:
            name = info.filename
            if name in seen:
                raise _Refusal(f"its archive holds the member {name!r} twice")
            seen.add(name)
            if name not in allowed and name != CHECKSUMS:
                raise _Refusal(f"its archive holds the member {name[:80]!r}, which is not "
                                 "one a result file has")
            if info.flag_bits & 0x1:
                raise _Refusal(f"its member {name} is encrypted")
            if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                raise _Refusal(f"its member {name} is compressed with method "
                                 f"{info.compress_type} (a result file uses deflate or none)")
            if info.compress_type == zipfile.ZIP_STORED and info.compress_size != info.file_size:
                raise _Refusal(f"its member {name} is stored with {info.compress_size} bytes "
                                 f"but declares {info.file_size}")
            total += info.file_size
            if info.file_size > max_bytes or total > max_bytes:
                raise _Refusal(f"its members declare {total} bytes when inflated, more than "
                                 f"max_bytes = {max_bytes} (a zip bomb, or a result larger "
                                 "than this reader is allowed: give a larger max_bytes)")
        raw = {}
        for info in infos:
            with zf.open(info) as member:
                data = member.read(info.file_size)
                if len(data) != info.file_size or member.read(1):
                    raise _Refusal(f"its member {info.filename} does not hold the "
                                     f"{info.file_size} bytes it declares")
            raw[info.filename] = data
    return raw


def _verify(raw: dict) -> None:
    """Check every member against ``checksums.npy``: the same members, the same digests."""
    try:
        text = text_of(_parse_npy(raw[CHECKSUMS]), "checksums")
        record = parse_json(text, max_depth=MAX_JSON_DEPTH)
    except (ValueError, TypeError, SyntaxError, RecursionError) as exc:
        raise _Refusal(f"its checksums cannot be read ({_first_line(exc)})") from None
    digests = record.get("sha256") if isinstance(record, dict) else None
    if not isinstance(digests, dict) or not all(
            isinstance(v, str) and _HEX.fullmatch(v) for v in digests.values()):
        raise _Refusal("its checksums must be {\"sha256\": {member: hex digest}}")
    members = set(raw) - {CHECKSUMS}
    if set(digests) != members:
        missing = sorted(members - set(digests)) or sorted(set(digests) - members)
        raise _Refusal(f"its checksums and its members disagree (on {', '.join(missing)})")
    for name in sorted(members):
        if hashlib.sha256(raw[name]).hexdigest() != digests[name]:
            raise _Refusal(f"its member {name} does not match its SHA-256 checksum: the file "
                             "is damaged or was changed after it was saved")


def _parse_npy(data: bytes) -> np.ndarray:
    """An array viewing ``data`` (a ``.npy`` file's bytes), after its header's checks."""
    fp = io.BytesIO(data)
    version = np.lib.format.read_magic(fp)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(
            fp, max_header_size=MAX_HEADER_BYTES)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(
            fp, max_header_size=MAX_HEADER_BYTES)
    else:
        raise _Refusal(f".npy version {version} is not one numpy writes for plain arrays")
    if dtype.hasobject or dtype.fields is not None or dtype.subdtype is not None \
            or dtype.kind not in "biufcSU" or dtype.itemsize == 0:
        raise _Refusal(f"dtype {dtype} is not plain numbers or text")
    if len(shape) > 8 or any(d < 0 for d in shape):
        raise _Refusal(f"shape {shape} is not one of a result's arrays")
    count = math.prod(shape)
    offset = fp.tell()
    need = count * dtype.itemsize
    if len(data) - offset != need:
        raise _Refusal(f"its header promises {need} bytes of data for shape {shape} and "
                         f"dtype {dtype}, the member holds {len(data) - offset}")
    flat = np.frombuffer(data, dtype=dtype, count=count, offset=offset)
    return flat.reshape(shape[::-1]).T if fortran else flat.reshape(shape)
