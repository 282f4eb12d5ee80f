tensile plot nan-plot_huge.csv -o out.svg  # nan-plot: fixed (NaN coordinates for a range wider than f64::MAX)
