tensile run timeout_1917a576.cdn -t 0:0.01:0.2 -o out.csv --integrator rk4  # timeout: seed 20261217 case 2668, from tests/codyn/sel_subset.cdn
