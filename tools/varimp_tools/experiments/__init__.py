"""The experiments of both papers on one footing: the comparisons behind every verdict (stats), the claims registry's
types (registry), and each paper's claims as the paper states them with their judges (paper1_claims; paper2_claims,
paper2_samples, paper2_judge)."""
