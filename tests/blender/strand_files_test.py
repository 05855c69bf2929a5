"""The Blender add-on's strand readers (tools/blender/hair_toolkit_import/strand_files.py),
outside Blender: the files the project writes read back with the counts, bounding box and
colours `hairindex stats` gives; every truncation of each is an error naming the file, never a
wrong model; an ASCII PLY with edges and a PLY with vertex_indices lists read too.
Usage: python3 strand_files_test.py HAIRINDEX   Exit: 0 pass, 1 fail, 77 skipped (no NumPy).
"""
import json
import os
import subprocess
import sys
import tempfile

try:
    import numpy as np
except ImportError:
    print("SKIPPED: NumPy is not installed for %s (scripts/install-deps.sh --tests)" % sys.executable)
    sys.exit(77)

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "blender", "hair_toolkit_import"))
import strand_files  # noqa: E402

hairindex = sys.argv[1]
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
        print("FAILED: " + message)


with tempfile.TemporaryDirectory() as tmp:
    example = os.path.join(tmp, "example.hair")
    subprocess.run([hairindex, "example", example, "--strands", "60", "--vertices", "12"], check=True, capture_output=True)
    for ext in ("data", "ply"):
        subprocess.run([hairindex, "convert", example, os.path.join(tmp, "example." + ext)], check=True, capture_output=True)
    for ext in ("hair", "data", "ply"):
        path = os.path.join(tmp, "example." + ext)
        stats = json.loads(subprocess.run([hairindex, "stats", path, "--json"], check=True, capture_output=True, text=True).stdout)
        strands = strand_files.read_strands(path)
        check(strands.num_strands == stats["strands"] and strands.num_points == stats["points"],
              "%s: %d strands, %d points; hairindex stats: %d, %d" % (ext, strands.num_strands, strands.num_points, stats["strands"], stats["points"]))
        check(np.allclose(strands.points.min(axis=0), stats["bounding_box"]["min"], atol=1e-6) and
              np.allclose(strands.points.max(axis=0), stats["bounding_box"]["max"], atol=1e-6), ext + ": the bounding box differs from hairindex stats")
        check((strands.colours is not None) == (ext != "data" and stats["attributes"]["color"]), ext + ": colour present where the file has none, or lost")
        # Every truncation is an error (the .hair and .data layouts are exact; PLY's body too).
        data = open(path, "rb").read()
        cut = os.path.join(tmp, "cut." + ext)
        wrong = 0
        for size in sorted(set(list(range(0, min(len(data), 200))) + list(range(200, len(data), max(1, len(data) // 97))))):
            with open(cut, "wb") as f:
                f.write(data[:size])
            try:
                strand_files.read_strands(cut)
                wrong += 1
            except strand_files.StrandFileError as e:
                check(cut in str(e), "%s: the error does not name the file: %s" % (ext, e))
        check(wrong == 0, "%s: %d truncations read as a model" % (ext, wrong))
        print("%s: %d strands, %d points, colour %s; every truncation rejected" % (ext, strands.num_strands, strands.num_points, strands.colours is not None))

    # Other PLY layouts the formats document: ASCII with edges, and a vertex_indices list.
    ascii_edges = os.path.join(tmp, "edges.ply")
    with open(ascii_edges, "w") as f:
        f.write("ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                "element edge 3\nproperty int vertex1\nproperty int vertex2\nend_header\n"
                "0 0 0\n0 1 0\n5 0 0\n0 2 0\n5 1 0\n0 1\n1 3\n2 4\n")
    s = strand_files.read_strands(ascii_edges)
    check(list(s.counts) == [3, 2] and s.points[2].tolist() == [0, 2, 0], "ASCII edges: strands %s, third point %s" % (list(s.counts), s.points[2].tolist()))
    lists = os.path.join(tmp, "lists.ply")
    header = ("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element strand 1\nproperty list uchar int vertex_indices\nend_header\n").encode()
    body = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], dtype="<f4").tobytes() + bytes([3]) + np.array([2, 1, 0], dtype="<i4").tobytes()
    with open(lists, "wb") as f:
        f.write(header + body)
    s = strand_files.read_strands(lists)
    check(list(s.counts) == [3] and s.points[0].tolist() == [2, 0, 0], "vertex_indices: %s %s" % (list(s.counts), s.points.tolist()))
    not_hair = os.path.join(tmp, "notes.txt")
    with open(not_hair, "w") as f:
        f.write("hello")
    try:
        strand_files.read_strands(not_hair)
        check(False, "a text file read as strands")
    except strand_files.StrandFileError as e:
        check("notes.txt" in str(e), "the error does not name the file: %s" % e)

print("strand readers: %s" % ("passed" if not failures else "%d failed" % len(failures)))
sys.exit(1 if failures else 0)
