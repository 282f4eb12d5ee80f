tensile plot uncoded_plot_cell.csv -o out.svg  # uncoded: fixed (now E805)
