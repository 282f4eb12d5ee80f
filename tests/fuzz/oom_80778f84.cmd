tensile run oom_80778f84.cdn -t 0:0.01:0.2 -o out.csv  # oom: seed 20261217 case 9885, from tests/ui/budget_instances.cdn
