# Random initial poses of A and B for the hybrid VS cell (ring_hvs); parameters and defaults:
# HybridVSStart in percept/eval/perturb.py (B tilted +-10 deg on its holder, any yaw, +-20 mm,
# lifted 40-80 mm; A +-5 mm / +-10 mm depth / +-2.5 deg tilt / +-30 deg yaw from the capture pose).
description: Random 6-DoF poses of A (in hand) and B (on its tilted holder) for hybrid visual servoing.
effects:
  hvs_start: {}
