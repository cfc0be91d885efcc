"""The batched JAX genetic algorithm: decoding, operators and the run loop (docs/algorithm.md)."""
