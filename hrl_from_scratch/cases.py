"""Collects every gradcheck case in the package.

Cases live beside the code they check, in modules named `cases.py` or `<topic>_cases.py`
(core/cases.py, rnn/lstm_cases.py, ...). Importing such a module registers its cases; this file
finds them all, so a new cell only has to add its own cases module.

Cases run from simple to complex, in the order of the notebooks: the core layers, the RBMs, the
LSTM family, the MDLSTM, the M3LSTM, then the agent; a new cases module runs after those.
"""

import importlib
import pkgutil

import hrl_from_scratch


def case_modules():
    """Dotted names of every cases module in the package, sorted."""
    return sorted(
        info.name
        for info in pkgutil.walk_packages(hrl_from_scratch.__path__, "hrl_from_scratch.")
        if info.name.rsplit(".", 1)[-1] == "cases" or info.name.endswith("_cases")
    )


ORDER = ("hrl_from_scratch.core.cases", "hrl_from_scratch.rbm.rbm_cases",
         "hrl_from_scratch.rnn.lstm_cases", "hrl_from_scratch.rnn.mdlstm_cases",
         "hrl_from_scratch.rnn.m3lstm_cases", "hrl_from_scratch.agents.agent_cases")


def load_all_cases():
    """Import every cases module (registration happens at import) and return the case names,
    simple to complex (ORDER, then registration order within a module)."""
    from hrl_from_scratch.core.gradcheck import case_module, registered_cases

    for name in case_modules():
        importlib.import_module(name)
    names = registered_cases()
    rank = {m: k for k, m in enumerate(ORDER)}
    return sorted(names, key=lambda n: (rank.get(case_module(n), len(ORDER)), names.index(n)))
