// Instanced, lit meshes (bone cylinders, joint spheres, traces) into the
// offscreen colour + depth targets of the finger view.

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light_dir: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let model = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let world = model * vec4<f32>(v.position, 1.0);
    var out: VertexOut;
    out.clip = globals.view_proj * world;
    out.world = world.xyz;
    // Cylinders scale x and y alike and spheres uniformly, so M keeps normals' directions.
    out.normal = (model * vec4<f32>(v.normal, 0.0)).xyz;
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let l = normalize(globals.light_dir.xyz);
    let view = normalize(globals.eye.xyz - in.world);
    // Two-sided Lambert with a half-vector highlight and a fill light from below.
    let diffuse = abs(dot(n, l));
    let fill = 0.25 * max(dot(n, -l), 0.0);
    let h = normalize(l + view);
    let spec = pow(max(dot(n, h), 0.0), 32.0) * 0.35;
    let lit = in.color.rgb * (0.28 + 0.72 * diffuse + fill) + vec3<f32>(spec);
    return vec4<f32>(min(lit, vec3<f32>(1.0)), in.color.a);
}
