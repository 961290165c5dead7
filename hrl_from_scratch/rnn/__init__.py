"""Recurrent cells with hand-written BPTT: LSTM, MDLSTM and the gated multiscale M3LSTM."""
