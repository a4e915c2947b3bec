# eval: vio-eval, trajectory accuracy (ATE/RPE).
