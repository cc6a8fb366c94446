# blender_gltf_check.py: does Blender's own glTF importer see the motion bvhtok exported? Imports a
# GLB written by `bench_export --blender-check DIR` with Blender's bundled importer
# (bpy.ops.import_scene.gltf, default options), poses the armature at each checked frame and compares
# every bone's world head position with bvhtok's FK in DIR/expected.json (glTF metres, Y up). Prints
# per frame the max and mean distance, then `blender_gltf_max_error_m=<value>`; exits non-zero when
# that exceeds 1e-4 m or fewer than 95 % of the expected nodes have a bone of the same name.
#
#   blender -b --factory-startup --python-exit-code 1 -P bench/blender_gltf_check.py -- DIR/clip.glb DIR/expected.json
#       [--bone-heuristic BLENDER|TEMPERANCE|FORTUNE] [--no-guess-bind-pose]   (importer options, to compare)
#
# Usually run through bench/bench_gltf_blender.sh.
#
# What the script relies on, as Blender 3.4's importer (io_scene_gltf2) does it:
# - key times: a key at t seconds lands on Blender frame t * scene.render.fps (the integer fps only,
#   fps_base ignored), read at import time. The script sets render.fps to the clip's rate rounded
#   (and fps_base to make the exact rate) before importing, then evaluates each BVH frame f at the
#   frame of its own key, read back from the imported action, as frame + subframe (a 120.0005 fps
#   CMU clip's keys are not on whole frames). That key frame is checked against f / fps * render.fps.
# - axes: glTF (x, y, z) becomes Blender (x, -z, y) (unit scale 1), so glTF = (bx, bz, -by).
# - names: a bone gets its node's name; Blender cuts names to 63 bytes and makes duplicates unique
#   (".001"), so nodes whose bone is not found under their own name are counted as unmatched.
import json
import math
import sys

import bpy
import numpy

# Debian's Blender 3.4 runs its bundled importer on the system's NumPy (1.24 in bookworm), which has
# dropped the np.bool alias that importer still uses when it reads normals (gltf2_blender_mesh.py,
# set_poly_smoothing): without this, importing any mesh fails with "module 'numpy' has no attribute 'bool'".
if "bool" not in numpy.__dict__:
    numpy.bool = bool

MAX_ERROR_M = 1e-4
MIN_MATCHED_FRACTION = 0.95


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    usage = ("usage: blender -b --factory-startup --python-exit-code 1 -P blender_gltf_check.py -- "
             "CLIP.glb EXPECTED.json [--bone-heuristic NAME] [--no-guess-bind-pose]")
    positional, importer_options = [], {}
    i = 0
    while i < len(argv):
        if argv[i] == "--bone-heuristic" and i + 1 < len(argv):
            importer_options["bone_heuristic"] = argv[i + 1]
            i += 2
        elif argv[i] == "--no-guess-bind-pose":
            importer_options["guess_original_bind_pose"] = False
            i += 1
        elif not argv[i].startswith("--"):
            positional.append(argv[i])
            i += 1
        else:
            raise SystemExit(usage)
    if len(positional) != 2:
        raise SystemExit(usage)
    return positional[0], positional[1], importer_options


def import_clip(glb_path, clip_fps, importer_options):
    """Empties the scene, sets its frame rate to the clip's, imports the GLB; returns the armature."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = max(1, round(clip_fps))
    scene.render.fps_base = scene.render.fps / clip_fps  # the exact rate; the importer reads only render.fps
    result = bpy.ops.import_scene.gltf(filepath=glb_path, **importer_options)
    if result != {"FINISHED"}:
        raise RuntimeError("the glTF importer failed: %s" % result)
    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise RuntimeError("expected one armature, the import made %d" % len(armatures))
    return scene, armatures[0]


def key_frames(armature):
    """Blender frame of every key of the imported animation (all its channels share the glTF input)."""
    action = armature.animation_data.action if armature.animation_data else None
    if action is None or not action.fcurves:
        raise RuntimeError("the armature has no active action: the animation was not imported")
    counts = {len(c.keyframe_points) for c in action.fcurves}
    if len(counts) != 1:
        raise RuntimeError("the animation's curves have different key counts: %s" % sorted(counts))
    return [k.co[0] for k in action.fcurves[0].keyframe_points]


def blender_to_gltf(v):
    return (v[0], v[2], -v[1])


def main():
    glb_path, expected_path, importer_options = parse_args()
    with open(expected_path) as f:
        expected = json.load(f)
    clip_fps = expected["fps"]
    scene, armature = import_clip(glb_path, clip_fps, importer_options)
    print("blender_gltf_check: Blender %s, importer options %s, scene %d fps (fps_base %.9g), clip %.9g fps"
          % (bpy.app.version_string, importer_options or "default", scene.render.fps, scene.render.fps_base, clip_fps))

    keys = key_frames(armature)
    # Frame mapping: BVH frame f is keyed at f / fps seconds, hence Blender frame f / fps * render.fps.
    worst_key_offset = 0.0
    for f in expected["frames"]:
        if f >= len(keys):
            raise RuntimeError("BVH frame %d has no key: the animation has %d" % (f, len(keys)))
        worst_key_offset = max(worst_key_offset, abs(keys[f] - f / clip_fps * scene.render.fps))
    print("blender_gltf_check: %d keys, key of BVH frame f at Blender frame f * %.9g (first %.6f, last %.6f); "
          "largest offset from f / fps * render.fps over the checked frames: %.3g frames"
          % (len(keys), scene.render.fps / clip_fps, keys[0], keys[-1], worst_key_offset))
    if worst_key_offset > 1e-3:
        raise RuntimeError("the importer does not key BVH frame f at f / fps * render.fps")

    expected_names = list(expected["positions"][str(expected["frames"][0])].keys())
    bones = armature.pose.bones
    matched = [n for n in expected_names if n in bones]
    unmatched = [n for n in expected_names if n not in bones]
    print("blender_gltf_check: matched bones %d of %d expected nodes (armature has %d bones)%s"
          % (len(matched), len(expected_names), len(bones),
             "; unmatched: " + ", ".join(unmatched[:10]) + (" ..." if len(unmatched) > 10 else "") if unmatched else ""))

    overall_max = 0.0
    for f in expected["frames"]:
        whole = math.floor(keys[f])
        scene.frame_set(whole, subframe=keys[f] - whole)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        posed = armature.evaluated_get(depsgraph)
        distances = []
        for name in matched:
            head = blender_to_gltf(posed.matrix_world @ posed.pose.bones[name].head)
            want = expected["positions"][str(f)][name]
            distances.append((math.dist(head, want), name))
        frame_max, worst_bone = max(distances)
        frame_mean = sum(d for d, _ in distances) / len(distances)
        overall_max = max(overall_max, frame_max)
        print("blender_gltf_check: frame %d (Blender frame %.6f): max %.3g m (%s), mean %.3g m over %d bones"
              % (f, keys[f], frame_max, worst_bone, frame_mean, len(distances)))

    matched_fraction = len(matched) / len(expected_names) if expected_names else 0.0
    print("blender_gltf_matched_bones=%d/%d" % (len(matched), len(expected_names)))
    print("blender_gltf_max_error_m=%.6g" % overall_max)
    passed = overall_max <= MAX_ERROR_M and matched_fraction >= MIN_MATCHED_FRACTION
    print("blender_gltf_check=%s" % ("PASS" if passed else "FAIL"))
    if not passed:
        raise SystemExit(1)


main()
