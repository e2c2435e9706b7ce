image: map.pgm
origin: [0.0, 0.0, 0.0]
