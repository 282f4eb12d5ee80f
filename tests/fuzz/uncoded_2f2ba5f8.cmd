tensile test uncoded_2f2ba5f8.cdn  # uncoded: seed 20261217 case 44962, from cdn/examples/adaptive_hopf.golden.csv
