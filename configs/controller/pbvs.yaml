description: >-
  Yan et al.'s comparison: position-based visual servoing, eq. 9 (ka = kb = 0.6), every error from
  Cartesian space (the centre point read from depth), same U-Net features and insertion.
params:
  demo: demos/hybrid_vs/ring_connector.json
  checkpoint: checkpoints/unet_ring.pt
