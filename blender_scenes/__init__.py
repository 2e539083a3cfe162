"""Code that runs inside Blender (bpy, numpy, stdlib and `mhbench.camera` only).

The worker that builds and renders a scenario lands with `mhbench generate`.
"""
