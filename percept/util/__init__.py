"""Small helpers every stage shares: atomic writes (:mod:`.io`), name registries
(:mod:`.registry`), process pools whose workers die with their parent (:mod:`.pool`) and
progress bars (:mod:`.progress`). Nothing here imports mujoco, torch or trimesh."""
