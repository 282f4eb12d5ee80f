tensile check timeout_63f5a58e.cdn  # timeout: seed 3 case 7712, from tests/codyn/exp_matrix_mixed.cdn
