// The drawn field at the points of a grid, for meshing (raymarch export-mesh): the same field()
// that the tracer finds the zero of, sheets and solids included (positive inside).
// One draw covers a slab of z-planes: the framebuffer is u_grid_rows rows for every four planes,
// the four channels of a pixel holding four consecutive planes. Pixel (i, j + b * rows), channel
// c is grid point (i, j, u_grid_first + 4 b + c).

#include "lib/surfaces.glsl"

uniform vec3  u_grid_origin;  // world position of grid point (0, 0, 0)
uniform float u_grid_step;    // distance between neighbouring grid points
uniform int   u_grid_rows;    // grid points along y
uniform int   u_grid_first;   // the first z-plane of this slab

out vec4 frag;

void main() {
    ivec2 pixel = ivec2(gl_FragCoord.xy);
    int block = pixel.y / u_grid_rows;
    int j = pixel.y - block * u_grid_rows;
    int k = u_grid_first + 4 * block;
    vec3 index = vec3(float(pixel.x), float(j), float(k));
    vec3 p = u_grid_origin + u_grid_step * index;
    vec3 dz = vec3(0.0, 0.0, u_grid_step);
    frag = vec4(field(p), field(p + dz), field(p + 2.0 * dz), field(p + 3.0 * dz));
}
