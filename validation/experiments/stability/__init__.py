"""Stability of both models compared by return maps: the MuJoCo biped's and the paper's
closed-loop reduced walker's stride maps on one Poincaré section (:mod:`.walkers`), their Floquet
multipliers by finite differences with a convergence check and their push basins by bisection
(:mod:`.floquet`), run and stored as a study (:mod:`.study`)."""
