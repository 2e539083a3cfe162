"""Code that runs inside Blender: bpy, numpy and the standard library only.

`worker` is the entry point (``python -m mhbench.blender_scenes.worker JOB.json``
or ``blender --background --python worker.py -- JOB.json``); it builds the
job's scene (`scene`, `bodies`, `materials`, `meshes`, `animation`) and
renders its shard (`render`). The modules import each other relatively, so
the folder also works as a top-level package under a Blender executable
whose Python has no mhbench.
"""
