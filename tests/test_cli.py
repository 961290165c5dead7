import subprocess
import sys

import pytest

from hrl_from_scratch.cli import main


def test_gradcheck_prints_the_table(capsys):
    assert main(["gradcheck", "--case", "linear"]) == 0
    out = capsys.readouterr().out
    assert "linear" in out and "pass" in out and "0 failed" in out


def test_gradcheck_unknown_case_exits_2(capsys):
    assert main(["gradcheck", "--case", "nope"]) == 2
    assert "--case" in capsys.readouterr().err


def test_equations_lists_all_thirteen(capsys):
    assert main(["equations"]) == 0
    out = capsys.readouterr().out
    assert all(f"({n})" in out for n in range(1, 14))


def test_unknown_command_exits_2():
    with pytest.raises(SystemExit) as e:
        main(["fly"])
    assert e.value.code == 2


def test_python_dash_m_entry_point():
    r = subprocess.run([sys.executable, "-m", "hrl_from_scratch", "equations"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "(12)" in r.stdout
