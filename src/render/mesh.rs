//! Unit meshes, built once and uploaded once.

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
}

/// A unit sphere centred at the origin.
pub fn uv_sphere(rings: u32, sectors: u32) -> (Vec<Vertex>, Vec<u32>) {
    let mut v = Vec::new();
    let mut i = Vec::new();
    for r in 0..=rings {
        let phi = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..=sectors {
            let theta = std::f32::consts::TAU * s as f32 / sectors as f32;
            let p = [phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos()];
            v.push(Vertex { position: p, normal: p });
        }
    }
    let w = sectors + 1;
    for r in 0..rings {
        for s in 0..sectors {
            let a = r * w + s;
            i.extend_from_slice(&[a, a + w, a + 1, a + 1, a + w, a + w + 1]);
        }
    }
    (v, i)
}

/// A unit open cylinder: radius 1 around z, from z = 0 to z = 1.
pub fn cylinder(sectors: u32) -> (Vec<Vertex>, Vec<u32>) {
    let mut v = Vec::new();
    let mut i = Vec::new();
    for s in 0..=sectors {
        let theta = std::f32::consts::TAU * s as f32 / sectors as f32;
        let (y, x) = theta.sin_cos();
        v.push(Vertex { position: [x, y, 0.0], normal: [x, y, 0.0] });
        v.push(Vertex { position: [x, y, 1.0], normal: [x, y, 0.0] });
    }
    for s in 0..sectors {
        let a = 2 * s;
        i.extend_from_slice(&[a, a + 2, a + 1, a + 1, a + 2, a + 3]);
    }
    (v, i)
}
