# A second marker with four hues of its own (cyan, magenta, orange, violet) in another layout: a node or
# `estimate` with several models (~models, --model twice) tells it from the default marker by colour alone.
# Used by the two-marker tests and the eye-to-hand servo demo, where it rides on the tool.
frame_id: tool_marker
colors:
  cyan:    {hue_deg: [165, 195], min_saturation: 0.5, min_value: 0.15}
  orange:  {hue_deg: [24, 36], min_saturation: 0.5, min_value: 0.15}
  violet:  {hue_deg: [258, 280], min_saturation: 0.5, min_value: 0.15}
  magenta: {hue_deg: [290, 330], min_saturation: 0.5, min_value: 0.15}
spheres:
  - {name: cyan_ball,    color: cyan,    center: [0.055,  0.020,  0.000], radius: 0.015}
  - {name: orange_ball,  color: orange,  center: [-0.045, 0.045,  0.000], radius: 0.015}
  - {name: violet_ball,  color: violet,  center: [-0.020, -0.055, 0.000], radius: 0.015}
  - {name: magenta_ball, color: magenta, center: [0.000,  0.000, -0.045], radius: 0.015}
sampling: {inner_points: 24, outer_points: 24}
