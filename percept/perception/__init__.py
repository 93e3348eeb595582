"""Perception from the cameras: estimates a controller may use (it sees only the Observation).

Model-based 6-DoF tracking (Insert-One's ICG-style tracker), from the part's mesh alone:

* :mod:`percept.perception.tracker_model`: the sparse viewpoint model (surface and contour
  points with normals for views on a sphere), precomputed from the mesh;
* :mod:`percept.perception.tracker`: :class:`~percept.perception.tracker.Tracker`, the
  frame-to-frame depth + region refinement fused over fixed cameras;
* :mod:`percept.perception.tracker_init`: the segmentation-free global initialisation of a
  part lying on the table;
* :mod:`percept.perception.tracker_testing`: rendered scenes with ground truth for tests
  and ``benchmarks/tracker.py``.
"""
