"""Bars-and-stripes: the n x n binary images whose rows are all equal or whose columns are.

There are 2^(n+1) - 2 distinct patterns (all-on and all-off are both bars and stripes), 14 for
n = 3, so the best possible mean log-likelihood under the uniform data distribution is -log 14.
"""

import numpy as np

from hrl_from_scratch.core.validate import check_int


def bars_and_stripes(n=3):
    """The distinct n x n patterns, flattened row by row, (2^(n+1) - 2, n^2) float."""
    n = check_int("n", n, low=2, high=4)
    patterns = set()
    for code in range(2 ** n):
        line = (code >> np.arange(n)) & 1
        image = np.repeat(line[:, None], n, axis=1)   # constant rows: stripes
        patterns.add(tuple(image.ravel()))
        patterns.add(tuple(image.T.ravel()))          # constant columns: bars
    return np.array(sorted(patterns), dtype=np.float64)
