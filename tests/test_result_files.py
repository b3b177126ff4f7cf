"""Result files cannot be half-written or misread.

``SimulationResult.save`` writes a whole file or none (a temporary file, synced, renamed);
``SimulationResult.load`` refuses every damaged or hostile file of a seeded corpus with a
ValueError that names the file, within a time and a memory bound: truncations, flipped bytes
in the headers and the data, lying zip and ``.npy`` headers, zip bombs, deep nesting, wrong
types, NaN, 2.7 iterations, and files that are not regular files at all.

The hostile files are built here from the documented layout (a zip of ``.npy`` members with
``checksums.npy`` holding ``{"sha256": {member: hex digest}}``), independently of the package's
writer, so that each reaches the check it is meant for.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import signal
import socket
import struct
import threading
import time
import tracemalloc
import zipfile
import zlib

import numpy as np
import pytest

from snaketutor._files import FileBatch, atomic_write, interrupts_deferred, unwritable_reason
from snaketutor.mpc import ShapeMPC
from snaketutor.paths import Sinusoid
from snaketutor.results import SimulationResult
from snaketutor.simulation import simulate

#: [s] a refusal takes milliseconds; this bound only catches a hang or a 2 GB inflation, on a
#: loaded 2-core machine
TIME_LIMIT = 2.0
#: [bytes] the most Python may allocate while refusing a file (tracemalloc's peak)
MEMORY_LIMIT = 32 << 20

RNG = np.random.default_rng(21)            # the corpus is drawn once, from this seed


# ------------------------------------------------------------------ the good file and tools

@pytest.fixture(scope="module")
def result():
    """A short run with a Kalman filter (finite covariances) and noisy positions."""
    return simulate(ShapeMPC(Sinusoid(), horizon=0.3), duration=0.5, estimate="kalman",
                    measurement_noise=0.01)


@pytest.fixture(scope="module")
def good(result, tmp_path_factory) -> bytes:
    path = tmp_path_factory.mktemp("good") / "run.npz"
    result.save(path)
    return path.read_bytes()


def npy(value) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asanyarray(value), allow_pickle=False)
    return buf.getvalue()


def npy_header(descr: str, shape, *, version=(1, 0), fortran=False) -> bytes:
    """A ``.npy`` header written by hand (it may describe anything)."""
    text = repr({"descr": descr, "fortran_order": fortran, "shape": tuple(shape)})
    size = 4 if version >= (2, 0) else 2
    pad = -(8 + size + len(text) + 1) % 64
    text = text + " " * pad + "\n"
    length = struct.pack("<I" if size == 4 else "<H", len(text))
    return b"\x93NUMPY" + bytes(version) + length + text.encode("latin1")


def members_of(data: bytes) -> dict[str, bytes]:
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        return {name: zf.read(name) for name in zf.namelist()}


def pack(members: dict[str, bytes], *, checksums: bool = True,
         method: int = zipfile.ZIP_DEFLATED) -> bytes:
    """A zip of ``members``; with ``checksums`` a fresh ``checksums.npy`` over them (else any
    ``checksums.npy`` among them is kept as it is)."""
    members = dict(members)
    if checksums:
        members.pop("checksums.npy", None)
        digests = {n: hashlib.sha256(d).hexdigest() for n, d in members.items()}
        members["checksums.npy"] = npy(np.array(json.dumps({"sha256": digests})))
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", method) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def meta_of(data: bytes) -> dict:
    return json.loads(str(np.load(io.BytesIO(members_of(data)["meta.npy"]))))


def with_meta_text(data: bytes, text: str) -> bytes:
    return pack({**members_of(data), "meta.npy": npy(np.array(text))})


def with_meta(data: bytes, **changes) -> bytes:
    meta = meta_of(data)
    for key, value in changes.items():
        path = key.split("__")
        place = meta
        for part in path[:-1]:
            place = place[part]
        place[path[-1]] = value
    return with_meta_text(data, json.dumps(meta))


def with_member(data: bytes, name: str, content: bytes | None, **kwargs) -> bytes:
    members = members_of(data)
    if content is None:
        del members[name]
    else:
        members[name] = content
    return pack(members, **kwargs)


def entries(data: bytes):
    """(name, local header offset, central directory offset) of every member."""
    eocd = data.rfind(b"PK\x05\x06")
    _, _, _, _, count, size, offset, _ = struct.unpack("<4s4H2LH", data[eocd:eocd + 22])
    out, pos = [], offset
    for _ in range(count):
        name_len, extra_len, comment_len = struct.unpack("<3H", data[pos + 28:pos + 34])
        local = struct.unpack("<L", data[pos + 42:pos + 46])[0]
        out.append((data[pos + 46:pos + 46 + name_len].decode(), local, pos))
        pos += 46 + name_len + extra_len + comment_len
    return out


def patched(data: bytes, offset: int, fmt: str, value) -> bytes:
    out = bytearray(data)
    struct.pack_into(fmt, out, offset, value)
    return bytes(out)


def regions(data: bytes) -> dict[str, list[tuple[int, int]]]:
    """Byte ranges of the archive's parts: local headers, compressed data, the central
    directory and the end record."""
    out = {"local": [], "data": [], "directory": [], "end": []}
    eocd = data.rfind(b"PK\x05\x06")
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        for info in zf.infolist():
            start = info.header_offset
            name_len, extra_len = struct.unpack("<2H", data[start + 26:start + 30])
            begin = start + 30 + name_len + extra_len
            out["local"].append((start, begin))
            out["data"].append((begin, begin + info.compress_size))
        cd = struct.unpack("<L", data[eocd + 16:eocd + 20])[0]
    out["directory"].append((cd, eocd))
    out["end"].append((eocd, eocd + 22))
    return out


def bomb(size: int, name: str = "q.npy") -> bytes:
    """A true zip bomb: one member of ``size`` bytes (a ``.npy`` of zeros, correct CRC-32 and
    sizes) deflated to about a thousandth of that, built without ever holding it inflated."""
    header = npy_header("<f8", ((size - 128) // 8,))
    assert len(header) == 128
    chunk_size = 1 << 20
    deflate = zlib.compressobj(9, zlib.DEFLATED, -15)
    stream = [deflate.compress(header) + deflate.flush(zlib.Z_FULL_FLUSH)]
    crc = zlib.crc32(header)
    chunk = bytes(chunk_size)
    full, rest = divmod(size - 128, chunk_size)
    block = deflate.compress(chunk) + deflate.flush(zlib.Z_FULL_FLUSH)  # the same each time
    crc_chunk = chunk
    for _ in range(full):
        crc = zlib.crc32(crc_chunk, crc)
    stream.append(block * full)
    stream.append(deflate.compress(bytes(rest)) + deflate.flush())
    crc = zlib.crc32(bytes(rest), crc)
    body = b"".join(stream)
    raw = name.encode()
    local = struct.pack("<4s5H3L2H", b"PK\x03\x04", 20, 0, 8, 0, 0x21, crc, len(body), size,
                        len(raw), 0) + raw
    central = struct.pack("<4s6H3L5HLL", b"PK\x01\x02", 20, 20, 0, 8, 0, 0x21, crc, len(body),
                          size, len(raw), 0, 0, 0, 0, 0, 0) + raw
    end = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, 1, 1, len(central),
                      len(local) + len(body), 0)
    return local + body + central + end


def refused(path, **kwargs) -> str:
    """Load ``path``; assert a ValueError naming it, within the time and memory bounds."""
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(ValueError) as info:
            SimulationResult.load(path, **kwargs)
    finally:
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    message = str(info.value)
    assert message.startswith(f"{path}: "), message
    assert elapsed < TIME_LIMIT, (elapsed, message)
    assert peak < MEMORY_LIMIT, (peak, message)
    assert "\n" not in message
    return message


def refused_or_intact(path, result) -> None:
    """Damage to bytes nothing reads (a timestamp, an attribute) may leave a file that loads;
    then it must load as exactly what was saved."""
    try:
        back = SimulationResult.load(path)
    except ValueError as exc:
        assert str(exc).startswith(f"{path}: ")
        return
    for name in (*SimulationResult._ARRAYS, *SimulationResult._ARRAYS_2):
        np.testing.assert_array_equal(getattr(back, name), getattr(result, name))
    assert back.info == result.info and back.failures == result.failures


# ------------------------------------------------------------------ the corpus

def _lying_q(good):
    members = members_of(good)
    body = members["q.npy"][128:]
    return pack({**members, "q.npy": npy_header("<f8", (10 ** 6, 10 ** 6)) + body})


def _with_npy(descr, shape, body=b"", **kwargs):
    return lambda good: with_member(good, "q.npy", npy_header(descr, shape, **kwargs) + body)


def _replace_number(good, key, token):
    meta_text = json.dumps(meta_of(good))
    start = meta_text.index(f'"{key}": ') + len(key) + 4
    end = start
    while meta_text[end] not in ",}":
        end += 1
    return with_meta_text(good, meta_text[:start] + token + meta_text[end:])


def _nested(depth):
    value = 0
    for _ in range(depth):
        value = [value]
    return value


def _flip_in_npy_data(good, name, fraction, mask):
    members = members_of(good)
    content = bytearray(members[name])
    size, fmt = (4, "<I") if content[6] >= 2 else (2, "<H")
    start = 8 + size + struct.unpack(fmt, content[8:8 + size])[0]     # past the header
    index = start + int(fraction * (len(content) - start))
    content[min(index, len(content) - 1)] ^= mask
    return pack({**members, name: bytes(content)}, checksums=False)   # the old checksums


def _patch_entry(good, member, field_offset, fmt, value):
    (_, _, central), = [e for e in entries(good) if e[0] == member]
    return patched(good, central + field_offset, fmt, value)


def _eocd_patch(good, field_offset, fmt, value):
    return patched(good, good.rfind(b"PK\x05\x06") + field_offset, fmt, value)


def _many_members(good):
    members = members_of(good)
    members.update({f"extra{i}.npy": npy(np.zeros(1)) for i in range(80)})
    return pack(members)


def _duplicate(good):
    data = pack(members_of(good))
    buf = io.BytesIO(data)
    with pytest.warns(UserWarning, match="Duplicate name"), \
            zipfile.ZipFile(buf, "a") as zf:
        zf.writestr("t.npy", npy(np.arange(3.0)))
    return buf.getvalue()


def _iterations(values):
    return lambda good: with_member(good, "iterations.npy", npy(np.asarray(values)))


N_SAMPLES = 5                     # the fixture's run: 0.5 s at 0.1 s
CASES = [
    # lying .npy headers (valid checksums, so the header check is what refuses them)
    ("npy: shape of 596 GiB", _lying_q, "header promises"),
    ("npy: header length 65535", lambda g: with_member(
        g, "q.npy", b"\x93NUMPY\x01\x00\xff\xff" + b"{" * 200), "not a valid .npy"),
    ("npy: 20 kB header", lambda g: with_member(
        g, "q.npy", npy_header("<f8", (6, 8))[:8] + struct.pack("<H", 20_000)
        + b"{" + b" " * 19_998 + b"\n"), "not a valid .npy"),
    ("npy: object dtype", _with_npy("|O", (6, 8), bytes(48 * 8)), "not plain numbers"),
    ("npy: record dtype", _with_npy([("a", "<f8")], (6, 8)), "not plain numbers"),
    ("npy: negative shape", _with_npy("<f8", (-6, 8)), "shape"),
    ("npy: version 3.0", _with_npy("<f8", (6, 8), version=(3, 0)), "version"),
    ("npy: bad magic", lambda g: with_member(g, "q.npy", b"\x94" + members_of(g)["q.npy"][1:]),
     "not a valid .npy"),
    ("npy: short data", lambda g: with_member(g, "q.npy", members_of(g)["q.npy"][:-8]),
     "header promises"),
    ("npy: not text meta", lambda g: with_member(g, "meta.npy", npy(np.zeros(3))),
     "meta field must be one text"),
    # lying zip headers
    ("zip: declares 2.1 GB", lambda g: _patch_entry(g, "q.npy", 24, "<L", 2_100_000_000),
     "declare"),
    ("zip: declares too little", lambda g: _patch_entry(g, "q.npy", 24, "<L", 100), ""),
    ("zip: 60000 entries", lambda g: _eocd_patch(g, 10, "<H", 60000), "entries"),
    ("zip: 50 MB directory", lambda g: _eocd_patch(g, 12, "<L", 50_000_000), "directory"),
    ("zip: 80 more members", _many_members, "entries"),
    ("zip: unknown member", lambda g: with_member(g, "evil.npy", npy(np.zeros(1))),
     "not one a result file has"),
    ("zip: duplicate member", _duplicate, "twice"),
    ("zip: encrypted", lambda g: _patch_entry(g, "q.npy", 8, "<H", 1), "encrypted"),
    ("zip: bzip2", lambda g: pack(members_of(g), method=zipfile.ZIP_BZIP2), "method 12"),
    ("zip: empty file", lambda g: b"", "not a zip archive"),
    ("zip: random bytes", lambda g: RNG.bytes(4096), "not a zip archive"),
    ("zip: empty archive", lambda g: b"PK\x05\x06" + bytes(18), "no t, q"),
    ("zip: a member missing", lambda g: with_member(g, "u.npy", None), "no u"),
    # checksums
    ("sha256: no checksums in format 3", lambda g: pack(
        {k: v for k, v in members_of(g).items() if k != "checksums.npy"}, checksums=False),
     "must carry the checksums"),
    ("sha256: a member unlisted", lambda g: with_member(
        g, "checksums.npy", npy(np.array(json.dumps({"sha256": {
            k: hashlib.sha256(v).hexdigest() for k, v in members_of(g).items()
            if k not in ("checksums.npy", "u.npy")}}))), checksums=False), "disagree"),
    ("sha256: not hex", lambda g: with_member(g, "checksums.npy", npy(np.array(json.dumps(
        {"sha256": {k: "xyz" for k in members_of(g) if k != "checksums.npy"}}))),
        checksums=False), "hex digest"),
    ("sha256: nested checksums", lambda g: with_member(g, "checksums.npy", npy(np.array(
        "[" * 5000 + "]" * 5000)), checksums=False), "nested"),
    # deep nesting
    ("json: meta nested 100000 deep", lambda g: with_meta_text(
        g, "[" * 100_000 + "]" * 100_000), "nested 100000 levels"),
    ("json: info nested 40 deep", lambda g: with_meta(g, info__deep=_nested(40)), "nested"),
    ("json: objects nested 5000 deep", lambda g: with_meta_text(
        g, '{"a":' * 5000 + "0" + "}" * 5000), "nested 5000 levels"),
    # wrong types and values in meta
    ("meta: a list", lambda g: with_meta_text(g, "[1, 2]"), "must be a JSON object"),
    ("meta: not JSON", lambda g: with_meta_text(g, "{'format': 3}"), "not valid JSON"),
    ('meta: "format": true', lambda g: with_meta(g, format=True), "format must be an integer"),
    ('meta: "format": "3"', lambda g: with_meta(g, format="3"), "format must be an integer"),
    ('meta: "format": 3.0', lambda g: with_meta(g, format=3.0), "format must be an integer"),
    ('meta: "format": null', lambda g: with_meta(g, format=None), "format must be an integer"),
    ('meta: "format": 7', lambda g: with_meta(g, format=7), "written in format 7"),
    ('meta: "format": -1', lambda g: with_meta(g, format=-1), "written in format -1"),
    ("meta: NaN metric", lambda g: _replace_number(g, "avg_link_error", "NaN"), "NaN"),
    ("meta: Infinity metric", lambda g: _replace_number(g, "rms_link_error", "-Infinity"),
     "Infinity"),
    ("meta: 1e999 metric", lambda g: _replace_number(g, "wall_time", "1e999"),
     "beyond the range"),
    ("meta: 5000-digit metric", lambda g: _replace_number(g, "active_constraints", "9" * 5000),
     "not valid JSON"),
    ("meta: text metric", lambda g: with_meta(g, metrics__avg_link_error="small"),
     "must map names to numbers"),
    ("meta: boolean metric", lambda g: with_meta(g, metrics__failures=False),
     "must map names to numbers"),
    ("meta: list metric", lambda g: with_meta(g, metrics__wall_time=[1.0]),
     "must map names to numbers"),
    ("meta: metrics a list", lambda g: with_meta(g, metrics=[1, 2]),
     "'metrics' must be a JSON object"),
    ("meta: info a list", lambda g: with_meta(g, info=[1]), "'info' must be a JSON object"),
    ("meta: failure sample true", lambda g: with_meta(g, failures=[[True, "x"]]),
     "'failures' must be a list"),
    ("meta: failure sample 2.0", lambda g: with_meta(g, failures=[[2.0, "x"]]),
     "'failures' must be a list"),
    # wrong values in the arrays
    ("iterations: 2.7", _iterations([1.0, 2.7, 3.0, 1.0, 1.0]), "whole numbers, got 2.7"),
    ("iterations: nan", _iterations([1.0, np.nan, 3.0, 1.0, 1.0]), "whole numbers"),
    ("iterations: 1e300", _iterations([1.0, 1e300, 3.0, 1.0, 1.0]), "beyond 2**53"),
    ("iterations: booleans", _iterations([True] * N_SAMPLES), "must be numbers"),
    ("iterations: -5", _iterations([1, -5, 3, 1, 1]), ">= 0, or -1"),
    ("q: text", lambda g: with_member(g, "q.npy", npy(np.full((6, 8), "a"))), "must be numbers"),
    ("q: complex", lambda g: with_member(g, "q.npy", npy(np.zeros((6, 8), complex))),
     "must be numbers"),
    ("t: decreasing", lambda g: with_member(g, "t.npy", npy(np.arange(6.0)[::-1])),
     "must increase"),
]

TRUNCATIONS = [0, 1, 4, 21, 22, -1, -2, -21, -22, -23, *RNG.random(30).round(4).tolist()]

FLIPS = [(region, float(fraction), int(mask))
         for region in ("local", "data", "directory", "end")
         for fraction, mask in zip(RNG.random(10).round(4), RNG.integers(1, 256, 10),
                                   strict=True)]

CONTENT_FLIPS = [(name, float(fraction), int(mask))
                 for name in ("t.npy", "q.npy", "u.npy", "iterations.npy", "meta.npy",
                              "covariances.npy")
                 for fraction, mask in zip(RNG.random(2).round(4), RNG.integers(1, 256, 2),
                                           strict=True)]


@pytest.mark.parametrize("label, build, match", CASES, ids=[c[0] for c in CASES])
def test_a_hostile_file_is_refused_by_name(good, tmp_path, label, build, match):
    path = tmp_path / "bad.npz"
    path.write_bytes(build(good))
    assert match in refused(path), label


@pytest.mark.parametrize("where", TRUNCATIONS)
def test_a_truncated_file_is_refused(good, tmp_path, where):
    offset = where if isinstance(where, int) else int(where * len(good))
    path = tmp_path / "cut.npz"
    path.write_bytes(good[:offset])
    refused(path)


@pytest.mark.parametrize("region, fraction, mask", FLIPS)
def test_flipped_bytes_are_refused_or_read_intact(good, result, tmp_path, region, fraction,
                                                  mask):
    """Flips in the compressed data are always refused (CRC-32, or a deflate stream that
    breaks); flips in the headers are refused, or hit bytes nobody reads (a timestamp, the
    version that made the file) and the file loads exactly as it was saved."""
    spans = regions(good)[region]
    start, end = spans[int(fraction * len(spans)) % len(spans)]
    index = start + int(fraction * len(spans) * (end - start)) % (end - start)
    damaged = bytearray(good)
    damaged[index] ^= mask
    path = tmp_path / "flip.npz"
    path.write_bytes(bytes(damaged))
    if region == "data":
        refused(path)
    else:
        refused_or_intact(path, result)


@pytest.mark.parametrize("member, fraction, mask", CONTENT_FLIPS)
def test_a_changed_member_is_caught_by_its_checksum(good, tmp_path, member, fraction, mask):
    """A member's content changed and the archive rewritten whole (its CRC-32 right): only the
    SHA-256 checksum can tell, and it does."""
    path = tmp_path / "changed.npz"
    path.write_bytes(_flip_in_npy_data(good, member, fraction, mask))
    assert f"its member {member} does not match its SHA-256 checksum" in refused(path)


@pytest.fixture(scope="module")
def bomb_2gb(tmp_path_factory):
    """2.1 GB of zeros inflated, 2 MB on disk: the size that was inflated before."""
    path = tmp_path_factory.mktemp("bomb") / "bomb.npz"
    path.write_bytes(bomb(2_100_000_000))
    return path


def test_a_zip_bomb_is_refused_before_it_is_inflated(bomb_2gb, tmp_path):
    assert bomb_2gb.stat().st_size < 3_000_000
    with zipfile.ZipFile(bomb_2gb) as zf:                        # a true bomb: all consistent
        assert zf.infolist()[0].file_size == 2_100_000_000
    assert "declare 2100000000 bytes" in refused(bomb_2gb)
    small = tmp_path / "small_bomb.npz"                          # a bomb within zipfile's reach
    small.write_bytes(bomb(64 << 20))
    with zipfile.ZipFile(small) as zf, zf.open("q.npy") as member:
        assert len(member.read()) == 64 << 20                    # it does inflate, correctly
    assert "max_bytes = 1048576" in refused(small, max_bytes=1 << 20)


def test_members_are_capped_together(good, tmp_path):
    members = members_of(good)
    total = sum(len(v) for v in members.values())
    path = tmp_path / "run.npz"
    path.write_bytes(good)
    assert SimulationResult.load(path, max_bytes=total).q.shape == (6, 8)
    assert f"declare {total} bytes when inflated, more than max_bytes" in refused(
        path, max_bytes=total - 1)


# ------------------------------------------------------------------ files that are not files

def _fifo(path):
    os.mkfifo(path)


def _folder(path):
    path.mkdir()


def _link_to_dev_zero(path):
    path.symlink_to("/dev/zero")


def _link_to_folder(path):
    path.symlink_to(path.parent)


def _socket(path):
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(path))
    return sock


def _sparse_terabyte(path):
    with open(path, "wb") as fh:
        fh.truncate(1 << 40)


SPECIAL = [("FIFO", _fifo, "a FIFO"), ("folder", _folder, "a folder"),
           ("link to /dev/zero", _link_to_dev_zero, "a device"),
           ("link to a folder", _link_to_folder, "a folder"), ("socket", _socket, "a socket"),
           ("1 TiB sparse file", _sparse_terabyte, "more than")]


@pytest.mark.parametrize("label, make, match", SPECIAL, ids=[s[0] for s in SPECIAL])
def test_what_is_not_a_regular_file_is_refused_before_it_is_read(tmp_path, label, make, match):
    path = tmp_path / "run.npz"
    try:
        keep = make(path)
    except (OSError, NotImplementedError) as exc:
        pytest.skip(f"this system cannot make a {label}: {exc}")
    unblock = None
    if label == "FIFO":              # were the FIFO opened, a writer would end the wait:
        def open_for_writing():      # the time bound then fails, instead of the test hanging
            time.sleep(5 * TIME_LIMIT)
            with open(path, "wb"):
                pass
        unblock = threading.Thread(target=open_for_writing, daemon=True)
        unblock.start()
    try:
        assert match in refused(path)
    finally:
        if keep is not None:
            keep.close()


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError):
        SimulationResult.load(tmp_path / "missing.npz")
    with pytest.raises(TypeError, match="filename must be a path"):
        SimulationResult.load(3)


# ------------------------------------------------------------------ what save writes

def test_what_save_writes_numpy_reads_and_the_checksums_hold(result, good, tmp_path):
    with np.load(io.BytesIO(good), allow_pickle=False) as data:
        assert "checksums" in data.files and "meta" in data.files
        np.testing.assert_array_equal(data["q"], result.q)
    members = members_of(good)
    record = json.loads(str(np.load(io.BytesIO(members.pop("checksums.npy")))))
    assert record == {"sha256": {n: hashlib.sha256(d).hexdigest() for n, d in members.items()}}
    assert meta_of(good)["format"] == SimulationResult.FORMAT == 3
    again = result.save(tmp_path / "again.npz").read_bytes()
    assert again == good                                  # the same result, the same bytes


def test_a_metric_without_value_is_null_in_the_file_and_nan_after_loading(result, tmp_path):
    r = SimulationResult(**{**vars(result), "metrics": {**result.metrics,
                                                        "avg_solve_time": float("nan")}})
    path = r.save(tmp_path / "r.npz")
    assert meta_of(path.read_bytes())["metrics"]["avg_solve_time"] is None
    back = SimulationResult.load(path)
    assert np.isnan(back.metrics["avg_solve_time"])
    assert {k: v for k, v in back.metrics.items() if k != "avg_solve_time"} == \
        {k: v for k, v in r.metrics.items() if k != "avg_solve_time"}


@pytest.mark.parametrize("version", [0, 1, 2])
def test_files_of_the_earlier_formats_still_load(result, tmp_path, version):
    """Written as snaketutor wrote them before the checksums: np.savez_compressed, and for
    formats 0 and 1 without the four arrays of format 2 (nor, for 0, a format number)."""
    arrays = {k: getattr(result, k) for k in SimulationResult._ARRAYS}
    if version == 2:
        arrays.update({k: getattr(result, k) for k in SimulationResult._ARRAYS_2})
    meta = {"failures": result.failures, "metrics": result.metrics, "info": result.info}
    if version:
        meta["format"] = version
    path = tmp_path / f"v{version}.npz"
    np.savez_compressed(path, **arrays, meta=np.array(json.dumps(meta)))
    back = SimulationResult.load(path)
    np.testing.assert_array_equal(back.q, result.q)
    np.testing.assert_array_equal(back.iterations, result.iterations)
    if version == 2:
        np.testing.assert_array_equal(back.covariances, result.covariances)
    else:
        assert np.all(np.isnan(back.covariances))
    assert back.info == result.info


def test_save_refuses_what_load_would_refuse_and_writes_nothing(result, tmp_path):
    path = tmp_path / "r.npz"
    with pytest.raises(ValueError, match="more than max_bytes = 1000"):
        result.save(path, max_bytes=1000)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(TypeError, match="max_bytes must be an integer"):
        result.save(path, max_bytes=1e9)


# ------------------------------------------------------------------ writing whole or not at all

@pytest.mark.parametrize("error", [KeyboardInterrupt, OSError, ValueError])
def test_atomic_write_leaves_the_target_as_it_was(tmp_path, error):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(error):
        with atomic_write(target, "w") as fh:
            fh.write("new, half written")
            raise error
    assert target.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]     # no temporary left
    with atomic_write(target, "w") as fh:
        fh.write("new\n")
    assert target.read_text() == "new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_a_file_batch_writes_all_or_none(tmp_path):
    old = tmp_path / "a.txt"
    old.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with FileBatch() as batch:
            batch.stage(old).write_text("new")
            batch.stage(tmp_path / "new" / "deeper" / "b.txt").write_text("b")
            raise KeyboardInterrupt
    assert old.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["a.txt"]
    with FileBatch() as batch:
        batch.stage(old).write_text("new")
        batch.stage(tmp_path / "new" / "b.txt").write_text("b")
    assert old.read_text() == "new" and (tmp_path / "new" / "b.txt").read_text() == "b"
    assert batch.written == [old, tmp_path / "new" / "b.txt"]
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a.txt", "b.txt", "new"]


def test_ctrl_c_inside_a_deferred_block_arrives_after_it():
    before = signal.signal(signal.SIGINT, signal.default_int_handler)   # as in a terminal
    done = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with interrupts_deferred():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.01)
                done.append("the block ran to its end")
        assert done == ["the block ran to its end"]
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)


def test_unwritable_destinations_are_named(tmp_path):
    folder = tmp_path / "existing"
    folder.mkdir()
    assert unwritable_reason(folder) == f"{folder} exists and is a folder"
    assert unwritable_reason(tmp_path / "f" / "g.csv") == ""              # to be created
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert unwritable_reason(blocker / "x.csv") == f"{blocker} is not a folder"
    assert unwritable_reason(blocker, folder=True) == f"{blocker} exists and is not a folder"
    assert unwritable_reason(blocker) == ""                               # replaced whole
    assert sorted(tmp_path.iterdir()) == sorted([folder, blocker])        # nothing left behind


def test_a_table_that_fails_half_way_leaves_the_old_csv(tmp_path):
    from snaketutor.tables import write_table1_csv

    target = tmp_path / "table1.csv"
    target.write_text("old\n")
    with pytest.raises(TypeError, match="rows must be Table1Row objects"):
        write_table1_csv([object()], target)
    assert target.read_text() == "old\n" and list(tmp_path.iterdir()) == [target]


def _interrupted_anywhere(work, tries: int, seed: int):
    """Run ``work()`` ``tries`` times with Ctrl-C (SIGINT, as a terminal sends it) arriving
    after a seeded random fraction of the work's own duration (the shortest of five
    uninterrupted runs, taken 1.25 times): at every point of the work in turn, including
    between two bytecodes of the library's own bookkeeping. Returns how many runs were
    interrupted."""
    rng = np.random.default_rng(seed)
    duration = np.inf
    for _ in range(5):
        start = time.perf_counter()
        work()
        duration = min(duration, time.perf_counter() - start)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    alarm = signal.signal(signal.SIGALRM, lambda signum, frame: os.kill(os.getpid(),
                                                                         signal.SIGINT))
    interrupted = 0
    try:
        for delay in rng.uniform(0.0, 1.25 * duration, tries):
            try:
                try:
                    signal.setitimer(signal.ITIMER_REAL, float(delay) + 1e-6)
                    work()
                finally:
                    signal.setitimer(signal.ITIMER_REAL, 0.0)
                    time.sleep(0)            # a SIGINT already sent is delivered here ...
            except KeyboardInterrupt:        # ... and counted with the others
                interrupted += 1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, alarm)
        signal.signal(signal.SIGINT, before)
    return interrupted


def test_ctrl_c_at_any_moment_of_a_batch_or_a_write_leaves_no_temporary_file(tmp_path):
    """A temporary file exists from the moment it is created: a Ctrl-C between its creation
    and the batch taking note of it must not leave it behind (nor a folder the batch made)."""
    target, nested = tmp_path / "a.txt", tmp_path / "sub" / "b.txt"

    def batch():
        with FileBatch() as files:
            files.stage(target).write_text("a" * 1000)
            files.stage(nested).write_text("b" * 1000)

    def single():
        with atomic_write(target, "w") as fh:
            fh.write("c" * 1000)

    for work, seed in ((batch, 1), (single, 2)):
        interrupted = _interrupted_anywhere(work, 400, seed)
        # interrupted often (the delays are timed on the fastest of five runs: a loaded
        # machine only makes more of the 400 runs end interrupted)
        assert interrupted > 40, interrupted
        left = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")
                      if p.name.startswith(".") or (p.is_dir() and not any(p.iterdir())))
        assert left == [], left
        assert target.read_text() in ("a" * 1000, "c" * 1000)
