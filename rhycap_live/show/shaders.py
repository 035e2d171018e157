"""GLSL (OpenGL 3.3 core) of the show, as module strings.

``LIT``: every solid thing (stage, dancers, lion heads, costumes, goals). Each vertex rides up
to four bones (``a_bones`` indices, ``a_weights`` summing to 1); a draw's bone matrices are
read from the float texture ``u_bones`` (four RGBA32F texels a matrix, its columns,
``BONE_TEXTURE_WIDTH`` texels a row):
instance ``i`` of a model with ``u_bone_count`` bones uses matrices ``u_base + i *
u_bone_count + b``. Rigid meshes weight one bone by 1, the costume blends four (linear blend
skinning). Colours are linear RGB; the fragment shader lights them with a soft sky/ground
ambient, a warm key light, a cool fill and a rim, and writes sRGB.

``FLAT``: unlit, alpha-blended floor decals (blob shadows, the planned path, the goal's halo),
world-space positions and RGBA colours.
"""

#: Texels a row of the bone texture (a multiple of 4, so a matrix never wraps a row).
BONE_TEXTURE_WIDTH = 1024

LIT_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec3 a_colour;
layout(location = 3) in vec4 a_bones;
layout(location = 4) in vec4 a_weights;

uniform sampler2D u_bones;
uniform int u_base;
uniform int u_bone_count;
uniform mat4 u_view_projection;

out vec3 v_world;
out vec3 v_normal;
out vec3 v_colour;

mat4 bone(float index) {
    int texel = 4 * (u_base + gl_InstanceID * u_bone_count + int(index));
    ivec2 at = ivec2(texel % 1024, texel / 1024);
    return mat4(texelFetch(u_bones, at, 0), texelFetch(u_bones, at + ivec2(1, 0), 0),
                texelFetch(u_bones, at + ivec2(2, 0), 0), texelFetch(u_bones, at + ivec2(3, 0), 0));
}

void main() {
    mat4 m = a_weights.x * bone(a_bones.x);
    if (a_weights.y > 0.0) {
        m += a_weights.y * bone(a_bones.y) + a_weights.z * bone(a_bones.z)
           + a_weights.w * bone(a_bones.w);
    }
    vec4 world = m * vec4(a_position, 1.0);
    v_world = world.xyz;
    v_normal = mat3(m) * a_normal;
    v_colour = a_colour;
    gl_Position = u_view_projection * world;
}
"""

LIT_FRAGMENT = """
#version 330 core
in vec3 v_world;
in vec3 v_normal;
in vec3 v_colour;

uniform vec3 u_eye;

out vec4 f_colour;

const vec3 KEY_DIR = normalize(vec3(0.45, 0.85, 0.35));
const vec3 KEY = vec3(1.00, 0.92, 0.80) * 0.80;
const vec3 FILL_DIR = normalize(vec3(-0.6, 0.4, -0.5));
const vec3 FILL = vec3(0.55, 0.65, 0.85) * 0.35;
const vec3 SKY = vec3(0.50, 0.55, 0.65);
const vec3 GROUND = vec3(0.30, 0.20, 0.15);

void main() {
    vec3 n = normalize(v_normal);
    vec3 view = normalize(u_eye - v_world);
    if (dot(n, view) < 0.0) n = -n;  // cloth and thin parts are seen from both sides
    float hemi = 0.5 + 0.5 * n.y;
    vec3 light = mix(GROUND, SKY, hemi) * 0.55;
    light += KEY * max(dot(n, KEY_DIR), 0.0);
    light += FILL * max(dot(n, FILL_DIR), 0.0);
    float rim = pow(1.0 - max(dot(n, view), 0.0), 3.0);
    vec3 h = normalize(KEY_DIR + view);
    float spec = pow(max(dot(n, h), 0.0), 40.0) * 0.12;
    vec3 linear = v_colour * light + rim * 0.18 * SKY + spec * KEY;
    f_colour = vec4(pow(clamp(linear, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
"""

FLAT_VERTEX = """
#version 330 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_colour;
uniform mat4 u_view_projection;
out vec4 v_colour;
void main() {
    v_colour = a_colour;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
"""

FLAT_FRAGMENT = """
#version 330 core
in vec4 v_colour;
out vec4 f_colour;
void main() {
    f_colour = vec4(pow(v_colour.rgb, vec3(1.0 / 2.2)), v_colour.a);
}
"""
