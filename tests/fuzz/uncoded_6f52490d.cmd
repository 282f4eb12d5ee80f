tensile test uncoded_6f52490d.cdn  # uncoded: seed 777 case 33554, from cdn/examples/vanderpol.golden.csv
