tensile check oom_4ce218e0.cdn  # oom: seed 20261217 case 6628, from tests/codyn/op_simplify.cdn
