"""rl-zoo3 hyperparameter files of sb3-aux, one per method (installed as ``sb3_aux.zoo_configs``)."""
