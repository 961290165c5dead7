"""A Module made of named sublayers, with one flat params dict.

Keys are prefixed by the sublayer's name ("l0.W", "fw.U", "out.b"). Before every pass the
sublayers are pointed at those arrays, so an optimiser or a gradient check that replaces an entry
of the composite's dict is seen by the sublayers.
"""

from hrl_from_scratch.core.module import Module


class Composite(Module):
    """Base for modules built from named sublayers (a dict name -> Module)."""

    def __init__(self, layers):
        super().__init__()
        self.layers = layers
        self.params = {f"{name}.{k}": v for name, layer in layers.items()
                       for k, v in layer.params.items()}

    def _sync(self):
        for name, layer in self.layers.items():
            layer.params = {k: self.params[f"{name}.{k}"] for k in layer.params}

    def _merge(self, name, grads, into):
        for k, g in grads.items():
            into[f"{name}.{k}"] = g

    def _check_states(self, states0, n):
        if states0 is not None and not (isinstance(states0, tuple) and len(states0) == n):
            raise ValueError(f"states0: expected None or a tuple of {n} LSTMStates, "
                             f"got {type(states0).__name__}")
        return (None,) * n if states0 is None else states0


