"""The computational graph of one peephole LSTM step (lesson 03), from which its backward step is
derived: one box per intermediate value, one arrow per use of a value, each arrow labelled with
the local derivative the backward step multiplies by when it sends a gradient back along it.
A value used by several arrows gets the sum of what comes back along each of them."""

from matplotlib.lines import Line2D

from hrl_from_scratch.viz.style import LEGEND_FONTSIZE, finish_axes, new_figure

# name: (x, y, text in the box)
NODES = {
    "x": (0.0, 6.9, r"$x_t$"),
    "h_prev": (0.0, 5.5, r"$h_{t-1}$"),
    "m_prev": (0.0, 0.7, r"$m_{t-1}$"),
    "s": (2.4, 6.2, r"$s = x_t W + h_{t-1} U + b$"),
    "f": (5.6, 4.8, r"$f = \sigma(s_f + p_f m_{t-1})$"),
    "i": (5.6, 3.5, r"$i = \sigma(s_i + p_i m_{t-1})$"),
    "g": (5.6, 2.2, r"$g = \tanh(s_g)$"),
    "m": (8.0, 0.7, r"$m_t = f m_{t-1} + i g$"),
    "o": (10.4, 6.2, r"$o = \sigma(s_o + p_o m_t)$"),
    "tanh": (10.4, 2.6, r"$\tanh m_t$"),
    "h": (12.6, 4.4, r"$h_t = o \tanh m_t$"),
}
# (from, to, local derivative, peephole?)
EDGES = [
    ("x", "s", r"$W^\top$", False),
    ("h_prev", "s", r"$U^\top$", False),
    ("s", "f", r"$f(1-f)$", False),
    ("s", "i", r"$i(1-i)$", False),
    ("s", "g", r"$1-g^2$", False),
    ("s", "o", r"$o(1-o)$", False),
    ("m_prev", "f", r"$p_f f(1-f)$", True),
    ("m_prev", "i", r"$p_i i(1-i)$", True),
    ("m_prev", "m", r"$f$", False),
    ("f", "m", r"$m_{t-1}$", False),
    ("i", "m", r"$g$", False),
    ("g", "m", r"$i$", False),
    ("m", "o", r"$p_o o(1-o)$", True),
    ("m", "tanh", r"$1-\tanh^2 m_t$", False),
    ("tanh", "h", r"$o$", False),
    ("o", "h", r"$\tanh m_t$", False),
]
OUTPUTS = [("h", (14.4, 4.4), r"$\delta h$ from the output" "\n" r"and from step $t+1$"),
           ("m", (14.4, 0.7), r"$\delta m_{next}$ from step $t+1$")]


def plot_lstm_step_graph():
    """The graph of LSTMCell.step_forward with peepholes; returns a new Figure."""
    fig, ax = new_figure(figsize=(11.0, 5.4))
    box = {"boxstyle": "round,pad=0.3", "fc": "#f4f4f4", "ec": "#555555"}
    for x, y, text in NODES.values():
        ax.text(x, y, text, ha="center", va="center", fontsize=10, bbox=box, zorder=3)
    for a, b, label, peephole in EDGES:
        (xa, ya, _), (xb, yb, _) = NODES[a], NODES[b]
        color = "tab:red" if peephole else "#333333"
        ax.annotate("", xy=(xb, yb), xytext=(xa, ya), zorder=2,
                    arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2,
                                "linestyle": "--" if peephole else "-",
                                "shrinkA": 14, "shrinkB": 14})
        ax.text((xa + xb) / 2, (ya + yb) / 2, label, fontsize=8.5, color=color, ha="center",
                va="center", zorder=4,
                bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.9})
    for node, (x, y), text in OUTPUTS:
        xn, yn, _ = NODES[node]
        ax.annotate("", xy=(x - 0.9, y), xytext=(xn, yn), zorder=2,
                    arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 1.2,
                                "shrinkA": 14, "shrinkB": 0})
        ax.text(x - 0.8, y, text, fontsize=9, color="tab:blue", ha="left", va="center")
    ax.set(xlim=(-0.8, 16.6), ylim=(0.2, 7.4))
    ax.set_axis_off()
    handles = [Line2D([], [], color="#333333", label="a use of a value: its label is the local "
                                                     "derivative backward multiplies by"),
               Line2D([], [], color="tab:red", ls="--", label="a peephole: the gate reads a cell"),
               Line2D([], [], color="tab:blue", label="the gradients that arrive from outside")]
    ax.legend(handles=handles, fontsize=LEGEND_FONTSIZE, loc="upper center",
              bbox_to_anchor=(0.5, 0.0), ncol=3, frameon=False)
    finish_axes(ax, title="One LSTM step with peepholes as a computational graph "
                          "(Fig. 5; rows are batch entries)", legend=False)
    return fig

