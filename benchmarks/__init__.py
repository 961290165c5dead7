"""Benchmarks: our hand-written NumPy passes timed beside PyTorch autograd on the CPU.

    timing.py       median of repeated runs; thread pinning (torch.set_num_threads, BLAS env vars)
    torch_twins.py  the M3LSTM and the MDLSTM sweep written with torch tensors (same equations)
    recurrent.py    forward + backward rows: LSTM, M3LSTM soft and discrete, MDLSTM sweep
    throughput.py   RBM CD-1 updates/s, VectorTaxi steps/s, one actor-critic update
    torch_agent.py  the taxi actor-critic's update in torch with autograd (same agent, same rollout)
    against.py      rows against what a user would pick instead: that twin (episodes/s) and
                    scikit-learn's BernoulliRBM (fit time, held-out pseudo-likelihood)
    run.py          run_bench(quick, threads) -> the markdown tables of `hrl-from-scratch bench`

torch and scikit-learn are optional (the `bench` extra): without them their columns say
"not installed". Speed is measured here,
never by a timed assertion in a test.
"""
