preset: paper
search: {mode: box, x_range: [-0.2, 0.2]}
