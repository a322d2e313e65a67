//! The plain scene the renderer draws: spheres, segments and a camera. It knows
//! nothing of fingers or calibration.

use nalgebra::{Matrix4, Point3, Vector3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center: Vector3<f32>,
    pub radius: f32,
    pub color: [f32; 4],
}

/// A cylinder between two points (bones, axes, trace pieces).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub a: Vector3<f32>,
    pub b: Vector3<f32>,
    pub radius: f32,
    pub color: [f32; 4],
}

/// An orbit camera about `target`, in a basis (`right`, `up`, `back`) chosen by
/// the caller so that yaw = pitch = 0 looks along -`back`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    pub target: Vector3<f32>,
    pub distance: f32,
    pub yaw: f32,
    pub pitch: f32,
    pub basis: [Vector3<f32>; 3],
    pub fov_y: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        OrbitCamera {
            target: Vector3::zeros(),
            distance: 300.0,
            yaw: 0.0,
            pitch: 0.0,
            basis: [Vector3::x(), Vector3::y(), Vector3::z()],
            fov_y: 35f32.to_radians(),
        }
    }
}

impl OrbitCamera {
    pub fn eye(&self) -> Vector3<f32> {
        let [r, u, b] = self.basis;
        let dir =
            b * (self.pitch.cos() * self.yaw.cos()) + r * (self.pitch.cos() * self.yaw.sin()) + u * self.pitch.sin();
        self.target + dir * self.distance
    }

    /// View-projection with wgpu's 0..1 depth range.
    pub fn view_proj(&self, aspect: f32) -> Matrix4<f32> {
        let eye = self.eye();
        let up = self.basis[1];
        let view = Matrix4::look_at_rh(&Point3::from(eye), &Point3::from(self.target), &up);
        let near = (self.distance * 0.05).max(1e-3);
        let far = self.distance * 20.0 + 10.0;
        let proj = nalgebra::Perspective3::new(aspect.max(1e-3), self.fov_y, near, far).to_homogeneous();
        #[rustfmt::skip]
        let gl_to_wgpu = Matrix4::new(
            1.0, 0.0, 0.0, 0.0,
            0.0, 1.0, 0.0, 0.0,
            0.0, 0.0, 0.5, 0.5,
            0.0, 0.0, 0.0, 1.0,
        );
        gl_to_wgpu * proj * view
    }

    /// Drag to rotate (pixels).
    pub fn rotate(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-1.5, 1.5);
    }

    /// Pan in the view plane by a drag of (dx, dy) pixels on a view `height` pixels tall.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let eye = self.eye();
        let fwd = (self.target - eye).normalize();
        let right = fwd.cross(&self.basis[1]).normalize();
        let up = right.cross(&fwd);
        let per_px = 2.0 * self.distance * (self.fov_y / 2.0).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * per_px;
    }

    pub fn zoom(&mut self, factor: f32) {
        self.distance = (self.distance * factor).clamp(1.0, 1e5);
    }

    /// Frames the points: target at their centre, distance to fit their radius.
    pub fn fit(&mut self, points: &[Vector3<f32>]) {
        if points.is_empty() {
            return;
        }
        let (mut lo, mut hi) = (points[0], points[0]);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        self.target = (lo + hi) / 2.0;
        let radius = points.iter().map(|p| (p - self.target).norm()).fold(1.0f32, f32::max);
        self.distance = radius / (self.fov_y / 2.0).sin() * 1.1;
    }
}

/// Everything the finger view draws in one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    pub spheres: Vec<Sphere>,
    pub segments: Vec<Segment>,
    pub camera: OrbitCamera,
    pub background: [f32; 4],
    pub light_dir: Vector3<f32>,
}

impl Scene {
    pub fn polyline(&mut self, points: &[Vector3<f32>], radius: f32, color: [f32; 4], dashed: bool) {
        for (k, w) in points.windows(2).enumerate() {
            if dashed && k % 3 == 2 {
                continue;
            }
            self.segments.push(Segment { a: w[0], b: w[1], radius, color });
        }
    }
}
