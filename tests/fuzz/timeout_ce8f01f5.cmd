tensile test timeout_ce8f01f5.cdn  # timeout: seed 3 case 5168, from tests/codyn/exp_counter.cdn
