#version 3.7;
global_settings { assumed_gamma 1.0 ambient_light rgb <1, 1, 1> max_trace_level 6 }
background { color rgb <0, 0, 0> }
camera { perspective location <0, 2, -7> right x*1.33333333 up y angle 51.7740088 look_at <0, 0.8, 0> }
light_source { <-4, 6, -5> color rgb <1, 1, 1> }
#include "mesh0.inc"
object { Mesh0 texture { pigment { color rgb <0.7, 0.7, 0.7> } finish { ambient rgb <0.1, 0.1, 0.1> diffuse 1 brilliance 1 specular 0 roughness 1 reflection { rgb <0, 0, 0> } } } }
sphere { <1.3, 1, 0>, 1 texture { pigment { color rgb <0.05, 0.05, 0.05> } finish { ambient rgb <0.1, 0.1, 0.1> diffuse 1 brilliance 1 specular 0.5 roughness 0.01 reflection { rgb <0.9, 0.9, 0.9> } } } }
plane { <0, 1, -0>, 0 texture { pigment { checker color rgb <0.1, 0.1, 0.1> color rgb <0.9, 0.9, 0.9> scale 1 } finish { ambient rgb <0.1, 0.1, 0.1> diffuse 1 brilliance 1 specular 0 roughness 1 reflection { rgb <0, 0, 0> } } } }
