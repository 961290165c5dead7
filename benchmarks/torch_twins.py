"""The M3LSTM and the MDLSTM written again with torch tensors, for PyTorch autograd.

These twins are the reference the bench times our hand-written backward passes against, and the
cross-check tests (tests/test_torch_crosscheck.py) compare with: the same equations, line for line,
as rnn/m3lstm_step.py (Eqs. 6-10) and rnn/mdlstm_cell.py + rnn/mdlstm.py (the averaged-forget cell
swept over anti-diagonals), but no backward: torch differentiates the forward graph. They take the
NumPy params dict converted to tensors (`to_torch`), so the two compute with the same weights. The
LSTM needs no twin: torch.nn.LSTM is the LSTM of Fig. 5 (without peepholes).

torch is imported lazily; nothing in the library imports this module.

M3LSTM, per layer l and step t (rows are batch entries, so `h @ U` for the text's `U h`):
    s = h_{t-1}^l U + z_{t-1}^l h_{t-1}^{l+1} U_td + z_t^{l-1} h_t^{l-1} W + b          (10)
    f, i, o, g = sigm, sigm, sigm, tanh of the slices; z~ = clamp((a s_z + 1) / 2, 0, 1) (9)
    zF = z_{t-1}^l, zU = (1 - z_{t-1}^l) z_t^{l-1}, zC = (1 - z_{t-1}^l)(1 - z_t^{l-1})
    m = zF (i g) + zU (f m_{t-1} + i g) + zC m_{t-1}                                      (7)
    h = (1 - zC) o tanh(m) + zC h_{t-1}                                                   (8)
Soft gating: z = z~. Discrete gating: z = z~ + (1[z~ > 0.5] - z~).detach(), the straight-through
estimator (forward: the step; backward: the identity, then the clamp's derivative a/2 inside).

MDLSTM cell at grid position (r, c), predecessors k in (up, left[, time]), N of them on the grid:
    s = x W + sum_k h_k U_k + b;   f_k, i, o, g = sigm, sigm, sigm, tanh of the slices
    m = i g + (1 / N) sum_k f_k m_k;   h = o tanh(m)
"""

import numpy as np

# the corner each sublayer of the MDLSTM starts from, as (flip rows, flip columns)
CORNERS = {"tl": (False, False), "tr": (False, True), "bl": (True, False), "br": (True, True)}


def _torch():
    import torch

    return torch


def to_torch(params, requires_grad=True):
    """NumPy params dict -> dict of torch tensors (copies) with the same names and dtype."""
    torch = _torch()
    return {k: torch.tensor(np.array(v), requires_grad=requires_grad) for k, v in params.items()}


# ------------------------------------------------------------------------------------- M3LSTM
def m3lstm_forward(p, x, state0, hidden_sizes, slope=1.0, gating="soft"):
    """Eqs. (6)-(10) over x (T, B, D) from state0 = (h tuple, m tuple, z tuple) of tensors.

    p: tensors named like M3LSTM.params (W1, U1, U_td1, b1, ...; p_f1.. with peepholes).
    Returns (h_seq tuple of (T, B, H_l), z_seq tuple of (T, B, 1), (h, m, z) final tuples).
    """
    torch = _torch()
    L, T = len(hidden_sizes), x.shape[0]
    h, m, z = list(state0[0]), list(state0[1]), list(state0[2])
    h_seq, z_seq = [[] for _ in range(L)], [[] for _ in range(L)]
    for t in range(T):
        h_below, z_below = x[t], torch.ones(x.shape[1], 1, dtype=x.dtype)
        h_above_prev = list(h)   # h_{t-1}^{l+1}: the state before this step
        for k in range(L):
            n, H = k + 1, hidden_sizes[k]   # n: the layer number l of the text
            s = h[k] @ p[f"U{n}"] + z_below * (h_below @ p[f"W{n}"]) + p[f"b{n}"]
            if n < L:
                s = s + z[k] * (h_above_prev[k + 1] @ p[f"U_td{n}"])
            a_f, a_i, a_o, s_g = (s[:, j * H:(j + 1) * H] for j in range(4))
            if f"p_f{n}" in p:
                a_f = a_f + p[f"p_f{n}"] * m[k]
                a_i = a_i + p[f"p_i{n}"] * m[k]
            f, i, g = torch.sigmoid(a_f), torch.sigmoid(a_i), torch.tanh(s_g)
            if s.shape[1] > 4 * H:
                z_tilde = torch.clamp((slope * s[:, 4 * H:4 * H + 1] + 1.0) / 2.0, 0.0, 1.0)
                z_new = z_tilde if gating == "soft" else \
                    z_tilde + ((z_tilde > 0.5).to(x.dtype) - z_tilde).detach()
            else:
                z_new = torch.zeros_like(z[k])
            zF, zU, zC = z[k], (1.0 - z[k]) * z_below, (1.0 - z[k]) * (1.0 - z_below)
            ig = i * g
            m_new = zF * ig + zU * (f * m[k] + ig) + zC * m[k]
            if f"p_o{n}" in p:
                a_o = a_o + p[f"p_o{n}"] * m_new
            h_new = (1.0 - zC) * torch.sigmoid(a_o) * torch.tanh(m_new) + zC * h[k]
            h[k], m[k], z[k] = h_new, m_new, z_new
            h_seq[k].append(h_new)
            z_seq[k].append(z_new)
            h_below, z_below = h_new, z_new
    stack = [torch.stack(a) for a in h_seq], [torch.stack(a) for a in z_seq]
    return tuple(stack[0]), tuple(stack[1]), (tuple(h), tuple(m), tuple(z))


# ------------------------------------------------------------------------------------- MDLSTM
def _flip(torch, a, corner):
    """a (B, R, C, ...): reflect the grid so that `corner`'s sweep starts at (0, 0)."""
    rows, cols = CORNERS[corner]
    dims = [d for d, on in ((1, rows), (2, cols)) if on]
    return torch.flip(a, dims) if dims else a


def mdlstm_sweep(p, x, directions, dims, state_prev=None):
    """One 2-D sweep of every sublayer over x (B, R, C, D).

    p: tensors W (n_dir, D, G), U_<dim> (n_dir, H, G), b (n_dir, G), G = (len(dims) + 3) H,
    gate columns f_<dim>..., i, o, g. dims: ("up", "left") or ("up", "left", "time"); with
    "time", state_prev = (h, m), each (n_dir, B, R, C, H), is the time predecessor (zeros if None).
    The cells on one anti-diagonal r + c = k are computed together, all sublayers at once.
    Returns (y (B, R, C, H) = sum over sublayers of h, (h, m) each (n_dir, B, R, C, H)).
    """
    torch = _torch()
    nd, B, R, C = len(directions), x.shape[0], x.shape[1], x.shape[2]
    H = p[f"U_{dims[0]}"].shape[1]
    n_f = len(dims)
    xf = torch.stack([_flip(torch, x, d) for d in directions])            # (nd, B, R, C, D)
    if "time" in dims:
        if state_prev is None:
            zero = torch.zeros(nd, B, R, C, H, dtype=x.dtype)
            state_prev = (zero, zero)
        prev = [torch.stack([_flip(torch, a[j], d) for j, d in enumerate(directions)])
                for a in state_prev]
    zero = torch.zeros(nd, B, H, dtype=x.dtype)
    h, m = {}, {}
    for k in range(R + C - 1):
        cells = [(r, k - r) for r in range(max(0, k - C + 1), min(R, k + 1))]

        def gather(grid, offset, cells=cells):
            return torch.cat([grid.get((r + offset[0], c + offset[1]), zero) for r, c in cells],
                             dim=1)

        preds = {"up": (gather(h, (-1, 0)), gather(m, (-1, 0))),
                 "left": (gather(h, (0, -1)), gather(m, (0, -1)))}
        if "time" in dims:
            preds["time"] = tuple(torch.cat([a[:, :, r, c] for r, c in cells], dim=1)
                                  for a in prev)
        N = [max(1, (r > 0) + (c > 0) + ("time" in dims)) for r, c in cells]
        inv_n = torch.tensor(np.repeat(1.0 / np.array(N), B)[:, None], dtype=x.dtype)
        xk = torch.cat([xf[:, :, r, c] for r, c in cells], dim=1)          # (nd, n B, D)
        s = xk @ p["W"] + p["b"][:, None, :]
        for d in dims:
            s = s + preds[d][0] @ p[f"U_{d}"]
        gate = [s[..., j * H:(j + 1) * H] for j in range(n_f + 3)]
        f = [torch.sigmoid(a) for a in gate[:n_f]]
        i, o, g = torch.sigmoid(gate[n_f]), torch.sigmoid(gate[n_f + 1]), torch.tanh(gate[n_f + 2])
        m_k = i * g + inv_n * sum(fd * preds[d][1] for fd, d in zip(f, dims))
        h_k = o * torch.tanh(m_k)
        for j, cell in enumerate(cells):
            h[cell], m[cell] = h_k[:, j * B:(j + 1) * B], m_k[:, j * B:(j + 1) * B]

    def grid(cells):
        g = torch.stack([torch.stack([cells[(r, c)] for c in range(C)], dim=2)
                         for r in range(R)], dim=2)                       # (nd, B, R, C, H)
        return torch.stack([_flip(torch, g[j], d) for j, d in enumerate(directions)])

    h_grid, m_grid = grid(h), grid(m)
    return h_grid.sum(dim=0), (h_grid, m_grid)


def mdlstm_sequence(p, x, directions, grid, state0=None):
    """The grid recurrent in time (MDLSTMSequence): x (T, B, D) fed to every cell, one sweep per
    step, each cell also reading its own state from the previous step.

    Returns (ys (T, B, R*C*H), final (h, m)).
    """
    torch = _torch()
    R, C = grid
    T, B, D = x.shape
    state, ys = state0, []
    for t in range(T):
        xg = x[t][:, None, None, :].expand(B, R, C, D)
        y, state = mdlstm_sweep(p, xg, directions, ("up", "left", "time"), state)
        ys.append(y.reshape(B, -1))
    return torch.stack(ys), state
