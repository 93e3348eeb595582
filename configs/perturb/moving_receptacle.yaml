description: DLR moving hole, static for 1 s, then 100 mm at 2 mm/s along +x.
effects:
  moving_receptacle: {start_s: 1.0, speed_mm_s: 2.0, distance_mm: 100.0, direction: [1.0, 0.0, 0.0]}
