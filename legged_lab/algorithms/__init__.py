"""Learning algorithms: rsl-rl's, adapted where the GPU pipeline needs it."""
