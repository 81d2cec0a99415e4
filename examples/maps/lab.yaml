# The lab of worlds/lab.toml: its walls drawn into a map_server map, 5 cm a pixel.
image: lab.pgm
resolution: 0.05
origin: [-4.5, -7.5, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
