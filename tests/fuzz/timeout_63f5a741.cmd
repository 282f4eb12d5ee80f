tensile check timeout_63f5a741.cdn --display 'robot.*'  # timeout: seed 20261217 case 1496, from tests/codyn/sel_not.cdn
