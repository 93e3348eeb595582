description: Seeded lighting randomisation per episode (key-light direction and intensity, ambient, fill).
effects:
  lighting: {enabled: true}
