"""Restricted Boltzmann machines and conditional RBMs (Sec. 3.1-3.2 of the dissertation).

    units.py    visible unit groups (Bernoulli, Gaussian, softmax) shared by RBM and CRBM
    rbm.py      RBM: energy, free energy (Eq. 5), p(h|v), p(v|h), Gibbs sampling
    cd.py       CD-k (Eq. 2) and persistent CD with momentum, weight decay, a tqdm loop
    exact.py    enumeration for tiny models: log Z, log-likelihood (Eq. 4), its gradient,
                the product-of-experts form (Eqs. 1, 3)
    ais.py      annealed importance sampling of log Z
    crbm.py     conditional RBM (Taylor, Hinton & Roweis 2006): history, dynamic biases A, B
    crbm_cd.py  CD-k training of a CRBM on sequences
    crbm_exact.py  exact log p(v | u) and its gradient for small discrete CRBMs (enumeration)
    clamped.py  clamped inference: pin any units, Gibbs-sample or solve exactly for the rest
    stack.py    three CRBMs stacked with policy labels (Fig. 2) for the cart-delivery domain
    cart_eval.py  the measurements of Sec. 3.2.1 on a trained stack, beside envs/cart_bayes.py
"""

from hrl_from_scratch.rbm.rbm import RBM
from hrl_from_scratch.rbm.units import Group, Layout

__all__ = ["RBM", "Group", "Layout"]
