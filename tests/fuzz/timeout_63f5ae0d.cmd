tensile check timeout_63f5ae0d.cdn  # timeout: seed 20261217 case 4178, from tests/codyn/edge_chain_end.cdn
