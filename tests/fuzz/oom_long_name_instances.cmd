tensile run oom_long_name_instances.cdn -t 0:0.01:0.2 -o out.csv  # oom: seed 20261219 case 11913, from tests/ui/budget_instances.cdn
