"""What a PLY or OFF header declares, checked before a reader believes it.

Both formats declare their element counts up front. trimesh reads an ASCII PLY or an OFF
whose body stops early as the rows that are there (10^9 vertices declared, 2 rows given: 2
vertices), and a count far beyond the limits costs a large allocation before anything else
is checked. :func:`check_declared` refuses both: counts beyond ``max_vertices`` (413) and a
body too short for its counts (422), reading the header only.
"""

from __future__ import annotations

from ..core.errors import InvalidInput, PayloadTooLarge

__all__ = ["check_declared", "FACES_PER_VERTEX"]

#: faces a mesh may declare per allowed vertex (a triangulated sheet has about 2)
FACES_PER_VERTEX = 4
_PLY_SIZES = {"char": 1, "uchar": 1, "int8": 1, "uint8": 1, "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
              "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4, "double": 8, "float64": 8}
_HEADER_MAX = 64 * 1024  # where a PLY's end_header is looked for


def check_declared(data: bytes, fmt: str, source: str, max_vertices: int) -> None:
    """Raise when the header of a PLY or OFF file declares more than the limits or than its
    body holds; other formats pass."""
    if fmt == "ply":
        _ply(data, source, max_vertices)
    elif fmt == "off":
        _off(data, source, max_vertices)


def _limit(source: str, what: str, count: int, most: int) -> None:
    if count > most:
        raise PayloadTooLarge(f"{source}: the header declares {count:,} {what}; at most {most:,} are read")


def _rows(body: bytes) -> int:
    """Lines holding something (blank lines and comments are not rows)."""
    n = 0
    for line in body.splitlines():
        s = line.strip()
        if s and not s.startswith(b"#"):
            n += 1
    return n


def _cut_short(source: str, fmt: str, declared: int, found: int) -> InvalidInput:
    return InvalidInput(
        f"{source}: the {fmt.upper()} header declares {declared:,} rows of elements but the file holds {found:,}: "
        "the file is cut short"
    )


def _ply(data: bytes, source: str, max_vertices: int) -> None:
    end = data.find(b"end_header", 0, _HEADER_MAX)
    if not data.startswith(b"ply") or end < 0:
        return  # not a PLY header trimesh could read: its own error says so
    nl = data.find(b"\n", end)
    body = data[nl + 1:] if nl >= 0 else b""
    fmt = "ascii"
    elements: list[list] = []  # [name, count, fixed bytes per row, lists per row]
    for raw in data[:end].decode("latin-1").splitlines():
        words = raw.split()
        if not words:
            continue
        if words[0] == "format" and len(words) > 1:
            fmt = words[1]
        elif words[0] == "element" and len(words) >= 3:
            try:
                count = int(words[2])
            except ValueError:
                raise InvalidInput(f"{source}: the PLY element {words[1]!r} has no count ({words[2]!r})") from None
            if count < 0:
                raise InvalidInput(f"{source}: the PLY element {words[1]!r} declares {count} rows")
            elements.append([words[1], count, 0, 0])
        elif words[0] == "property" and elements and len(words) >= 3:
            if words[1] == "list" and len(words) >= 5:
                elements[-1][2] += _PLY_SIZES.get(words[2], 1)  # the count; its items may be none
                elements[-1][3] += 1
            else:
                elements[-1][2] += _PLY_SIZES.get(words[1], 1)
    for name, count, _, _ in elements:
        if name == "vertex":
            _limit(source, "vertices", count, max_vertices)
        elif name == "face":
            _limit(source, "faces", count, FACES_PER_VERTEX * max_vertices)
        else:
            _limit(source, f"{name!r} rows", count, FACES_PER_VERTEX * max_vertices)
    declared = sum(e[1] for e in elements)
    if fmt == "ascii":
        found = _rows(body)
        if found < declared:
            raise _cut_short(source, "ply", declared, found)
    else:
        least = sum(count * size for _, count, size, _ in elements)
        if len(body) < least:
            raise InvalidInput(
                f"{source}: the PLY header declares at least {least:,} bytes of elements but the file holds "
                f"{len(body):,}: the file is cut short"
            )


def _off(data: bytes, source: str, max_vertices: int) -> None:
    lines = data.splitlines()
    words: list[bytes] = []
    used = 0
    for used, line in enumerate(lines[:64], 1):
        s = line.split(b"#", 1)[0].split()
        if not s:
            continue
        if not words and s[0].upper().endswith(b"OFF"):
            s = s[1:]  # "OFF" alone, or "OFF V F E" on one line
            words.append(b"OFF")
        words += s
        if len(words) >= 3:
            break
    if len(words) < 3 or words[0] != b"OFF":
        return  # trimesh's own error says what is wrong
    try:
        nv, nf = int(words[1]), int(words[2])
    except ValueError:
        raise InvalidInput(f"{source}: the OFF header's counts are not integers ({words[1]!r} {words[2]!r})") from None
    if nv < 0 or nf < 0:
        raise InvalidInput(f"{source}: the OFF header declares {nv} vertices and {nf} faces")
    _limit(source, "vertices", nv, max_vertices)
    _limit(source, "faces", nf, FACES_PER_VERTEX * max_vertices)
    found = sum(1 for line in lines[used:] if line.split(b"#", 1)[0].strip())
    if found < nv + nf:
        raise _cut_short(source, "off", nv + nf, found)
