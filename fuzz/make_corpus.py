#!/usr/bin/env python3
"""Writes the fuzz seed corpus (fuzz/corpus/<target>) and the regression corpus
(fuzz/regression/<target>): one reproducer per crashing cause of issue #21 plus those the
fuzzers found later (added by hand under regression/, named after the cause).

Deterministic; rerun after changing it: python3 fuzz/make_corpus.py
"""
import json
import math
import os
import struct

ROOT = os.path.dirname(os.path.abspath(__file__))


def write(kind, target, name, data):
    folder = os.path.join(ROOT, kind, target)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def seed(target, name, data):
    write("corpus", target, name, data)


def regression(target, name, data):
    write("regression", target, name, data)


# --- OFF -------------------------------------------------------------------------------
TETRA_OFF = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n"
seed("off", "tetra.off", TETRA_OFF)
seed("off", "coloured_quads.off",
     "COFF\n# a comment\n5 2 0\n0 0 0 255 0 0\n1 0 0 0 255 0\n1 1 0 0 0 255\n0 1 0 1 1 1\n"
     "0.5 0.5 1 9 9 9\n4 0 1 2 3 200 10 10\n3 0 1 4\n")
regression("off", "header_count_allocates_25_bytes.off", "OFF\n1000000000 1 0\n0 0 0\n")
regression("off", "face_count_huge.off", "OFF\n3 999999999999 0\n0 0 0\n1 0 0\n0 1 0\n")
regression("off", "face_claims_1e9_corners.off",
           "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1000000000 0 1 2\n")
regression("off", "coordinate_beyond_float.off",
           "OFF\n3 1 0\n1e300 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
regression("off", "coordinate_nan.off", "OFF\n3 1 0\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
regression("off", "outlier_vertex_2pow31.off",
           "OFF\n5 2 0\n0 0 0\n10 0 0\n0 10 0\n2147483648 0 0\n10 10 0\n3 0 1 2\n3 1 4 2\n"
           "3 0 3 1\n".replace("5 2 0", "5 3 0"))

# --- PLY -------------------------------------------------------------------------------
PLY_TETRA_HEADER = ("ply\nformat {fmt} 1.0\ncomment seed\nelement vertex 4\nproperty float x\n"
                    "property float y\nproperty float z\nelement face 4\n"
                    "property list uchar int vertex_indices\nend_header\n")
TETRA_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TETRA_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
ascii_body = "".join("%g %g %g\n" % v for v in TETRA_V) + "".join(
    "3 %d %d %d\n" % f for f in TETRA_F)
seed("ply", "ascii_tetra.ply", PLY_TETRA_HEADER.format(fmt="ascii") + ascii_body)
binary_body = b"".join(struct.pack("<3f", *v) for v in TETRA_V) + b"".join(
    struct.pack("<B3i", 3, *f) for f in TETRA_F)
seed("ply", "binary_tetra.ply",
     PLY_TETRA_HEADER.format(fmt="binary_little_endian").encode() + binary_body)
seed("ply", "big_endian_tetra.ply",
     PLY_TETRA_HEADER.format(fmt="binary_big_endian").encode() +
     b"".join(struct.pack(">3f", *v) for v in TETRA_V) +
     b"".join(struct.pack(">B3i", 3, *f) for f in TETRA_F))


def range_grid_ply(cols, rows, cells, vertices, extra=""):
    header = ("ply\nformat ascii 1.0\nobj_info is_cyberware_data 1\nobj_info num_cols %d\n"
              "obj_info num_rows %d\n%selement vertex %d\nproperty float x\nproperty float y\n"
              "property float z\nelement range_grid %d\nproperty list uchar int vertex_indices\n"
              "end_header\n" % (cols, rows, extra, len(vertices), len(cells)))
    body = "".join("%g %g %g\n" % v for v in vertices)
    body += "".join(("1 %d\n" % c) if c is not None else "0\n" for c in cells)
    return header + body


GRID_V = [(c, r, 0.1 * ((c * 7 + r * 3) % 5)) for r in range(3) for c in range(3)]
seed("ply", "range_grid_3x3.ply", range_grid_ply(3, 3, list(range(9)), GRID_V))
regression("ply", "element_face_minus_1.ply",
           PLY_TETRA_HEADER.format(fmt="ascii").replace("element face 4", "element face -1")
           + ascii_body)
regression("ply", "huge_vertex_count.ply",
           PLY_TETRA_HEADER.format(fmt="ascii").replace("element vertex 4",
                                                        "element vertex 999999999999")
           + ascii_body)
regression("ply", "vertex_count_2pow32.ply",
           PLY_TETRA_HEADER.format(fmt="binary_little_endian").replace(
               "element vertex 4", "element vertex 4294967296").encode() + binary_body)
regression("ply", "range_grid_num_cols_smaller_than_grid.ply",
           range_grid_ply(2, 3, list(range(9)), GRID_V))
regression("ply", "range_grid_num_cols_larger_than_grid.ply",
           range_grid_ply(5, 3, list(range(9)), GRID_V))
regression("ply", "range_grid_index_past_vertices.ply",
           range_grid_ply(3, 3, list(range(8)) + [4000000], GRID_V))
regression("ply", "face_index_past_vertices.ply",
           PLY_TETRA_HEADER.format(fmt="ascii") + ascii_body.replace("3 1 2 3", "3 1 2 99"))
regression("ply", "binary_list_count_4e9.ply",
           PLY_TETRA_HEADER.format(fmt="binary_little_endian").replace(
               "list uchar int", "list uint int").encode() +
           b"".join(struct.pack("<3f", *v) for v in TETRA_V) + struct.pack("<I", 0xFFFFFFFF))
regression("ply", "no_end_header.ply", "ply\nformat ascii 1.0\nelement vertex 1\n")
regression("ply", "truncated_binary.ply",
           PLY_TETRA_HEADER.format(fmt="binary_little_endian").encode() + binary_body[:30])

# --- PCD -------------------------------------------------------------------------------


def pcd_header(fields, sizes, types, counts, width, height, data):
    return ("# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS %s\nSIZE %s\n"
            "TYPE %s\nCOUNT %s\nWIDTH %d\nHEIGHT %d\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS %d\n"
            "DATA %s\n" % (" ".join(fields), " ".join(map(str, sizes)), " ".join(types),
                           " ".join(map(str, counts)), width, height, width * height, data))


XYZ = (["x", "y", "z"], [4, 4, 4], ["F", "F", "F"], [1, 1, 1])
seed("pcd", "ascii_xyz.pcd", pcd_header(*XYZ, 3, 1, "ascii") + "0 0 0\n1 0 0\n0 1 0\n")
seed("pcd", "organized_3x3.pcd",
     pcd_header(*XYZ, 3, 3, "ascii") + "".join("%g %g %g\n" % v for v in GRID_V))
seed("pcd", "organized_with_nan.pcd",
     pcd_header(*XYZ, 3, 3, "ascii") +
     "".join(("nan nan nan\n" if i == 4 else "%g %g %g\n" % v) for i, v in enumerate(GRID_V)))
XYZN = (["x", "y", "z", "intensity", "normal_x", "normal_y", "normal_z", "curvature"],
        [4] * 8, ["F"] * 8, [1] * 8)
pts = [(i, 0.5 * i, 0, i, 0, 0, 1, 0) for i in range(3)]
seed("pcd", "binary_keypoints.pcd",
     pcd_header(*XYZN, 3, 1, "binary").encode() + b"".join(struct.pack("<8f", *p) for p in pts))


def lzf_literals(raw):
    """LZF stream of literal runs only (control byte n-1, then n <= 32 bytes)."""
    out = bytearray()
    for i in range(0, len(raw), 32):
        chunk = raw[i:i + 32]
        out.append(len(chunk) - 1)
        out += chunk
    return bytes(out)


soa = b"".join(struct.pack("<3f", *[v[k] for v in GRID_V[:3]]) for k in range(3))
comp = lzf_literals(soa)
seed("pcd", "binary_compressed_xyz.pcd",
     pcd_header(*XYZ, 3, 1, "binary_compressed").encode() +
     struct.pack("<II", len(comp), len(soa)) + comp)
regression("pcd", "header_only.pcd", "FIELDS x y z\nDATA ascii\n")
regression("pcd", "header_only_binary.pcd", "# .PCD\nDATA binary\n")
regression("pcd", "data_without_type.pcd", pcd_header(*XYZ, 3, 1, "") + "0 0 0\n")
regression("pcd", "huge_width_points.pcd",
           pcd_header(*XYZ, 1, 1, "binary").replace("WIDTH 1", "WIDTH 4000000000").replace(
               "POINTS 1", "POINTS 4000000000").encode() + b"\0" * 12)
regression("pcd", "width_height_not_points.pcd",
           pcd_header(*XYZ, 3, 1, "ascii").replace("POINTS 3", "POINTS 2") + "0 0 0\n" * 3)
regression("pcd", "binary_truncated.pcd", pcd_header(*XYZ, 100, 1, "binary").encode() + b"\0" * 40)
regression("pcd", "compressed_sizes_lie.pcd",
           pcd_header(*XYZ, 3, 1, "binary_compressed").encode() +
           struct.pack("<II", 0xFFFFFF00, 0x7FFFFFFF) + comp)
regression("pcd", "type_f_size_2.pcd",
           pcd_header(["x", "y", "z"], [2, 4, 4], ["F", "F", "F"], [1, 1, 1], 1, 1, "ascii")
           + "0 0 0\n")
regression("pcd", "size_without_fields.pcd", "SIZE 4 4 4\nFIELDS x y z\nDATA ascii\n")
regression("pcd", "count_zero.pcd",
           pcd_header(["x", "y", "z"], [4, 4, 4], ["F", "F", "F"], [0, 1, 1], 1, 1, "ascii")
           + "0 0\n")

# --- OBJ ------------------------------------------------------------------------------
# PCL's OBJReader, reached through io::loadPolygonMesh.
OBJ_TETRA = "".join("v %g %g %g\n" % v for v in TETRA_V) + "".join(
    "f %d %d %d\n" % tuple(i + 1 for i in f) for f in TETRA_F)
seed("obj", "tetra.obj", "# tetrahedron\n" + OBJ_TETRA)
seed("obj", "tetra_normals_texcoords.obj",
     "".join("v %g %g %g\nvn 0 0 1\nvt 0.5 0.5\n" % v for v in TETRA_V) +
     "".join("f %d/%d/%d %d/%d/%d %d/%d/%d\n" % sum(((i + 1,) * 3 for i in f), ()) for f in TETRA_F))
seed("obj", "quad_negative_indices.obj",
     "o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf -4//-1 -3//-1 -2//-1 -1//-1\n")
# Found by fuzz_obj in PCL's OBJReader (a "v" line of one coordinate: it reads the
# tokens past the end of the line), then what its code shows it trusts: tab-separated
# vertices (counted by its header pass only when a space follows the "v", written by
# its read pass all the same), more normals than vertices (written past the cloud),
# and a material library it would open (/dev/zero: reads forever). tinyobjloader reads
# OBJ files now; the files that are valid OBJ must load, the others fail cleanly.
regression("obj", "found_vertex_with_one_coordinate.obj",
           "# tetrahedron\nv  0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 4\n")
regression("obj", "valid_tab_separated_vertices.obj", OBJ_TETRA.replace("v ", "v\t"))
regression("obj", "valid_more_normals_than_vertices.obj",
           OBJ_TETRA + "vn 0 0 1\n" * 40)
regression("obj", "valid_material_library_dev_zero.obj", "mtllib /dev/zero\nusemtl a\n" + OBJ_TETRA)
regression("obj", "face_index_past_vertices.obj", OBJ_TETRA + "f 1 2 9\n")
regression("obj", "face_index_zero.obj", OBJ_TETRA + "f 0 1 2\n")
regression("obj", "relative_index_before_first_vertex.obj", OBJ_TETRA + "f -5 -1 -2\n")
regression("obj", "valid_face_of_two_corners_is_dropped.obj", OBJ_TETRA + "f 1 2\n")
regression("obj", "vertex_nan.obj", "v nan 0 0\n" + OBJ_TETRA)
regression("obj", "vertex_beyond_float.obj", "v 1e300 0 0\n" + OBJ_TETRA)
regression("obj", "no_vertices.obj", "# nothing\nf 1 2 3\n")
regression("obj", "vertex_not_a_number.obj", "v 0 abc 0\n" + OBJ_TETRA)

# --- Stanford .conf --------------------------------------------------------------------
seed("conf", "bun.conf",
     "camera 0 0 0 0 0 0 1\n\nbmesh bun000.ply 0 0 0 0 0 0 1\n"
     "bmesh bun045.ply -0.0520211 -0.000383981 -0.0109223 0.00548449 -0.294635 -0.0038555 "
     "0.955586\n")
regression("conf", "translation_minus_1e300.conf", "bmesh a.ply -1e300 0 0 0 0 0 1\n")
regression("conf", "quaternion_not_unit.conf", "bmesh a.ply 0 0 0 0 0 0 7\n")
regression("conf", "quaternion_zero.conf", "bmesh a.ply 0 0 0 0 0 0 0\n")
regression("conf", "truncated_line.conf", "bmesh a.ply 1 2 3 0 0\n")

# --- signature cache PCD ---------------------------------------------------------------
# The layout of MCHMMSignature: arrays sized for D_MAX = 5 features, the D = num_features
# values packed at the front (stride D), NaN after them.
N, D, D_MAX, T, K = 6, 4, 5, 150, 15
SIG_FIELDS = (["mchmm_transition", "mchmm_mean", "mchmm_variance", "mchmm_self_score",
               "mchmm_num_rings", "mchmm_num_features", "mchmm_observations"],
              [4] * 7, ["F"] * 7, [N * N, N * D_MAX, N * D_MAX, 2, 1, 1, K * T * D_MAX])
# The 4-feature layout of earlier versions (no num_features), which must be refused.
OLD_SIG_FIELDS = (["mchmm_transition", "mchmm_mean", "mchmm_variance", "mchmm_self_score",
                   "mchmm_num_rings", "mchmm_observations"],
                  [4] * 6, ["F"] * 6, [N * N, N * D, N * D, 2, 1, K * T * D])


def signature(num_rings=1.0, observation=0.0, self_score=(0.0, 0.0), num_features=float(D)):
    pad = [math.nan] * (N * (D_MAX - D))
    values = [1.0 / N] * (N * N) + [0.1 * (i % 7) for i in range(N * D)] + pad
    values += [1.0] * (N * D) + pad
    values += list(self_score) + [num_rings, num_features]
    rings = int(num_rings) if math.isfinite(num_rings) and 0 < num_rings <= K else 1
    for r in range(K):
        for t in range(T):
            for d in range(D):
                values.append(observation + 0.01 * ((t + d) % 9) if r < rings else math.nan)
    values += [math.nan] * (K * T * (D_MAX - D))
    return struct.pack("<%df" % len(values), *values)


def old_signature():
    values = [1.0 / N] * (N * N) + [0.1 * (i % 7) for i in range(N * D)] + [1.0] * (N * D)
    values += [0.0, 0.0, 1.0] + [0.01 * (i % 9) for i in range(T * D)]
    values += [math.nan] * ((K - 1) * T * D)
    return struct.pack("<%df" % len(values), *values)


def signature_pcd(*sigs, fields=SIG_FIELDS):
    return pcd_header(*fields, len(sigs), 1, "binary").encode() + b"".join(sigs)


seed("signature", "one_valid.pcd", signature_pcd(signature()))
for name, rings in [("nan", math.nan), ("inf", math.inf), ("1e30", 1e30), ("minus_1e30", -1e30),
                    ("15_5", 15.5), ("16", 16.0)]:
    regression("signature", "num_rings_%s.pcd" % name, signature_pcd(signature(num_rings=rings)))
for name, features in [("nan", math.nan), ("0", 0.0), ("6", 6.0), ("4_5", 4.5)]:
    regression("signature", "num_features_%s.pcd" % name,
               signature_pcd(signature(num_features=features)))
regression("signature", "observation_nan.pcd", signature_pcd(signature(observation=math.nan)))
regression("signature", "self_score_inf.pcd",
           signature_pcd(signature(self_score=(math.inf, 0.0))))
regression("signature", "old_layout_4_features.pcd",
           signature_pcd(old_signature(), fields=OLD_SIG_FIELDS))

# --- scene JSON ------------------------------------------------------------------------
POSE = [1, 0, 0, 10, 0, 1, 0, 20, 0, 0, 1, 30, 0, 0, 0, 1]
SCENE = {"mesh": "scene_000.ply",
         "models": [{"name": "chef", "occlusion": 0.7, "bbox_diagonal": 300.0,
                     "model_to_scene": POSE}]}
seed("scene_json", "scene.json", json.dumps(SCENE, indent=1))


def scene_variant(**changes):
    s = json.loads(json.dumps(SCENE))
    for key, value in changes.items():
        if key == "mesh":
            if value is None:
                del s["mesh"]
            else:
                s["mesh"] = value
        else:
            s["models"][0][key] = value
    return json.dumps(s)


regression("scene_json", "missing_mesh.json", scene_variant(mesh=None))
regression("scene_json", "mesh_is_number.json", scene_variant(mesh=3))
regression("scene_json", "model_to_scene_15_entries.json", scene_variant(model_to_scene=POSE[:15]))
regression("scene_json", "model_to_scene_non_numeric.json",
           scene_variant(model_to_scene=POSE[:5] + ["x"] + POSE[6:]))
regression("scene_json", "model_to_scene_not_rigid.json",
           scene_variant(model_to_scene=[2] + POSE[1:]))
regression("scene_json", "occlusion_1_5.json", scene_variant(occlusion=1.5))
regression("scene_json", "name_is_number.json", scene_variant(name=7))
regression("scene_json", "models_not_array.json", '{"mesh": "a.ply", "models": 3}')
regression("scene_json", "not_json.json", '{"mesh": "a.ply", "models": [')
regression("scene_json", "deep_nesting.json", "[" * 100000 + "]" * 100000)
