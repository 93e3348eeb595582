description: Seeded table texture and part / distractor colour randomisation per episode.
effects:
  texture: {table_texture: true, colors: true, color_jitter: 0.25}
