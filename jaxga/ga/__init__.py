"""The batched JAX genetic algorithm: decoding, operators and the run loop (SPEC 4, 5)."""
