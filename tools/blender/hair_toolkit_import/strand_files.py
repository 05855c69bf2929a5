"""Readers of the strand files hair-toolkit writes (formats/README.md has every layout byte by
byte): Cem Yuksel's .hair, USC-HairSalon's .data and PLY strands. Pure Python and NumPy (Blender
ships NumPy), no bpy, so that they run and are tested outside Blender too.

Each reader returns a Strands: `points` (P x 3 float32, metres, root first), `counts` (points per
strand) and `colours` (P x 3 linear RGB in [0, 1], or None). A malformed file raises
StrandFileError naming the file, the byte offset or line, and what was expected.
"""
import os
import struct

import numpy as np


class StrandFileError(ValueError):
    pass


class Strands:
    def __init__(self, points, counts, colours=None):
        self.points = np.asarray(points, dtype=np.float32).reshape(-1, 3)
        self.counts = np.asarray(counts, dtype=np.int64)
        self.colours = None if colours is None else np.asarray(colours, dtype=np.float32).reshape(-1, 3)
        if int(self.counts.sum()) != len(self.points):
            raise StrandFileError("strand counts add up to %d points, not %d" % (int(self.counts.sum()), len(self.points)))

    @property
    def num_strands(self):
        return len(self.counts)

    @property
    def num_points(self):
        return len(self.points)


def _need(data, offset, size, name, what):
    if offset + size > len(data):
        raise StrandFileError("%s: byte %d: expected %s (%d bytes), the file ends at %d" % (name, offset, what, size, len(data)))


def read_cem_yuksel_hair(path):
    name = os.fspath(path)
    with open(path, "rb") as f:
        data = f.read()
    _need(data, 0, 128, name, "the 128-byte header")
    if data[:4].upper() != b"HAIR":
        raise StrandFileError("%s: byte 0: expected the magic HAIR, found %r" % (name, data[:4]))
    strands, points, flags, default_segments = struct.unpack_from("<4I", data, 4)
    default_colour = struct.unpack_from("<3f", data, 28)
    if not flags & 2:
        raise StrandFileError("%s: byte 12: the points array (bit 1) is required" % name)
    if flags & ~31:
        raise StrandFileError("%s: byte 12: unknown bits in the field 0x%x" % (name, flags))
    offset = 128
    if flags & 1:
        _need(data, offset, 2 * strands, name, "%d segment counts" % strands)
        counts = np.frombuffer(data, dtype="<u2", count=strands, offset=offset).astype(np.int64) + 1
        offset += 2 * strands
    else:
        counts = np.full(strands, default_segments + 1, dtype=np.int64)
    if int(counts.sum()) != points:
        raise StrandFileError("%s: the strands' segments give %d points, the header says %d" % (name, int(counts.sum()), points))
    _need(data, offset, 12 * points, name, "%d points" % points)
    xyz = np.frombuffer(data, dtype="<f4", count=3 * points, offset=offset)
    offset += 12 * points
    for bit in (4, 8):  # thickness, transparency: not carried into Blender
        if flags & bit:
            _need(data, offset, 4 * points, name, "a per-point array")
            offset += 4 * points
    colours = None
    if flags & 16:
        _need(data, offset, 12 * points, name, "%d colours" % points)
        colours = np.frombuffer(data, dtype="<f4", count=3 * points, offset=offset)
    elif any(c != 0 for c in default_colour):
        colours = np.tile(np.asarray(default_colour, dtype=np.float32), points)
    return Strands(xyz, counts, colours)


def read_usc_data(path):
    name = os.fspath(path)
    with open(path, "rb") as f:
        data = f.read()
    _need(data, 0, 4, name, "the strand count")
    (strands,) = struct.unpack_from("<i", data, 0)
    if strands < 0:
        raise StrandFileError("%s: byte 0: expected a strand count >= 0, found %d" % (name, strands))
    offset, counts, starts = 4, [], []
    for s in range(strands):
        _need(data, offset, 4, name, "strand %d's vertex count" % s)
        (n,) = struct.unpack_from("<i", data, offset)
        if n < 1:
            raise StrandFileError("%s: byte %d: expected strand %d's vertex count >= 1, found %d" % (name, offset, s, n))
        _need(data, offset + 4, 12 * n, name, "strand %d's %d vertices" % (s, n))
        starts.append(offset + 4)
        counts.append(n)
        offset += 4 + 12 * n
    xyz = np.concatenate([np.frombuffer(data, dtype="<f4", count=3 * n, offset=o) for o, n in zip(starts, counts)]) if counts else np.zeros(0, np.float32)
    return Strands(xyz, counts)


_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
              "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def read_ply_strands(path):
    name = os.fspath(path)
    with open(path, "rb") as f:
        data = f.read()
    if not data.startswith(b"ply"):
        raise StrandFileError("%s: byte 0: expected the magic ply" % name)
    end = data.find(b"end_header")
    if end < 0:
        raise StrandFileError("%s: expected end_header in the header" % name)
    body = data.index(b"\n", end) + 1
    elements, fmt = [], None
    for number, raw in enumerate(data[:end].decode("ascii", "replace").splitlines(), start=1):
        words = raw.split()
        if not words or words[0] in ("ply", "comment", "obj_info"):
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            elements.append({"name": words[1], "count": int(words[2]), "properties": []})
        elif words[0] == "property":
            if not elements:
                raise StrandFileError("%s: line %d: a property before any element" % (name, number))
            if words[1] == "list":
                elements[-1]["properties"].append((words[4], _PLY_TYPES[words[2]], _PLY_TYPES[words[3]]))
            elif words[1] in _PLY_TYPES:
                elements[-1]["properties"].append((words[2], _PLY_TYPES[words[1]], None))
            else:
                raise StrandFileError("%s: line %d: unknown property type %s" % (name, number, words[1]))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise StrandFileError("%s: expected format ascii, binary_little_endian or binary_big_endian, found %s" % (name, fmt))
    order = "<" if fmt == "binary_little_endian" else ">"
    tables, offset = {}, body
    tokens = data[body:].split() if fmt == "ascii" else None
    token = 0
    for e in elements:
        props = e["properties"]
        if fmt == "ascii":
            rows = []
            for _ in range(e["count"]):
                row = {}
                for pname, ptype, item in props:
                    if item:
                        n = int(tokens[token]); token += 1
                        row[pname] = [float(t) for t in tokens[token:token + n]]; token += n
                    else:
                        row[pname] = float(tokens[token]); token += 1
                rows.append(row)
            tables[e["name"]] = {p[0]: (np.array([r[p[0]] for r in rows], dtype=object if p[2] else np.float64)) for p in props}
        elif all(item is None for _, _, item in props):
            dtype = np.dtype([(p, order + t) for p, t, _ in props])
            _need(data, offset, dtype.itemsize * e["count"], name, "%d %s records" % (e["count"], e["name"]))
            records = np.frombuffer(data, dtype=dtype, count=e["count"], offset=offset)
            offset += dtype.itemsize * e["count"]
            tables[e["name"]] = {p: records[p] for p in records.dtype.names}
        else:  # list properties: record by record
            columns = {p[0]: [] for p in props}
            for _ in range(e["count"]):
                for pname, ptype, item in props:
                    if item:
                        size = np.dtype(ptype).itemsize
                        _need(data, offset, size, name, "a list count of %s" % e["name"])
                        n = int(np.frombuffer(data, dtype=order + ptype, count=1, offset=offset)[0]); offset += size
                        isize = np.dtype(item).itemsize
                        _need(data, offset, n * isize, name, "a list of %s" % e["name"])
                        columns[pname].append(np.frombuffer(data, dtype=order + item, count=n, offset=offset)); offset += n * isize
                    else:
                        size = np.dtype(ptype).itemsize
                        _need(data, offset, size, name, "a property of %s" % e["name"])
                        columns[pname].append(np.frombuffer(data, dtype=order + ptype, count=1, offset=offset)[0]); offset += size
            tables[e["name"]] = columns
    vertex = tables.get("vertex")
    if vertex is None or not all(k in vertex for k in ("x", "y", "z")):
        raise StrandFileError("%s: expected an element vertex with x y z" % name)
    xyz = np.stack([np.asarray(vertex[k], dtype=np.float32) for k in ("x", "y", "z")], axis=1)
    colours = None
    if all(k in vertex for k in ("red", "green", "blue")):
        rgb = np.stack([np.asarray(vertex[k], dtype=np.float64) for k in ("red", "green", "blue")], axis=1)
        kind = [p[1] for p in next(e for e in elements if e["name"] == "vertex")["properties"] if p[0] == "red"][0]
        scale = 255.0 if kind == "u1" else 65535.0 if kind == "u2" else 1.0
        # The project's PLY colour is linear RGB scaled to the integer range, as its reader takes it.
        colours = rgb / scale
    strand = tables.get("strand", {})
    if "nsegs" in strand:
        counts = np.asarray(strand["nsegs"], dtype=np.int64) + 1
    elif "vertex_indices" in strand:
        order_of = np.concatenate([np.asarray(v, dtype=np.int64) for v in strand["vertex_indices"]])
        counts = [len(v) for v in strand["vertex_indices"]]
        xyz = xyz[order_of]
        colours = None if colours is None else colours[order_of]
    elif "edge" in tables:
        xyz, colours, counts = _chain_edges(name, xyz, colours, tables["edge"])
    else:
        counts = [len(xyz)] if len(xyz) else []
    if int(np.sum(counts)) != len(xyz):
        raise StrandFileError("%s: the strands' counts add up to %d vertices, the file has %d" % (name, int(np.sum(counts)), len(xyz)))
    return Strands(xyz, counts, colours)


def _chain_edges(name, xyz, colours, edges):
    a = np.asarray(edges["vertex1"], dtype=np.int64)
    b = np.asarray(edges["vertex2"], dtype=np.int64)
    following = np.full(len(xyz), -1, dtype=np.int64)
    has_previous = np.zeros(len(xyz), dtype=bool)
    following[a] = b
    has_previous[b] = True
    order, counts = [], []
    for start in np.nonzero(~has_previous)[0]:
        v, n = start, 0
        while v >= 0 and n <= len(xyz):
            order.append(v)
            n += 1
            v = following[v]
        counts.append(n)
    if len(order) != len(xyz):
        raise StrandFileError("%s: the edges do not chain every vertex into open polylines" % name)
    order = np.asarray(order)
    return xyz[order], None if colours is None else colours[order], counts


def read_strands(path):
    """Any of the three, by content (the extension is not trusted)."""
    with open(path, "rb") as f:
        head = f.read(4)
    if head.upper() == b"HAIR":
        return read_cem_yuksel_hair(path)
    if head[:3] == b"ply":
        return read_ply_strands(path)
    if os.fspath(path).lower().endswith(".data"):
        return read_usc_data(path)
    raise StrandFileError("%s: not a .hair (magic HAIR), PLY (magic ply) or .data file" % os.fspath(path))
