// raymarch bench's meshing route (raymarch.bench.mesh.MeshRoute): a lit triangle's colour, and
// its distance from the eye in the second target.
uniform vec3 u_eye;
uniform vec3 u_light_dir;
in vec3 v_position;
in vec3 v_normal;
layout(location = 0) out vec4 color;
layout(location = 1) out vec4 distance;
void main() {
    vec3 n = normalize(v_normal);
    vec3 to_eye = normalize(u_eye - v_position);
    if (dot(n, to_eye) < 0.0) n = -n;
    float light = 0.2 + 0.8 * max(dot(n, u_light_dir), 0.0);
    color = vec4(vec3(0.8, 0.5, 0.2) * light, 1.0);
    distance = vec4(length(v_position - u_eye), 1.0, 0.0, 0.0);
}
