ga: {population: 80}
ga_population: 50
tracking: {enabled: true}
debug_image: {compressed: {format: jpeg}}
