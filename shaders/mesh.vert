// raymarch bench's meshing route (raymarch.bench.mesh.MeshRoute): marching cubes' triangles,
// rasterised with the camera's view and projection.
uniform mat4 u_view_projection;
in vec3 in_position;
in vec3 in_normal;
out vec3 v_position;
out vec3 v_normal;
void main() {
    v_position = in_position;
    v_normal = in_normal;
    gl_Position = u_view_projection * vec4(in_position, 1.0);
}
