"""The benchmark harnesses of ``assemblycomplete bench NAME``: each runs a fast path beside its
plain oracle on the same input, prints medians and the ratio, and checks that both give the
same answer (``*_same_answer``).

``similarity`` (S_com, full and incremental), ``stability`` (one-shot and incremental analysis),
``masks`` (the action masks and the exact similarity mask), ``policy`` (the PPO policy's
rollout and training step), ``complete`` (greedy completions end to end); ``common`` holds the
timing helper and the library lookup they share. The command line names each by its module
path (``cli/bench.py``).
"""
