"""The index from each numbered equation (1)-(13) of the dissertation to the code implementing it.

`target` is a dotted path "package.module:Object.attribute"; None means the equation's issue has
not landed yet and the entry shows as pending. tests/test_equations.py imports every target and
checks that its docstring starts by citing the equation's number.
"""

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Equation:
    number: int
    statement: str
    target: str | None

    @property
    def status(self):
        return "pending" if self.target is None else "implemented"


EQUATIONS = [
    Equation(1, "P(d | theta) = prod_k p_k(d | theta_k) / sum_d' prod_k p_k(d' | theta_k)  "
                "(product of experts)", "hrl_from_scratch.rbm.exact:poe_probability"),
    Equation(2, "Delta w ~ <v_i h_j>_0 - <v_i h_j>_1  (contrastive divergence)",
             "hrl_from_scratch.rbm.cd:cd_gradient"),
    Equation(3, "P(s, a | theta) = prod_k p_k(s, a | theta_k) / sum_a' prod_k p_k(s, a' | theta_k)",
             "hrl_from_scratch.rbm.exact:poe_conditional"),
    Equation(4, "P(v) = exp(-F(v)) / sum_v' exp(-F(v'))",
             "hrl_from_scratch.rbm.exact:log_likelihood"),
    Equation(5, "F(v) = -log sum_h exp(-E(v, h))  (free energy)",
             "hrl_from_scratch.rbm.rbm:RBM.free_energy"),
    Equation(6, "h_t^l, m_t^l, z_t^l = F^l(m_{t-1}^l, h_{t-1}^l, h_t^{l-1}, h_{t-1}^{l+1}, "
                "z_{t-1}^l, z_t^{l-1})",
             "hrl_from_scratch.rnn.m3lstm_step:layer_step_forward"),
    Equation(7, "m_t = f*m_{t-1} + i*g (update) | m_{t-1} (copy) | i*g (flush)",
             "hrl_from_scratch.rnn.m3lstm_step:cell_update"),
    Equation(8, "h_t = h_{t-1} (copy) | o * tanh(m_t) (else)",
             "hrl_from_scratch.rnn.m3lstm_step:hidden_update"),
    Equation(9, "(f, i, o, g, z) = (sigm, sigm, sigm, tanh, hard_sigm)(s_rec + s_td + s_bu + b)",
             "hrl_from_scratch.rnn.m3lstm_step:gates"),
    Equation(10, "s_rec = U h_{t-1}^l; s_td = z_{t-1}^l U_td h_{t-1}^{l+1}; "
                 "s_bu = z_t^{l-1} W h_t^{l-1}",
             "hrl_from_scratch.rnn.m3lstm_step:pre_activation"),
    Equation(11, "V(s) = max_a (R(s) + gamma sum_s' P(s'|s,a) V(s')); Q-learning update",
             "hrl_from_scratch.agents.tabular:value_iteration"),
    Equation(12, "Q(s, a) = V(s) + A(s, a)  (dueling decomposition)",
             "hrl_from_scratch.core.layers:DuelingHead.forward"),
    Equation(13, "V^s = sum_l V_l^s; "
                 "V_l^s = sum_options V_{l-1,o}^s + sum_{t in segment} r gamma^t",
             "hrl_from_scratch.agents.networks:CompositionalCritic.forward"),
]


def resolve(target):
    """Import 'package.module:Object.attr' and return the object."""
    module_name, _, attr_path = target.partition(":")
    obj = importlib.import_module(module_name)
    for part in attr_path.split("."):
        obj = getattr(obj, part)
    return obj
