tensile check oom_4ce21a93.cdn  # oom: seed 20261217 case 13078, from tests/ui/compile_matrix_constraint_loop.cdn
