tensile run timeout_1917ac42.cdn -t 0:0.01:0.2 -o out.csv  # timeout: seed 20261217 case 12983, from tests/ui/budget_instances.cdn
