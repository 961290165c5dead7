"""Collects every gradcheck case in the package.

Cases live beside the code they check, in modules named `cases.py` or `<topic>_cases.py`
(core/cases.py, rnn/lstm_cases.py, ...). Importing such a module registers its cases; this file
finds them all, so a new cell only has to add its own cases module.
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


def load_all_cases():
    """Import every cases module (registration happens at import) and return the case names."""
    from hrl_from_scratch.core.gradcheck import registered_cases

    for name in case_modules():
        importlib.import_module(name)
    return registered_cases()
