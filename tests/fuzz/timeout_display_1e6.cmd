tensile check timeout_display_1e6.cdn --display '*'  # timeout: seed 20261217 case 53405, from tests/ui/budget_variables.cdn
