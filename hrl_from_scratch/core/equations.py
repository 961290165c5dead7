"""The index from each numbered equation (1)-(13) of the dissertation, and from each line of its
Algorithm 1 (Sec. 3.4.3), to the code implementing it.

`target` is a dotted path "package.module:Object.attribute"; None means the equation's issue has
not landed yet and the entry shows as pending. tests/test_equations.py imports every target,
checks that an equation's docstring starts by citing the equation's number, and that every line
of Algorithm 1 resolves to a function, class or method.
"""

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Equation:
    number: int
    statement: str
    target: str | None
    reading: str | None = None     # how the code reads an ambiguous statement

    @property
    def status(self):
        return "pending" if self.target is None else "implemented"

    @property
    def latex(self):
        """The statement as LaTeX (the site renders it; LATEX below holds them all)."""
        return LATEX[self.number]


EQUATIONS = [
    Equation(1, "P(d | theta) = prod_k p_k(d | theta_k) / sum_d' prod_k p_k(d' | theta_k)  "
                "(product of experts)", "hrl_from_scratch.rbm.exact:poe_probability"),
    Equation(2, "Delta w ~ <v_i h_j>_0 - <v_i h_j>_1  (contrastive divergence)",
             "hrl_from_scratch.rbm.cd:cd_gradient"),
    Equation(3, "P(s, a | theta) = prod_k p_k(s, a | theta_k) / sum_a' prod_k p_k(s, a' | theta_k)",
             "hrl_from_scratch.rbm.exact:poe_conditional"),
    Equation(4, "P(v) = exp(-F(v)) / sum_v' exp(-F(v'))  (conditional form for the CRBM: "
                "P(v | u) with F(v | u))",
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
    Equation(10, "s_rec = U^l h_{t-1}^l (the text's U_t^l read as U^l, one matrix for all t); "
                 "s_td = z_{t-1}^l U_td h_{t-1}^{l+1}; s_bu = z_t^{l-1} W h_t^{l-1}",
             "hrl_from_scratch.rnn.m3lstm_step:pre_activation"),
    Equation(11, "V(s) = max_a (R(s) + gamma sum_s' P(s'|s,a) V(s')); Q-learning update",
             "hrl_from_scratch.agents.tabular:value_iteration"),
    Equation(12, "Q(s, a) = V(s) + A(s, a)  (dueling decomposition)",
             "hrl_from_scratch.core.layers:DuelingHead.forward"),
    Equation(13, "V^s = sum_l V_l^s, telescoping: every reward counted once",
             "hrl_from_scratch.agents.networks:CompositionalCritic.forward",
             reading="V_1 predicts the discounted reward up to the end of the current layer-1 "
                     "segment; V_l (1 < l < L) the reward from the end of the current layer-(l-1) "
                     "segment to the end of the current layer-l segment; V_L the rest of the "
                     "episode; so sum_l V_l is the return, and Q = sum_l V_l + A - mean_a A is "
                     "regressed on that same return"),
]


@dataclass(frozen=True)
class AlgorithmLine:
    line: str
    statement: str
    target: str            # one dotted path, or several joined by ", " when a line lives in two

    @property
    def targets(self):
        return tuple(self.target.split(", "))

    @property
    def latex(self):
        """The line as LaTeX (the site renders it; ALGORITHM_1_LATEX below holds them all)."""
        return ALGORITHM_1_LATEX[self.line]


# Algorithm 1 ("High level pseudo code for training", Sec. 3.4.3), the text's wording shortened.
ALGORITHM_1 = [
    AlgorithmLine("1", "initialize networks: actor, critic, predictor; replay store; Adam",
                  "hrl_from_scratch.agents.trainer:Trainer.__init__"),
    AlgorithmLine("2", "lr 0.001, gamma 0.95, penalty -0.05, max steps, replay size and ratio",
                  "hrl_from_scratch.agents.config:Config"),
    AlgorithmLine("3", "for trail in trails", "hrl_from_scratch.agents.trainer:Trainer.train"),
    AlgorithmLine("4", "initialize the world: track length, cart, packet and base positions",
                  "hrl_from_scratch.envs.taxi_rules:sample_layout"),
    AlgorithmLine("5", "for steps until goal or max steps",
                  "hrl_from_scratch.agents.rollout:collect"),
    AlgorithmLine("6", "s = the observable features of the factored state",
                  "hrl_from_scratch.envs.taxi_rules:observe"),
    AlgorithmLine("7", "q = max(Q(s, [a]) = V + A) with some noise added",
                  "hrl_from_scratch.agents.action_choice:noisy_argmax_q"),
    AlgorithmLine("8", "a = argmax(A(s)), or a = good trajectories(s_0, s)",
                  "hrl_from_scratch.agents.replay:TrajectoryStore.choose"),
    AlgorithmLine("9", "s' = world(a)", "hrl_from_scratch.envs.taxi_rules:transition"),
    AlgorithmLine("10", "s'', r = S(s, a), the predictor",
                  "hrl_from_scratch.agents.actor_critic:predictor_step"),
    AlgorithmLine("11", "r' = r + c * error(s - s')",
                  "hrl_from_scratch.agents.trainer:Trainer.update"),
    AlgorithmLine("12", "if goal, break; record the trajectory (s_0, [a])",
                  "hrl_from_scratch.agents.replay:TrajectoryStore.record"),
    AlgorithmLine("13", "for reverse steps", "hrl_from_scratch.agents.targets:max_q_targets"),
    AlgorithmLine("14", "q*(s, a, t) = r(t) + gamma * max(q(s, a, t + 1))",
                  "hrl_from_scratch.agents.targets:max_q_targets"),
    AlgorithmLine("15", "error(q, t) = q*(s, a, t) - Q(s, a, t)",
                  "hrl_from_scratch.agents.losses:critic_loss"),
    AlgorithmLine("16", "error(a, t) = a(t) - argmax(A(t))",
                  "hrl_from_scratch.agents.losses:argmax_advantage_loss"),
    AlgorithmLine("17", "error(s, t) = s(t) - S(t)",
                  "hrl_from_scratch.agents.losses:predictor_loss"),
    AlgorithmLine("18", "gradient descent on Q, A, S with the errors above",
                  "hrl_from_scratch.core.optim:Adam.step"),
    AlgorithmLine("19", "adjust the exploration noise and the replay mixing",
                  "hrl_from_scratch.agents.trainer:Trainer.exploration, "
                  "hrl_from_scratch.agents.trainer:Trainer.update"),
]


# Each statement above as LaTeX, for the site's equation page (tools/build_site.py). The plain
# statements stay what `hrl-from-scratch equations` prints; these say the same in mathematics.
LATEX = {
    1: r"P(d \mid \theta) = \frac{\prod_k p_k(d \mid \theta_k)}"
       r"{\sum_{d'} \prod_k p_k(d' \mid \theta_k)}",
    2: r"\Delta w_{ij} \propto \langle v_i h_j \rangle_0 - \langle v_i h_j \rangle_1",
    3: r"P(s, a \mid \theta) = \frac{\prod_k p_k(s, a \mid \theta_k)}"
       r"{\sum_{a'} \prod_k p_k(s, a' \mid \theta_k)}",
    4: r"P(v) = \frac{e^{-F(v)}}{\sum_{v'} e^{-F(v')}}"
       r"\qquad \text{(the CRBM: } P(v \mid u) \text{ with } F(v \mid u) \text{)}",
    5: r"F(v) = -\log \sum_h e^{-E(v, h)}",
    6: r"h_t^l, m_t^l, z_t^l = \mathcal{F}^l\left(m_{t-1}^l, h_{t-1}^l, h_t^{l-1}, "
       r"h_{t-1}^{l+1}, z_{t-1}^l, z_t^{l-1}\right)",
    7: r"m_t = \begin{cases} f \odot m_{t-1} + i \odot g & \text{UPDATE} \\ "
       r"m_{t-1} & \text{COPY} \\ i \odot g & \text{FLUSH} \end{cases}",
    8: r"h_t = \begin{cases} h_{t-1} & \text{COPY} \\ "
       r"o \odot \tanh(m_t) & \text{otherwise} \end{cases}",
    9: r"(f, i, o, g, z) = (\sigma, \sigma, \sigma, \tanh, \operatorname{hard\,sigm})"
       r"\left(s_{\mathrm{rec}} + s_{\mathrm{td}} + s_{\mathrm{bu}} + b\right)",
    10: r"s_{\mathrm{rec}} = U^l h_{t-1}^l, \quad "
        r"s_{\mathrm{td}} = z_{t-1}^l \, U_{\mathrm{td}}^l h_{t-1}^{l+1}, \quad "
        r"s_{\mathrm{bu}} = z_t^{l-1} \, W^l h_t^{l-1}",
    11: r"V(s) = \max_a \Big(R(s) + \gamma \sum_{s'} P(s' \mid s, a) \, V(s')\Big), \qquad "
        r"Q(s, a) \leftarrow Q(s, a) + \alpha \big(r + \gamma \max_{a'} Q(s', a') - Q(s, a)\big)",
    12: r"Q(s, a) = V(s) + A(s, a)",
    13: r"V^s = \sum_l V^s_l",
}

ALGORITHM_1_LATEX = {
    "1": r"\text{initialize the actor, the critic } Q = V + A \text{, the predictor } S"
         r"\text{, the replay store } \mathcal{D} \text{ and Adam}",
    "2": r"\eta = 0.001, \ \gamma = 0.95, \ r_{\text{step}} = -0.05, \ T_{\max}, \ "
         r"|\mathcal{D}|, \ \rho_{\text{replay}}",
    "3": r"\textbf{for } \text{trail} \in \text{trails}",
    "4": r"\text{world} \leftarrow (\text{track length}, x_{\text{cart}}, x_{\text{packet}}, "
         r"x_{\text{base}})",
    "5": r"\textbf{for } t = 1, 2, \dots \textbf{ until } \text{goal} \lor t = T_{\max}",
    "6": r"s \leftarrow \phi(\text{factored state})",
    "7": r"q \leftarrow \max_a \big(Q(s, a) = V(s) + A(s, a)\big) + \text{noise}",
    "8": r"a \leftarrow \arg\max_a A(s, a) \quad \text{or} \quad "
         r"a \leftarrow \text{good trajectories}(s_0, s)",
    "9": r"s' \leftarrow \text{world}(a)",
    "10": r"s'', r \leftarrow S(s, a)",
    "11": r"r' \leftarrow r + c \cdot \text{error}(s - s')",
    "12": r"\textbf{if } \text{goal} \textbf{ break}; \ \text{record the trajectory } (s_0, [a])",
    "13": r"\textbf{for } t = T, T - 1, \dots, 1",
    "14": r"q^*(s, a, t) = r(t) + \gamma \max_{a'} q(s, a', t + 1)",
    "15": r"\text{error}(q, t) = q^*(s, a, t) - Q(s, a, t)",
    "16": r"\text{error}(a, t) = a(t) - \arg\max_a A(t)",
    "17": r"\text{error}(s, t) = s(t) - S(t)",
    "18": r"\theta_{Q, A, S} \leftarrow \operatorname{Adam}\big(\theta_{Q, A, S}, \ "
          r"\nabla_{\theta} \text{ of the losses of lines 15-17}\big)",
    "19": r"\text{adjust the exploration noise and the replay mixing } \rho_{\text{replay}}",
}


def resolve(target):
    """Import 'package.module:Object.attr' and return the object."""
    module_name, _, attr_path = target.partition(":")
    obj = importlib.import_module(module_name)
    for part in attr_path.split("."):
        obj = getattr(obj, part)
    return obj
