tensile check timeout_many_actions_one_node.cdn --display '*'  # timeout: seed 20261217 case 653, from cdn/examples/adaptive_hopf.cdn
