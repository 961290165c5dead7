"""Core: activations, the Module protocol, layers, gradient checking, optimisers, checkpoints."""
