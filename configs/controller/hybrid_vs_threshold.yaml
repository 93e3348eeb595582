description: >-
  Hybrid visual servoing (eq. 8) on a classical global Otsu threshold mask instead of the U-Net
  (the seed's motivation for the network).
params:
  demo: demos/hybrid_vs/ring_connector.json
  checkpoint: checkpoints/unet_ring.pt   # not used for the mask; kept so the cell fingerprint matches hybrid_vs
