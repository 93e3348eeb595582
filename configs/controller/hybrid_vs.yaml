description: >-
  Yan et al. (seed 002) hybrid visual servoing: U-Net ring mask -> ellipses, grooves, RANSAC plane ->
  eq. 8 (k1 = k2 = 0.6) to the desired image, then the insertion by D1, D2, d (task ring_hvs).
params:
  demo: demos/hybrid_vs/ring_connector.json   # python -m percept.eval.hybrid_vs_demo task=ring_hvs
  checkpoint: checkpoints/unet_ring.pt
