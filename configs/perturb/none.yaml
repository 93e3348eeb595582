description: No perturbation.
effects: {}
