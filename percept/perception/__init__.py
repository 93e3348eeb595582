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

The DLR visual-tactile particle filter (moving hole):

* :mod:`percept.perception.contact_model`: the voxelmap-pointshell virtual contact model
  (signed-distance voxel map of the receptacle, point shell of the peg, penalty wrench,
  contact classes), vectorised over all hole candidates;
* :mod:`percept.perception.particle_filter`: constant-velocity + bridge-test propagation,
  tactile / visual log-likelihoods, systematic resampling;
* :mod:`percept.perception.blob`: the OpenCV blob detector behind the visual likelihood.

Learned perception, the one inference API over the trained checkpoints:

* :mod:`percept.perception.learned`: ``RingSegmenter``, ``BoxKeypointDetector``,
  ``PoseOffsetEstimator`` (preprocessing shared with training, :mod:`percept.models.preprocess`).
"""
