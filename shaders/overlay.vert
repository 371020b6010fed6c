// Text and panels of the window's overlay: positions in pixels from the top left corner,
// texture coordinates in texels of the font atlas.
uniform vec2 u_screen;      // framebuffer size in pixels
uniform vec2 u_atlas_size;  // atlas size in texels

in vec2 in_position;
in vec2 in_texel;
in vec4 in_color;

out vec2 v_uv;
out vec4 v_color;

void main() {
    vec2 ndc = vec2(in_position.x / u_screen.x * 2.0 - 1.0, 1.0 - in_position.y / u_screen.y * 2.0);
    gl_Position = vec4(ndc, 0.0, 1.0);
    v_uv = in_texel / u_atlas_size;  // atlas row 0 is the image's top row, uploaded first
    v_color = in_color;
}
