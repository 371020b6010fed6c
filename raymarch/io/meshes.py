"""Triangle meshes written as binary STL, binary PLY, Wavefront OBJ or 3MF, atomically.

Every writer takes float vertices (V, 3) and triangles (F, 3) of vertex indices, counter-clockwise
seen from outside (outward normals). The format comes from the file's extension;
:func:`check_mesh_path` refuses any other extension before any work is done. :func:`write_mesh`
rounds the vertices to float32 first, so every format holds the same positions: STL and PLY
store them, OBJ and 3MF print them to 9 significant digits, which read back as exactly those
float32 values (and STL's normals are those of the float32 triangles).

- STL: the 80-byte header, the triangle count, and per triangle its unit normal, three corners
  (float32) and a zero attribute word. STL has no shared vertices and no unit (slicers assume mm).
- PLY: ``binary_little_endian 1.0``, float32 vertices and uchar-counted int32 faces.
- OBJ: ``v x y z`` and 1-based ``f a b c`` lines, coordinates to 9 significant digits.
- 3MF: the zip of the 3MF core specification: ``[Content_Types].xml``, ``_rels/.rels`` and
  ``3D/3dmodel.model`` with ``unit="millimeter"``, one object and one build item.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Callable

import numpy as np

from .files import OutputError, atomic_path

__all__ = ["MESH_FORMATS", "check_mesh_path", "write_mesh", "write_stl", "write_ply", "write_obj", "write_3mf"]

#: Triangles written per chunk of the text formats.
_CHUNK = 1 << 16


def _normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    return np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)


def write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray, title: str = "raymarch") -> None:
    """Binary STL of the triangles."""
    record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
    data = np.zeros(len(faces), dtype=record)
    data["normal"] = _normals(np.asarray(vertices, np.float64), faces)
    data["corners"] = np.asarray(vertices, np.float64)[faces]
    header = title.encode("ascii", "replace")[:80].ljust(80, b" ")
    with open(path, "wb") as handle:
        handle.write(header)
        handle.write(np.uint32(len(faces)).tobytes())
        handle.write(data.tobytes())


def write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray, title: str = "raymarch") -> None:
    """Binary little-endian PLY with shared vertices."""
    header = (f"ply\nformat binary_little_endian 1.0\ncomment {' '.join(title.split())}\n"
              f"element vertex {len(vertices)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n")
    record = np.dtype([("count", "u1"), ("index", "<i4", 3)])
    data = np.empty(len(faces), dtype=record)
    data["count"] = 3
    data["index"] = faces
    with open(path, "wb") as handle:
        handle.write(header.encode("ascii", "replace"))
        handle.write(np.asarray(vertices, dtype="<f4").tobytes())
        handle.write(data.tobytes())


def _lines(pattern: str, rows: np.ndarray) -> str:
    """``pattern`` % row for every row, as one string."""
    if len(rows) == 0:
        return ""
    return "".join((pattern % tuple(row)) for row in rows.tolist())


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray, title: str = "raymarch") -> None:
    """Wavefront OBJ: vertices and 1-based triangles."""
    with open(path, "w", encoding="ascii", newline="\n") as handle:
        handle.write(f"# {' '.join(title.split())}\n# {len(vertices)} vertices, {len(faces)} triangles\n")
        for start in range(0, len(vertices), _CHUNK):
            handle.write(_lines("v %.9g %.9g %.9g\n", np.asarray(vertices[start:start + _CHUNK], np.float64)))
        for start in range(0, len(faces), _CHUNK):
            handle.write(_lines("f %d %d %d\n", np.asarray(faces[start:start + _CHUNK], np.int64) + 1))


_CONTENT_TYPES = """<?xml version="1.0" encoding="UTF-8"?>
<Types xmlns="http://schemas.openxmlformats.org/package/2006/content-types">
 <Default Extension="rels" ContentType="application/vnd.openxmlformats-package.relationships+xml"/>
 <Default Extension="model" ContentType="application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/>
</Types>
"""
_RELS = """<?xml version="1.0" encoding="UTF-8"?>
<Relationships xmlns="http://schemas.openxmlformats.org/package/2006/relationships">
 <Relationship Target="/3D/3dmodel.model" Id="rel0" Type="http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"/>
</Relationships>
"""
#: The 3MF core namespace.
CORE_3MF = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"


def write_3mf(path: Path, vertices: np.ndarray, faces: np.ndarray, title: str = "raymarch") -> None:
    """3MF: one mesh object in millimetres, placed once on the build plate."""
    name = "".join(ch for ch in " ".join(title.split()) if ch.isalnum() or ch in " ._-,=")[:200]
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        archive.writestr("[Content_Types].xml", _CONTENT_TYPES)
        archive.writestr("_rels/.rels", _RELS)
        with archive.open("3D/3dmodel.model", "w", force_zip64=True) as model:
            model.write((f'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" '
                         f'xmlns="{CORE_3MF}">\n <metadata name="Title">{name}</metadata>\n <resources>\n'
                         f'  <object id="1" type="model" name="{name}">\n   <mesh>\n    <vertices>\n').encode())
            for start in range(0, len(vertices), _CHUNK):
                rows = np.asarray(vertices[start:start + _CHUNK], np.float64)
                model.write(_lines('     <vertex x="%.9g" y="%.9g" z="%.9g"/>\n', rows).encode())
            model.write(b"    </vertices>\n    <triangles>\n")
            for start in range(0, len(faces), _CHUNK):
                rows = np.asarray(faces[start:start + _CHUNK], np.int64)
                model.write(_lines('     <triangle v1="%d" v2="%d" v3="%d"/>\n', rows).encode())
            model.write(b'    </triangles>\n   </mesh>\n  </object>\n </resources>\n'
                        b' <build>\n  <item objectid="1"/>\n </build>\n</model>\n')


Writer = Callable[[Path, np.ndarray, np.ndarray, str], None]
#: Extension -> writer.
MESH_FORMATS: dict[str, Writer] = {".stl": write_stl, ".ply": write_ply, ".obj": write_obj, ".3mf": write_3mf}


def check_mesh_path(path: Path, option: str = "-o") -> str:
    """The format of ``path`` by its extension, or an OutputError naming the ones written."""
    suffix = Path(path).suffix.lower()
    if suffix not in MESH_FORMATS:
        shown = f"'{suffix}'" if suffix else "no extension"
        raise OutputError(option, f"{path}: {shown} is not a mesh format; use {', '.join(MESH_FORMATS)}")
    return suffix


def write_mesh(path: Path, vertices: np.ndarray, faces: np.ndarray, title: str = "raymarch") -> None:
    """Write the mesh in the format of ``path``'s extension, atomically (a temporary renamed into
    place), its vertices rounded to float32 in every format."""
    writer = MESH_FORMATS[check_mesh_path(path)]
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    positions = np.asarray(vertices, dtype=np.float32).astype(np.float64)
    with atomic_path(Path(path)) as temporary:
        writer(temporary, positions, faces, title)
