"""Exercises with a checker: write a piece of the library yourself and have it checked at once.

Each exercise module holds the task (its docstring, with the equation, the signature and the
shapes), a `stub` to copy into a notebook, the checker, and the typical mistakes the checker
recognises. A checker calls your function on several small random inputs (batch 1 and width 1
included), compares every output with the library's own implementation (and with central
differences where the output is a gradient) and returns a Report that prints as one paragraph:
passed, failed (which output, the worst relative error, where, and a hint) or not attempted yet.

    nb  checker                          your function            solution in the library
    00  check_numerical_gradient         numerical_grad           core.gradcheck.numerical_grad
    01  check_cd_gradient                cd_gradient              rbm.cd.cd_gradient
    03  check_lstm_step_backward         lstm_step_backward       LSTMCell.step_backward
    04  check_mdlstm_direction_backward  mdlstm_step_backward     MDLSTMCell.step_backward
    05  check_straight_through_backward  straight_through_backward  rnn.slope (same name)
    05  check_cell_update                cell_update              rnn.m3lstm_step.cell_update
    06  check_dueling_head_backward      dueling_head_backward    DuelingHead.backward
    06  check_gae                        lambda_returns           agents.targets.lambda_returns
Each function's signature mirrors its solution's (a method's `self` becomes the first argument);
the module of each exercise gives the signature, the shapes and the equations. A lesson shows the
solution only after its exercise: `viz.source.show_solution(name)` displays SOLUTIONS[name].
"""

from hrl_from_scratch.exercises import (
    cd_gradient,
    cell_update,
    dueling_head,
    gae,
    lstm_step,
    mdlstm_step,
    numerical_gradient,
    straight_through,
)
from hrl_from_scratch.exercises.cd_gradient import check_cd_gradient
from hrl_from_scratch.exercises.cell_update import check_cell_update
from hrl_from_scratch.exercises.dueling_head import check_dueling_head_backward
from hrl_from_scratch.exercises.gae import check_gae
from hrl_from_scratch.exercises.lstm_step import check_lstm_step_backward
from hrl_from_scratch.exercises.mdlstm_step import check_mdlstm_direction_backward
from hrl_from_scratch.exercises.numerical_gradient import check_numerical_gradient
from hrl_from_scratch.exercises.report import Report
from hrl_from_scratch.exercises.straight_through import check_straight_through_backward

_MODULES = (numerical_gradient, cd_gradient, lstm_step, mdlstm_step, straight_through,
            cell_update, dueling_head, gae)
# exercise name -> the library's functions that solve it (viz.source.show_solution shows them)
SOLUTIONS = {m.EXERCISE: m.SOLUTION for m in _MODULES}
# exercise name -> the name of its checker
CHECKERS = {m.EXERCISE: next(name for name in vars(m) if name.startswith("check_"))
            for m in _MODULES}

__all__ = ["CHECKERS", "SOLUTIONS", "Report", "check_cd_gradient", "check_cell_update",
           "check_dueling_head_backward", "check_gae", "check_lstm_step_backward",
           "check_mdlstm_direction_backward", "check_numerical_gradient",
           "check_straight_through_backward"]
