"""The paper's experiments (`fuzzy-avoid experiment NAME`), one module each, on one skeleton
(:mod:`.skeleton`: options, controllers, guards, progress, output; :mod:`.common`: the
provenance every result carries).

Beside them the measuring instruments they share: :mod:`.evaluation` (navigation runs on
the batch simulator), :mod:`.baselines` (the controllers compared) and :mod:`.visibility`
(shortest paths).
"""

#: The experiment modules, in the order a report runs them.
EXPERIMENTS = ("fig8", "table3", "table5", "compare", "rl_variants", "learning_curve",
               "table6", "table7", "generalize")
