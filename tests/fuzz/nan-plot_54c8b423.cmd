tensile plot nan-plot_54c8b423.golden.csv -o out.svg --phase-at 1e308  # nan-plot: seed 4242 case 11732, from cdn/examples/matsuoka.golden.csv
