"""Learning from demonstrations.

:mod:`tsrrlca.learning.cloning` is behavioural cloning (Algorithm 1 of the paper):
:func:`~tsrrlca.learning.cloning.clone_traces` turns every frame of a set of traces into an
r-state/r-action register of the trace DB (``docs/cloning.md``). The package itself imports
nothing, so that the command line stays quick to start.
"""

#: The default seed of the held-out tasks (here so that ``tsrrlca learn --help`` can show it).
HELDOUT_SEED = 2010
