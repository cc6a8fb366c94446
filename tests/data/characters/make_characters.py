import bpy, sys, numpy
if "bool" not in numpy.__dict__: numpy.bool = bool
args = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=args[0])
for a in list(bpy.data.actions): bpy.data.actions.remove(a)
for o in bpy.data.objects:
    if o.type == 'MESH':
        bpy.context.view_layer.objects.active = o
        m = o.modifiers.new("decimate", 'DECIMATE'); m.ratio = 0.05
        bpy.ops.object.modifier_apply(modifier=m.name)
        print("RESULT verts", len(o.data.vertices))
bpy.ops.export_scene.fbx(filepath=args[1], add_leaf_bones=False, bake_anim=False)
bpy.ops.wm.collada_export(filepath=args[2])
print("RESULT done")
