# The default marker: four coloured balls (metres, hue in degrees). See docs/real-cameras.md, "Calibration and model files".
frame_id: marker                 # child frame of the published pose
colors:
  red:    {hue_deg: [340, 20], min_saturation: 0.35, min_value: 0.15}   # window may wrap
  green:  {hue_deg: [90, 150], min_saturation: 0.35, min_value: 0.15}
  blue:   {hue_deg: [205, 250], min_saturation: 0.35, min_value: 0.15}
  yellow: {hue_deg: [40, 70], min_saturation: 0.35, min_value: 0.15}
spheres:
  - {name: red_ball,    color: red,    center: [0.060,  0.000,  0.000], radius: 0.015}
  - {name: green_ball,  color: green,  center: [-0.030, 0.052,  0.000], radius: 0.015}
  - {name: blue_ball,   color: blue,   center: [-0.030, -0.052, 0.000], radius: 0.015}
  - {name: yellow_ball, color: yellow, center: [0.000,  0.000, -0.045], radius: 0.015}
sampling: {inner_points: 24, outer_points: 24}   # per sphere and camera, as in the paper
