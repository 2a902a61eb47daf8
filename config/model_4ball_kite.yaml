# The default marker's four hues (the same colour classes) in another layout, a kite: with the default marker
# in one node (~models), the two share every colour and the exclusion rule keeps a ball from serving both.
frame_id: kite_marker
colors:
  red:    {hue_deg: [340, 20], min_saturation: 0.5, min_value: 0.15}
  green:  {hue_deg: [90, 150], min_saturation: 0.5, min_value: 0.15}
  blue:   {hue_deg: [205, 250], min_saturation: 0.5, min_value: 0.15}
  yellow: {hue_deg: [40, 70], min_saturation: 0.5, min_value: 0.15}
spheres:
  - {name: red_ball,    color: red,    center: [0.000,  0.070,  0.000], radius: 0.015}
  - {name: green_ball,  color: green,  center: [0.045,  0.000,  0.000], radius: 0.015}
  - {name: blue_ball,   color: blue,   center: [0.000, -0.040,  0.000], radius: 0.015}
  - {name: yellow_ball, color: yellow, center: [-0.045, 0.000, -0.030], radius: 0.015}
sampling: {inner_points: 24, outer_points: 24}
