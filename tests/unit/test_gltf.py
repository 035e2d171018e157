"""glTF export (``formats.gltf``): the .glb parsed back by hand (struct, json, numpy), its
layout and accessors checked, and the animation evaluated through the node hierarchy against
the director's own poses."""

from __future__ import annotations

import functools
import itertools
import json
import struct
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from rhycap_live.core.body import JOINTS, PARENTS
from rhycap_live.core.commands import PlaySettings, script_commands
from rhycap_live.core.director import Dancer, Director, default_starts
from rhycap_live.core.pose_solver import PoseBatch
from rhycap_live.formats import gltf
from rhycap_live.formats.play import load_play
from rhycap_live.scene.costume import (
    COSTUME_JOINTS,
    DERIVED_JOINTS,
    SkinnedMesh,
    costume_joint_matrices,
    costume_model,
    derived_matrices,
    skin,
)
from rhycap_live.scene.dancer import SEGMENTS, segment_colour, segment_matrices, segment_mesh
from rhycap_live.scene.lion_head import (
    LionHeadModel,
    expression,
    head_matrices,
    hinge_matrix,
    lion_head_model,
)
from rhycap_live.scene.palette import MIRROR, palette_for

Array = NDArray[np.float64]

PLAY = Path(__file__).resolve().parents[2] / "plays" / "sneaking_lion.toml"
FPS = 60.0
SECONDS = 1.5
LIONS = 2
#: Frames the tests evaluate the animation at (the first, the last, some between).
CHECK_FRAMES = (0, 1, 37, 64, 90)
TOL = 1e-4

_COMPONENTS = {5126: np.float32, 5125: np.uint32, 5123: np.uint16, 5121: np.uint8}
_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


# --------------------------------------------------------------------------------------------
# An independent reader


@dataclass
class Glb:
    """A parsed .glb: its JSON and its BIN chunk."""

    doc: dict[str, Any]
    binary: bytes
    chunks: list[tuple[int, int, int]]  # (offset, length, type) of every chunk

    def accessor(self, index: int) -> NDArray[Any]:
        """Accessor ``index`` as ``(count, components)`` (MAT4 as 16 column-major values)."""
        acc = self.doc["accessors"][index]
        view = self.doc["bufferViews"][acc["bufferView"]]
        assert "byteStride" not in view
        dtype = np.dtype(_COMPONENTS[acc["componentType"]]).newbyteorder("<")
        n = _SIZES[acc["type"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        length = acc["count"] * n * dtype.itemsize
        assert start + length <= view.get("byteOffset", 0) + view["byteLength"]
        data = np.frombuffer(self.binary, dtype=dtype, count=acc["count"] * n, offset=start)
        return data.reshape(acc["count"], n)

    def matrices(self, index: int) -> Array:
        """A MAT4 accessor as ``(count, 4, 4)`` row-major matrices."""
        return np.swapaxes(self.accessor(index).reshape(-1, 4, 4), 1, 2).astype(np.float64)

    def node_index(self, name: str) -> int:
        names = [n.get("name") for n in self.doc["nodes"]]
        assert names.count(name) == 1, f"node {name!r} appears {names.count(name)} times"
        return names.index(name)


def read_glb(data: bytes) -> Glb:
    magic, version, total = struct.unpack_from("<III", data, 0)
    assert magic == 0x46546C67 and version == 2 and total == len(data)
    chunks = []
    offset = 12
    while offset < len(data):
        length, kind = struct.unpack_from("<II", data, offset)
        chunks.append((offset + 8, length, kind))
        offset += 8 + length
    assert offset == len(data)
    (j_off, j_len, j_type), (b_off, b_len, b_type) = chunks
    assert j_type == 0x4E4F534A and b_type == 0x004E4942
    doc = json.loads(data[j_off : j_off + j_len].decode("utf-8"))
    return Glb(doc, data[b_off : b_off + b_len], chunks)


def quat_matrix(q: Array) -> Array:
    """``(..., 3, 3)`` of unit quaternions ``(..., 4)`` (x, y, z, w)."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def trs(translation: Any, rotation: Any, scale: Any = (1.0, 1.0, 1.0)) -> Array:
    m = np.eye(4)
    m[:3, :3] = quat_matrix(np.asarray(rotation)) * np.asarray(scale)
    m[:3, 3] = translation
    return m


def world_matrices(glb: Glb, k: int) -> Array:
    """``(nodes, 4, 4)`` every node's world transform at keyframe ``k`` of the animation
    (a LINEAR sampler at its k-th input time gives its k-th output)."""
    nodes = glb.doc["nodes"]
    values: list[dict[str, Any]] = [
        {
            "translation": n.get("translation", [0.0, 0.0, 0.0]),
            "rotation": n.get("rotation", [0.0, 0.0, 0.0, 1.0]),
            "scale": n.get("scale", [1.0, 1.0, 1.0]),
        }
        for n in nodes
    ]
    (animation,) = glb.doc["animations"]
    for channel in animation["channels"]:
        sampler = animation["samplers"][channel["sampler"]]
        out = glb.accessor(sampler["output"])
        values[channel["target"]["node"]][channel["target"]["path"]] = out[k]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}
    world: dict[int, Array] = {}

    def get(i: int) -> Array:
        if i not in world:
            assert "matrix" not in nodes[i]
            local = trs(**values[i])
            world[i] = local if i not in parent else get(parent[i]) @ local
        return world[i]

    return np.stack([get(i) for i in range(len(nodes))])


def skinned_positions(glb: Glb, node: int, k: int, worlds: Array) -> Array:
    """``(V, 3)`` the skinned vertices of ``node``'s mesh (all primitives) at keyframe ``k``."""
    n = glb.doc["nodes"][node]
    skin = glb.doc["skins"][n["skin"]]
    joint_m = worlds[skin["joints"]] @ glb.matrices(skin["inverseBindMatrices"])
    out = []
    for prim in glb.doc["meshes"][n["mesh"]]["primitives"]:
        a = prim["attributes"]
        pos = glb.accessor(a["POSITION"]).astype(np.float64)
        joints = glb.accessor(a["JOINTS_0"]).astype(np.int_)
        weights = glb.accessor(a["WEIGHTS_0"]).astype(np.float64)
        skin_m = np.einsum("vi,vijk->vjk", weights, joint_m[joints])
        out.append(np.einsum("vij,vj->vi", skin_m[:, :3, :3], pos) + skin_m[:, :3, 3])
    return np.concatenate(out)


# --------------------------------------------------------------------------------------------
# A run of two lions


@dataclass
class Run:
    director: Director
    poses: list[PoseBatch]  # the director's frames
    animation: gltf.GltfAnimation
    data: bytes
    glb: Glb
    _worlds: dict[int, Array] = field(default_factory=dict)

    def worlds(self, k: int) -> Array:
        """:func:`world_matrices` at keyframe ``k`` (computed once)."""
        if k not in self._worlds:
            self._worlds[k] = world_matrices(self.glb, k)
        return self._worlds[k]


@functools.cache
def _costume(lion: int) -> SkinnedMesh:
    return costume_model(palette_for(lion))


@functools.cache
def _head_model(lion: int) -> LionHeadModel:
    return lion_head_model(palette_for(lion))


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    director = Director(default_starts(LIONS))
    commands, _ = script_commands([load_play(PLAY)], range(LIONS), PlaySettings())
    director.schedule(commands)
    recorder = gltf.GltfRecorder(director.dancers)
    poses = []
    for k in range(round(SECONDS * FPS) + 1):
        frame = director.advance(k / FPS)
        recorder.add(frame.t, frame.poses)
        poses.append(frame.poses)
    animation = recorder.animation()
    path = tmp_path_factory.mktemp("gltf") / "run.glb"
    gltf.write_glb(path, director.body, director.dancers, animation)
    data = path.read_bytes()
    return Run(director, poses, animation, data, read_glb(data))


def test_header_and_chunks(run: Run) -> None:
    data = run.data
    assert len(data) % 4 == 0
    (j_off, j_len, _), (b_off, b_len, _) = run.glb.chunks
    assert j_off == 20 and j_len % 4 == 0 and b_off % 4 == 0 and b_len % 4 == 0
    text = data[j_off : j_off + j_len]
    content = text.rstrip(b" ")
    assert content.endswith(b"}") and len(text) - len(content) < 4  # padded with spaces
    json.loads(content)
    doc = run.glb.doc
    assert doc["asset"]["version"] == "2.0"
    (buffer,) = doc["buffers"]
    assert "uri" not in buffer
    assert buffer["byteLength"] <= b_len < buffer["byteLength"] + 4
    assert doc["scene"] == 0 and len(doc["scenes"]) == 1


def test_buffer_views_are_aligned_and_disjoint(run: Run) -> None:
    views = run.glb.doc["bufferViews"]
    spans = sorted((v["byteOffset"], v["byteOffset"] + v["byteLength"]) for v in views)
    for (_, end), (start, _) in itertools.pairwise(spans):
        assert start >= end
    assert all(start % 4 == 0 for start, _ in spans)
    assert spans[-1][1] <= run.glb.doc["buffers"][0]["byteLength"]
    # the padding between views is zeros
    used = np.zeros(len(run.glb.binary), dtype=bool)
    for start, end in spans:
        used[start:end] = True
    assert not np.frombuffer(run.glb.binary, np.uint8)[~used].any()


def test_every_accessor_count_and_bounds(run: Run) -> None:
    glb = run.glb
    for i, acc in enumerate(glb.doc["accessors"]):
        view = glb.doc["bufferViews"][acc["bufferView"]]
        itemsize = np.dtype(_COMPONENTS[acc["componentType"]]).itemsize
        assert acc["count"] * _SIZES[acc["type"]] * itemsize == view["byteLength"]
        data = glb.accessor(i)
        assert acc["count"] == data.shape[0] > 0
        assert acc["min"] == data.min(axis=0).tolist(), f"accessor {i} min"
        assert acc["max"] == data.max(axis=0).tolist(), f"accessor {i} max"


def test_vertex_and_index_accessors(run: Run) -> None:
    glb = run.glb
    for mesh in glb.doc["meshes"]:
        for prim in mesh["primitives"]:
            a = prim["attributes"]
            count = glb.doc["accessors"][a["POSITION"]]["count"]
            assert all(glb.doc["accessors"][i]["count"] == count for i in a.values())
            normals = glb.accessor(a["NORMAL"]).astype(np.float64)
            np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-5)
            indices = glb.accessor(prim["indices"])
            assert indices.max() < count and indices.shape[0] % 3 == 0
            assert prim.get("mode", 4) == 4
            if "WEIGHTS_0" in a:
                w = glb.accessor(a["WEIGHTS_0"]).astype(np.float64)
                np.testing.assert_allclose(w.sum(axis=1), 1.0, atol=1e-6)
                assert np.all(glb.accessor(a["JOINTS_0"])[w == 0.0] == 0)


def test_times_and_samplers(run: Run) -> None:
    glb = run.glb
    (animation,) = glb.doc["animations"]
    inputs = {s["input"] for s in animation["samplers"]}
    assert len(inputs) == 1
    times = glb.accessor(inputs.pop())[:, 0]
    np.testing.assert_array_equal(times, run.animation.times.astype(np.float32))
    assert np.all(np.diff(times) > 0)
    assert {s["interpolation"] for s in animation["samplers"]} == {"LINEAR"}
    targets = [(c["target"]["node"], c["target"]["path"]) for c in animation["channels"]]
    assert len(set(targets)) == len(targets)
    for channel in animation["channels"]:
        out = glb.accessor(animation["samplers"][channel["sampler"]]["output"])
        assert out.shape[0] == times.shape[0]
        if channel["target"]["path"] == "rotation":
            q = out.astype(np.float64)
            np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-6)
            assert np.all(np.sum(q[1:] * q[:-1], axis=1) >= 0.0), "hemisphere flips"


def test_dancer_skeletons(run: Run) -> None:
    glb = run.glb
    nodes = glb.doc["nodes"]
    scene_roots = set(glb.doc["scenes"][0]["nodes"])
    for d in run.director.dancers:
        idx = [glb.node_index(f"lion{d.lion}_{d.role}.{name}") for name in JOINTS]
        for j, p in enumerate(PARENTS):
            if p >= 0:
                assert idx[j] in nodes[idx[p]]["children"]
                np.testing.assert_allclose(
                    nodes[idx[j]]["translation"], run.director.body.offsets[j], atol=1e-7
                )
        group = glb.node_index(f"lion{d.lion}")
        assert idx[0] in nodes[group]["children"] and group in scene_roots


def test_skins_joints_and_inverse_binds(run: Run) -> None:
    glb = run.glb
    body = run.director.body
    nodes = glb.doc["nodes"]
    scene_roots = glb.doc["scenes"][0]["nodes"]
    for d in run.director.dancers:
        holder = nodes[glb.node_index(f"lion{d.lion}_{d.role}.body")]
        assert glb.node_index(f"lion{d.lion}_{d.role}.body") in scene_roots
        assert not {"translation", "rotation", "scale", "matrix"} & set(holder)
        skin = glb.doc["skins"][holder["skin"]]
        assert skin["joints"] == [glb.node_index(f"lion{d.lion}_{d.role}.{n}") for n in JOINTS]
        ibm = glb.matrices(skin["inverseBindMatrices"])
        assert ibm.shape == (len(JOINTS), 4, 4)
        np.testing.assert_allclose(
            ibm @ gltf.rest_world(body), np.tile(np.eye(4), (len(JOINTS), 1, 1)), atol=1e-6
        )


@pytest.mark.parametrize("k", CHECK_FRAMES)
def test_joints_follow_the_director(run: Run, k: int) -> None:
    glb = run.glb
    worlds = run.worlds(k)
    for d in run.director.dancers:
        idx = [glb.node_index(f"lion{d.lion}_{d.role}.{name}") for name in JOINTS]
        np.testing.assert_allclose(
            worlds[idx, :3, 3], run.poses[k].positions[d.id], atol=TOL, rtol=0
        )
        np.testing.assert_allclose(worlds[idx, :3, :3], run.poses[k].world[d.id], atol=TOL, rtol=0)


@pytest.mark.parametrize("k", CHECK_FRAMES[::2])
def test_skinned_bodies_ride_their_joints(run: Run, k: int) -> None:
    glb = run.glb
    body = run.director.body
    worlds = run.worlds(k)
    pose = run.poses[k]
    seg = segment_matrices(pose.positions, pose.world)  # (N, S, 4, 4)
    for d in run.director.dancers:
        expected = np.concatenate(
            [
                segment_mesh(s, body).transformed(seg[d.id, i]).positions
                for i, s in enumerate(SEGMENTS)
            ]
        )
        got = skinned_positions(glb, glb.node_index(f"lion{d.lion}_{d.role}.body"), k, worlds)
        np.testing.assert_allclose(got, expected, atol=TOL, rtol=0)


def test_body_colours_and_material(run: Run) -> None:
    glb = run.glb
    body = run.director.body
    for lion in range(LIONS):
        holder = glb.doc["nodes"][glb.node_index(f"lion{lion}_head.body")]
        (prim,) = glb.doc["meshes"][holder["mesh"]]["primitives"]
        expected = np.concatenate(
            [
                np.tile(segment_colour(s, palette_for(lion)), (segment_mesh(s, body).vertices, 1))
                for s in SEGMENTS
            ]
        )
        colours = glb.accessor(prim["attributes"]["COLOR_0"])
        np.testing.assert_allclose(colours, expected, atol=1e-7)
        pbr = glb.doc["materials"][prim["material"]]["pbrMetallicRoughness"]
        assert pbr["metallicFactor"] == 0.0 and pbr["roughnessFactor"] == pytest.approx(0.8)


def _heads(run: Run) -> NDArray[np.int_]:
    return np.array([d.id for d in run.director.dancers if d.role == "head"])


def _rows(a: Array) -> Array:
    """Rows of ``a (V, 3)`` in lexicographic order (to compare vertex sets)."""
    return a[np.lexsort(a.T[::-1])]


def _moved(m: Array, points: Array) -> Array:
    return np.asarray(points, np.float64) @ m[:3, :3].T + m[:3, 3]


@pytest.mark.parametrize("k", CHECK_FRAMES)
def test_lion_heads_sit_where_they_are_held(run: Run, k: int) -> None:
    glb = run.glb
    worlds = run.worlds(k)
    pose = run.poses[k]
    heads = _heads(run)
    expected = head_matrices(pose, heads)
    for lion, dancer in enumerate(heads):
        node = glb.node_index(f"lion{lion}_lion_head")
        assert node in glb.doc["nodes"][glb.node_index(f"lion{lion}")]["children"]
        np.testing.assert_allclose(worlds[node, :3, 3], pose.held_at[dancer], atol=TOL, rtol=0)
        np.testing.assert_allclose(worlds[node], expected[lion], atol=TOL, rtol=0)


@pytest.mark.parametrize("k", CHECK_FRAMES)
def test_jaw_and_eyelids_turn_with_the_expression(run: Run, k: int) -> None:
    glb = run.glb
    worlds = run.worlds(k)
    pose = run.poses[k]
    heads = _heads(run)
    head_world = head_matrices(pose, heads)
    blink, mouth = expression(float(run.animation.times[k]), pose, heads)
    for lion in range(LIONS):
        model = _head_model(lion)
        for part_name, part, amount in (
            ("jaw", model.jaw, mouth),
            ("eyelids", model.eyelids, blink),
        ):
            node = glb.node_index(f"lion{lion}_lion_head.{part_name}")
            assert node in glb.doc["nodes"][glb.node_index(f"lion{lion}_lion_head")]["children"]
            expected = head_world[lion] @ hinge_matrix(part, amount[lion : lion + 1])[0]
            (prim,) = glb.doc["meshes"][glb.doc["nodes"][node]["mesh"]]["primitives"]
            got = _moved(worlds[node], glb.accessor(prim["attributes"]["POSITION"]))
            np.testing.assert_allclose(got, _moved(expected, part.mesh.positions), atol=TOL, rtol=0)


def test_hinge_channels_follow_the_expression_every_frame(run: Run) -> None:
    glb = run.glb
    heads = _heads(run)
    (animation,) = glb.doc["animations"]
    amounts = np.array(
        [expression(float(t), run.poses[k], heads) for k, t in enumerate(run.animation.times)]
    )  # (F, 2, L): blink, mouth
    for lion in range(LIONS):
        model = _head_model(lion)
        for part_name, part, amount in (
            ("jaw", model.jaw, amounts[:, 1, lion]),
            ("eyelids", model.eyelids, amounts[:, 0, lion]),
        ):
            node = glb.node_index(f"lion{lion}_lion_head.{part_name}")
            (channel,) = [c for c in animation["channels"] if c["target"]["node"] == node]
            assert channel["target"]["path"] == "rotation"
            q = glb.accessor(animation["samplers"][channel["sampler"]]["output"])
            q = q.astype(np.float64)
            # a turn about the hinge's axis by amount * max_angle
            np.testing.assert_allclose(np.cross(q[:, :3], part.axis), 0.0, atol=1e-6)
            angle = 2.0 * np.arctan2(q[:, :3] @ part.axis, q[:, 3])
            expected = np.clip(amount, 0.0, 1.0) * part.max_angle
            np.testing.assert_allclose(angle, expected, atol=1e-5)
    assert np.ptp(amounts[:, 1]) > 0.02, "the mouth never moves in the run"


def test_lion_head_shell_and_its_mirror(run: Run, k: int = 45) -> None:
    glb = run.glb
    worlds = run.worlds(k)
    for lion in range(LIONS):
        model = _head_model(lion)
        node = glb.node_index(f"lion{lion}_lion_head")
        prims = glb.doc["meshes"][glb.doc["nodes"][node]["mesh"]]["primitives"]
        positions = np.concatenate(
            [glb.accessor(p["attributes"]["POSITION"]) for p in prims]
        ).astype(np.float64)
        np.testing.assert_array_equal(_rows(positions), _rows(model.shell.positions))
        materials = [glb.doc["materials"][p["material"]]["pbrMetallicRoughness"] for p in prims]
        assert [m["metallicFactor"] for m in materials] == [0.0, 1.0]
        mirror = glb.accessor(prims[1]["attributes"]["COLOR_0"])
        np.testing.assert_allclose(mirror, np.tile(MIRROR, (mirror.shape[0], 1)), atol=1e-7)
        assert np.isfinite(_moved(worlds[node], positions)).all()


def test_costume_skins(run: Run) -> None:
    glb = run.glb
    nodes = glb.doc["nodes"]
    scene_roots = glb.doc["scenes"][0]["nodes"]
    parent = {c: i for i, n in enumerate(nodes) for c in n.get("children", [])}

    def ancestors(i: int) -> list[int]:
        return [i, *ancestors(parent[i])] if i in parent else [i]

    for lion in range(LIONS):
        model = _costume(lion)
        node = glb.node_index(f"lion{lion}_costume")
        holder = nodes[node]
        assert node in scene_roots
        assert not {"translation", "rotation", "scale", "matrix"} & set(holder)
        skin_ = glb.doc["skins"][holder["skin"]]
        names = [nodes[j]["name"] for j in skin_["joints"]]
        assert names == [f"lion{lion}_{j}" for j in COSTUME_JOINTS]
        assert all(skin_["skeleton"] in ancestors(j) for j in skin_["joints"])
        np.testing.assert_allclose(
            glb.matrices(skin_["inverseBindMatrices"]), model.inverse_bind, atol=1e-6, rtol=1e-6
        )
        (prim,) = glb.doc["meshes"][holder["mesh"]]["primitives"]
        a = prim["attributes"]
        np.testing.assert_array_equal(glb.accessor(a["POSITION"]), model.mesh.positions)
        np.testing.assert_array_equal(glb.accessor(a["COLOR_0"]), model.mesh.colours)
        np.testing.assert_array_equal(glb.accessor(a["WEIGHTS_0"]), model.weights)
        used = model.weights > 0
        np.testing.assert_array_equal(glb.accessor(a["JOINTS_0"])[used], model.influences[used])


@pytest.mark.parametrize("k", CHECK_FRAMES)
def test_costume_follows_the_lion(run: Run, k: int) -> None:
    glb = run.glb
    worlds = run.worlds(k)
    pose = run.poses[k]
    joint_m = costume_joint_matrices(pose, _heads(run))  # (L, K, 4, 4)
    for lion in range(LIONS):
        node = glb.node_index(f"lion{lion}_costume")
        joints = glb.doc["skins"][glb.doc["nodes"][node]["skin"]]["joints"]
        np.testing.assert_allclose(worlds[joints], joint_m[lion], atol=TOL, rtol=0)
        expected, _ = skin(_costume(lion), joint_m[lion : lion + 1])
        got = skinned_positions(glb, node, k, worlds)
        np.testing.assert_allclose(got, expected[0], atol=TOL, rtol=0)


def test_same_input_same_bytes(run: Run, tmp_path: Path) -> None:
    body, dancers = run.director.body, run.director.dancers
    path = tmp_path / "again.glb"
    gltf.write_glb(path, body, dancers, run.animation)
    assert path.read_bytes() == run.data
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again.glb"]


def test_quaternions_match_their_matrices() -> None:
    rng = np.random.default_rng(5)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    # near and at 180 degrees (w ~ 0), and the identity
    q[:20, 3] = rng.uniform(-1e-7, 1e-7, 20)
    q[:20] /= np.linalg.norm(q[:20], axis=1, keepdims=True)
    q[20] = [0.0, 0.0, 0.0, 1.0]
    m = quat_matrix(q)
    got = gltf.quaternions(m)
    np.testing.assert_allclose(np.linalg.norm(got, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_matrix(got), m, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(got * q, axis=1)), 1.0, atol=1e-12)


def test_continuous_keeps_one_hemisphere() -> None:
    rng = np.random.default_rng(6)
    angle = np.linspace(0.0, 6 * np.pi, 200)
    axis = np.array([0.3, 0.9, -0.3]) / np.linalg.norm([0.3, 0.9, -0.3])
    q = np.concatenate([np.sin(angle / 2)[:, None] * axis, np.cos(angle / 2)[:, None]], 1)
    q *= rng.choice([-1.0, 1.0], size=(200, 1))
    out = gltf.continuous(q[:, None, :])[:, 0]
    np.testing.assert_allclose(np.abs(np.sum(out * q, axis=1)), 1.0, atol=1e-12)
    assert np.all(np.sum(out[1:] * out[:-1], axis=1) > 0.0) and out[0, 3] >= 0.0


def test_bad_input_is_refused(run: Run, tmp_path: Path) -> None:
    body, dancers, anim = run.director.body, run.director.dancers, run.animation
    with pytest.raises(ValueError, match="no frames"):
        gltf.GltfRecorder(dancers).animation()
    with pytest.raises(ValueError, match="the troupe has"):
        gltf.GltfRecorder(dancers[:2]).add(0.0, run.poses[0])
    lonely = (Dancer(0, 0, "head"),)
    with pytest.raises(ValueError, match="has 4 dancers in 2 lions, got 1"):
        gltf.format_glb(body, lonely, anim)
    shifted = tuple(Dancer(d.id + 1, d.lion, d.role) for d in dancers)
    with pytest.raises(ValueError, match="dancers must be rows"):
        gltf.format_glb(body, shifted, anim)
    swapped = tuple(Dancer(d.id, d.lion, "head") for d in dancers)
    with pytest.raises(ValueError, match="one head and one tail"):
        gltf.format_glb(body, swapped, anim)
    frozen = replace(anim, times=np.zeros_like(anim.times))
    with pytest.raises(ValueError, match="increase strictly"):
        gltf.format_glb(body, dancers, frozen)
    with pytest.raises(ValueError, match=r"animation.local must have shape"):
        gltf.format_glb(body, dancers, replace(anim, local=anim.local[:, :, :3]))
    with pytest.raises(ValueError, match="finite"):
        gltf.format_glb(body, dancers, replace(anim, root=anim.root * np.nan))
    scaled = anim.head.copy()
    scaled[:, :, :3, :3] *= 2.0
    with pytest.raises(ValueError, match="must be rigid"):
        gltf.format_glb(body, dancers, replace(anim, head=scaled))
    path = tmp_path / "kept.glb"
    path.write_bytes(b"old")
    with pytest.raises(ValueError):
        gltf.write_glb(path, body, lonely, anim)
    assert path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kept.glb"]


def test_derived_costume_nodes(run: Run) -> None:
    """Each lion's costume influences that are no dancer's joint are animated nodes under its
    group, their world transforms :func:`derived_matrices` at every checked frame."""
    glb = run.glb
    nodes = glb.doc["nodes"]
    animated = {
        (c["target"]["node"], c["target"]["path"]) for c in glb.doc["animations"][0]["channels"]
    }
    for k in CHECK_FRAMES:
        derived = derived_matrices(run.poses[k], _heads(run))
        for lion in range(LIONS):
            group = glb.node_index(f"lion{lion}")
            for d, name in enumerate(DERIVED_JOINTS):
                node = glb.node_index(f"lion{lion}_{name}")
                assert node in nodes[group]["children"] and "mesh" not in nodes[node]
                assert {(node, "translation"), (node, "rotation")} <= animated
                np.testing.assert_allclose(run.worlds(k)[node], derived[lion, d], atol=TOL, rtol=0)
