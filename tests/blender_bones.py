"""Blender's side of the Blender import test: run by the Python that has ``bpy`` (Blender 4.5
as a module, in ``.cache/blender/``), never by the project's own interpreter.

    python tests/blender_bones.py REQUEST.json RESULT.json

``REQUEST.json`` lists the files to import, in order:
``[{"path": "run-0-head.bvh", "importer": "bvh", "options": {...}, "frames": [1, 11, ...]}]``.
For each one Blender starts again from factory settings with an empty scene, imports the file
with its own operator (``importer`` ``bvh``: ``bpy.ops.import_anim.bvh``; ``gltf``:
``bpy.ops.import_scene.gltf``) given ``options`` as keyword arguments, then sets the scene to
each of ``frames`` (scene frames, a fraction being a subframe) and reads every bone of every
armature the import made.

``RESULT.json``: one entry per request, ``{"path", "fps", "frame_start", "frame_end",
"bones": {name: {"head": [[x, y, z], ...], "tail": [...]}}}``, a position per frame asked for:
the bone's head and tail in world space (``armature.matrix_world @ pose_bone.head``), Blender
units (metres with the importers' scale), z up. The result goes to a file, not stdout, because
the importers print progress there.
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import bpy

IMPORTERS = {
    "bvh": lambda path, options: bpy.ops.import_anim.bvh(filepath=path, **options),
    "gltf": lambda path, options: bpy.ops.import_scene.gltf(filepath=path, **options),
}


def _bones(frames: list[float]) -> dict[str, dict[str, list[list[float]]]]:
    scene = bpy.context.scene
    armatures = [ob for ob in scene.objects if ob.type == "ARMATURE"]
    bones: dict[str, dict[str, list[list[float]]]] = {}
    for ob in armatures:
        for pb in ob.pose.bones:
            if pb.name in bones:
                raise SystemExit(f"bone {pb.name!r} is in two armatures")
            bones[pb.name] = {"head": [], "tail": []}
    for frame in frames:
        whole = math.floor(frame)
        scene.frame_set(whole, subframe=frame - whole)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for ob in armatures:
            evaluated = ob.evaluated_get(depsgraph)
            world = evaluated.matrix_world
            for pb in evaluated.pose.bones:
                bones[pb.name]["head"].append(list(world @ pb.head))
                bones[pb.name]["tail"].append(list(world @ pb.tail))
    return bones


def _import(request: dict[str, Any]) -> dict[str, Any]:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    result = IMPORTERS[request["importer"]](request["path"], request.get("options", {}))
    if result != {"FINISHED"}:
        raise SystemExit(f"{request['path']}: the importer returned {result}")
    scene = bpy.context.scene
    return {
        "path": request["path"],
        "fps": scene.render.fps / scene.render.fps_base,
        "frame_start": scene.frame_start,
        "frame_end": scene.frame_end,
        "bones": _bones([float(f) for f in request["frames"]]),
    }


def main(argv: list[str]) -> None:
    request_path, result_path = argv
    with open(request_path, encoding="utf-8") as f:
        requests = json.load(f)
    results = [_import(r) for r in requests]
    with open(result_path, "w", encoding="utf-8") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main(sys.argv[1:])
