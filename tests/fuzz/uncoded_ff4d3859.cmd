tensile test uncoded_ff4d3859.cdn --seed 0  # uncoded: seed 20261217 case 788, from cdn/controllers/ik2.golden.csv
