// Puts a rendered frame on the window. Exact mode copies texel for pixel (a full-resolution
// frame, so the screen holds what the headless renderer would write); otherwise the first
// u_extent texels of the image (a reduced-resolution frame) are stretched over the viewport
// with bilinear filtering. Used with shaders/fullscreen.vert.
uniform sampler2D u_image;
uniform bool u_exact;
uniform vec2 u_target;   // size of the whole picture on the screen, in pixels
uniform vec2 u_extent;   // texels of u_image that hold the picture

out vec4 frag;

void main() {
    if (u_exact) {
        frag = vec4(texelFetch(u_image, ivec2(gl_FragCoord.xy), 0).rgb, 1.0);
        return;
    }
    vec2 texel = clamp(gl_FragCoord.xy / u_target * u_extent, vec2(0.5), u_extent - 0.5);
    frag = vec4(texture(u_image, texel / vec2(textureSize(u_image, 0))).rgb, 1.0);
}
