# blender_video_render.py: how long Blender takes per video frame when it renders a BVH the way GENEA's
# visualiser (github.com/TeoNikolov/genea_visualizer, blender_render_2022.py) does: the BVH imported with
# bpy.ops.import_anim.bvh (global scale 0.01, forward -Z, no fps scaling), the Workbench engine with MATCAP
# lighting and FXAA, an H.264 MP4 through Blender's FFmpeg output with the speech as a sequencer sound strip,
# a floor plane, a fixed camera. GENEA skins its own character mesh to the bones; here every bone gets an
# octahedron per link (the armature's OCTAHEDRAL display shape, as a mesh: Workbench's final render does not
# draw armatures), all in one mesh deformed by the armature (one vertex group per bone), which is about the
# work of a low-poly skinned character. Renders frames 1..FRAMES at 1280x720, 30 fps, and prints the wall time per
# frame: the whole render call over FRAMES, the median interval between finished frames (steady state), and
# the process's CPU time (all threads) over FRAMES.
#
#   blender -b --factory-startup --python-exit-code 1 -P bench/blender_video_render.py -- CLIP.bvh SPEECH.wav OUT.mp4 FRAMES
#
# Usually run through bench/bench_video_blender.sh. Key lines: blender_seconds_per_frame=<s>,
# blender_steady_seconds_per_frame=<s>, blender_cpu_seconds_per_frame=<s>, blender_render_seconds=<s>,
# blender_frames=<n>.
import builtins
import math
import os
import statistics
import sys
import time

import bpy
import numpy
from mathutils import Matrix, Vector

# Debian's Blender 3.4 runs its bundled add-ons on the system's NumPy (1.24 in bookworm), which has dropped
# the np.bool alias some of them still use; harmless when unused.
if "bool" not in numpy.__dict__:
    numpy.bool = bool


def open_without_universal_newlines(file, mode="r", *args, **kwargs):
    return builtins.open(file, mode.replace("U", ""), *args, **kwargs)


def patch_bvh_importer():
    """Debian's Blender 3.4 runs its bundled BVH importer on the system's Python 3.11, which has removed the
    'U' open mode that importer still uses (io_anim_bvh/import_bvh.py, read_bvh: open(file_path, 'rU')):
    without this, every import fails with "ValueError: invalid mode: 'rU'". Shadows open() in that module only."""
    import io_anim_bvh.import_bvh
    io_anim_bvh.import_bvh.open = open_without_universal_newlines

WIDTH, HEIGHT, FPS = 1280, 720, 30


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 4 or not argv[3].isdigit() or int(argv[3]) < 1:
        raise SystemExit("usage: blender -b --factory-startup --python-exit-code 1 -P blender_video_render.py -- "
                         "CLIP.bvh SPEECH.wav OUT.mp4 FRAMES")
    return argv[0], argv[1], argv[2], int(argv[3])


def import_bvh(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    patch_bvh_importer()
    result = bpy.ops.import_anim.bvh(filepath=path, axis_forward="-Z", axis_up="Y", use_fps_scale=False,
                                     update_scene_fps=True, update_scene_duration=True, global_scale=0.01)
    if result != {"FINISHED"}:
        raise RuntimeError("the BVH importer failed: %s" % result)
    armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise RuntimeError("expected one armature, the import made %d" % len(armatures))
    armature = armatures[0]
    armature.data.display_type = "OCTAHEDRAL"
    return armature


def octahedron(head, tail):
    """The six corners of Blender's OCTAHEDRAL bone shape from `head` to `tail`: the waist a tenth of the way
    along, its half-width a tenth of the length."""
    axis = tail - head
    side = axis.orthogonal().normalized() * 0.1 * axis.length
    other = axis.cross(side).normalized() * 0.1 * axis.length
    waist = head + axis * 0.1
    return [head, waist + side, waist + other, waist - side, waist - other, tail]


def bone_mesh(armature):
    """One mesh of an octahedron per link, as bvhtok's mannequin has a spindle per link: from each joint to
    each child (Blender's importer points a joint with several children at their mean, which leaves gaps),
    and from each childless joint to its End Site (the bone's tail). Each octahedron is in the vertex group of
    the bone it moves with, deformed by an Armature modifier. Returns the object and its vertex and triangle
    counts."""
    links = []
    for b in armature.data.bones:
        if b.parent:
            links.append((b.parent.name, b.parent.head_local, b.head_local))
        if not b.children:
            links.append((b.name, b.head_local, b.tail_local))
    verts, faces, groups = [], [], {}
    for name, head, tail in links:
        if (tail - head).length < 1e-6:
            continue
        base = len(verts)
        verts += octahedron(head, tail)
        for i in range(4):
            a, c = base + 1 + i, base + 1 + (i + 1) % 4
            faces += [(base, c, a), (a, c, base + 5)]
        groups.setdefault(name, []).extend(range(base, base + 6))
    mesh = bpy.data.meshes.new("bones")
    mesh.from_pydata([tuple(v) for v in verts], [], faces)
    mesh.update()
    obj = bpy.data.objects.new("bones", mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.parent = armature
    obj.matrix_parent_inverse = Matrix.Identity(4)
    for name, indices in groups.items():
        obj.vertex_groups.new(name=name).add(indices, 1.0, "REPLACE")
    modifier = obj.modifiers.new("Armature", "ARMATURE")
    modifier.object = armature
    return obj, len(verts), len(faces)


def posed_points(armature, frames):
    """World positions of every bone's head and tail over frames 1..frames (a sample of about 30 frames)."""
    scene = bpy.context.scene
    points = []
    for f in sorted(set(range(1, frames + 1, max(1, frames // 30))) | {frames}):
        scene.frame_set(f)
        posed = armature.evaluated_get(bpy.context.evaluated_depsgraph_get())
        for pb in posed.pose.bones:
            points += [posed.matrix_world @ pb.head, posed.matrix_world @ pb.tail]
    return points


def set_up_scene(armature, frames, audio_path):
    scene = bpy.context.scene
    scene.world = bpy.data.worlds.new("World")
    scene.world.color = (0.8, 0.8, 0.82)  # Workbench's render background
    points = posed_points(armature, frames)
    low = min(p.z for p in points)
    centre = sum(points, Vector()) / len(points)

    bpy.ops.mesh.primitive_plane_add(size=8, location=(centre.x, centre.y, low))
    floor_material = bpy.data.materials.new("FloorColor")
    floor_material.diffuse_color = (0.15, 0.4, 0.25, 1)
    bpy.context.object.data.materials.append(floor_material)

    camera_data = bpy.data.cameras.new("Camera")
    camera = bpy.data.objects.new("Camera", camera_data)
    scene.collection.objects.link(camera)
    scene.camera = camera
    camera.rotation_euler = (math.radians(85), 0, 0)  # from the front (-Y), a little above, as GENEA's
    camera.location = centre + Vector((0, -5, 0))
    bpy.context.view_layer.update()
    location, _ = camera.camera_fit_coords(bpy.context.evaluated_depsgraph_get(),
                                           [c for p in points for c in p])
    camera.location = Vector(location) + (Vector(location) - centre).normalized() * 0.3

    scene.sequence_editor_create()
    scene.sequence_editor.sequences.new_sound(name="speech", filepath=os.path.abspath(audio_path), channel=1,
                                              frame_start=1)


def render(output, frames):
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.display.shading.light = "MATCAP"
    scene.display.render_aa = "FXAA"
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    scene.render.resolution_percentage = 100
    scene.render.fps, scene.render.fps_base = FPS, 1.0
    scene.frame_start, scene.frame_end = 1, frames
    settings = scene.render.image_settings
    settings.file_format = "FFMPEG"
    ffmpeg = scene.render.ffmpeg
    ffmpeg.format = "MPEG4"
    ffmpeg.codec = "H264"
    ffmpeg.ffmpeg_preset = "REALTIME"
    ffmpeg.constant_rate_factor = "HIGH"
    ffmpeg.gopsize = FPS
    ffmpeg.audio_codec = "AAC"
    ffmpeg.audio_channels = "MONO"
    scene.render.filepath = os.path.abspath(output)
    scene.render.use_file_extension = False

    finished = []
    bpy.app.handlers.render_post.append(lambda *_: finished.append(time.perf_counter()))
    start, cpu_start = time.perf_counter(), time.process_time()
    bpy.ops.render.render(animation=True)
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    return seconds, cpu, [b - a for a, b in zip(finished, finished[1:])]


def main():
    bvh_path, audio_path, output, frames = parse_args()
    started = time.perf_counter()
    armature = import_bvh(bvh_path)
    mesh, vertex_count, face_count = bone_mesh(armature)
    clip_frames = int(bpy.context.scene.frame_end)
    if clip_frames < frames:
        raise SystemExit("blender_video_render: the clip has %d frames, fewer than the %d to render" % (clip_frames, frames))
    set_up_scene(armature, frames, audio_path)
    setup = time.perf_counter() - started
    print("blender_video_render: Blender %s; %d bones, bone mesh of %d vertices and %d triangles; scene set up in %.2f s"
          % (bpy.app.version_string, len(armature.data.bones), vertex_count, face_count, setup), flush=True)
    seconds, cpu, intervals = render(output, frames)
    if not os.path.exists(output) or os.path.getsize(output) == 0:
        raise RuntimeError("Blender wrote no video to %s" % output)
    steady = statistics.median(intervals) if intervals else seconds / frames
    print("blender_video_render: rendered %d frames at %dx%d in %.2f s: %.4f s per frame (median between frames %.4f s); "
          "MP4 %d bytes" % (frames, WIDTH, HEIGHT, seconds, seconds / frames, steady, os.path.getsize(output)), flush=True)
    print("blender_frames=%d" % frames)
    print("blender_render_seconds=%.6g" % seconds)
    print("blender_seconds_per_frame=%.6g" % (seconds / frames))
    print("blender_steady_seconds_per_frame=%.6g" % steady)
    print("blender_cpu_seconds_per_frame=%.6g" % (cpu / frames))
    print("blender_mp4_bytes=%d" % os.path.getsize(output))


main()
