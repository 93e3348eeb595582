# A part pair from your mesh files (built-in T-section key example when no file is given).
# Point it at your CAD (any key of part_dims below is overridden the same way):
#   python eval.py suite=adhoc cell.task=user_mesh \
#     +suite.tasks.user_mesh.env.scene.part_dims.object_mesh=/path/part.stl \
#     +suite.tasks.user_mesh.env.scene.part_dims.mesh_scale=0.001
# (mesh_scale=0.001 for millimetre files). null = the builder's default; with a receptacle_mesh,
# clearance and insertion_depth are measured from the meshes (a declared value is checked against
# them; a through-hole needs insertion_depth). See percept/sim/parts/user.py.
description: "A part pair from your mesh files (built-in T-section key example when no file is given)."
env:
  scene:
    part: user_mesh
    part_dims:
      object_mesh: null
      receptacle_mesh: null
      clearance: null
      insertion_depth: null
      mesh_scale: null
      chamfer: null
      mass: null
      symmetry: null
      wall: null
