name: insert_one_fig4
description: >-
  Insert-One (seed 000) Sec. IV-A / Fig. 4: the alignment law (eq. 5, then eqs. 6-8 with K_t = 1,
  K_R = 0.3) simulated numerically on 100 random goal poses under T_BC noise (left) and T_EO noise
  (right); mean true e_c against iteration. No env episodes: percept/eval/insert_one_fig4.py.
numerical:
  module: percept.eval.insert_one_fig4
  params:          # keys: Fig4Config in percept/eval/insert_one_fig4.py
    goals: 100
    iterations: 40
    K_t: 1.0
    K_R: 0.3
    bc_levels: [[0, 0], [2, 2], [4, 4], [8, 8], [16, 16]]   # [mm, deg] sigmas, per axis
    eo_levels: [[0, 0], [2, 2], [4, 4], [8, 8], [16, 16]]
    measured: camera   # camera (the tracker's measurement) or chain (the believed chain: no feedback)
