// The explorer's supersampling resolve: the sum of N x N linear-light passes (float, or 8-bit
// with each sample pre-scaled) to sRGB on the canvas, as raymarch.gl.renderer.Renderer.color
// averages them on the host. Not an entry shader of the desktop (raymarch.gl.shaders.ENTRY_SHADERS):
// raymarch.web.page.resolve_source loads it in the es dialect for the page only.

#include "lib/common.glsl"

uniform sampler2D u_sum;
uniform float u_norm;      // what the sum is multiplied by to make the mean of the samples so far
uniform bool  u_weighted;  // a transparent scene: colours were summed weighted by coverage
uniform bool  u_alpha;     // write the coverage as alpha (transparent scenes), else 1

out vec4 frag;

void main() {
    vec4 s = texelFetch(u_sum, ivec2(gl_FragCoord.xy), 0);
    vec3 rgb = u_weighted ? s.rgb / max(s.a, 1e-12) : s.rgb * u_norm;
    frag = vec4(linear_to_srgb(rgb), u_alpha ? clamp(s.a * u_norm, 0.0, 1.0) : 1.0);
}
