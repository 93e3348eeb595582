# Yan et al. (seed 002): hybrid visual servoing vs position-based servoing vs a threshold mask,
# from random initial poses of A and B (hvs_start), without and with lighting variation.
#   python eval.py suite=hybrid_vs jobs=1                 # 100 episodes per cell (600 in all)
#   python eval.py suite=hybrid_vs episodes=5 jobs=1      # a quick look
# Steps to converge and the true alignment error before insertion (the seed's Table 2 layout):
#   python benchmarks/hybrid_vs.py episodes=N   (same tasks, perturbations and episode seeds)
name: hybrid_vs
description: >-
  Hybrid visual servoing (eq. 8) with the U-Net, the position-based law (eq. 9) and eq. 8 on a
  threshold mask on Yan's ring connector, random 6-DoF poses of A and B, without and with
  lighting variation.
episodes: 100
cells:
  - task: ring_hvs
    controller: [hybrid_vs, pbvs, hybrid_vs_threshold]
    perturb: [hvs_start, hvs_start+lighting]
tables:
  - title: "Yan et al.: assembly success rate, fixed / varied lighting"
    source: seed 002, Automatic assembly and Comparative experiments (text)
    metric: rate
    split:
      - {perturb: hvs_start}
      - {perturb: hvs_start+lighting}
    row_header: [Method]
    columns:
      - {label: Success rate, task: ring_hvs}
    rows:
      - {label: Hybrid VS (ours; U-Net), controller: hybrid_vs}
      - {label: Position-based VS (ref. 20), controller: pbvs}
      - {label: Hybrid VS on a threshold mask, controller: hybrid_vs_threshold}
    published:
      - ["1.00 (50/50)"]
      - ["successful (count not given)"]
      - ["not run (threshold segmentation called inaccurate under uneven lighting)"]
  - title: "Yan et al.: time per assembly (s), fixed / varied lighting"
    source: "seed 002 (18 s per assembly: alignment 16 s, insertion 2 s)"
    metric: median_sim_s
    note: "Ours: median simulated episode time of successful episodes (s)."
    split:
      - {perturb: hvs_start}
      - {perturb: hvs_start+lighting}
    row_header: [Method]
    columns:
      - {label: Time, task: ring_hvs}
    rows:
      - {label: Hybrid VS (U-Net), controller: hybrid_vs}
      - {label: Position-based VS, controller: pbvs}
    published:
      - ["18"]
      - ["—"]
