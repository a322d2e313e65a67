//! Our linkage renderer: instanced spheres and cylinders, lit and depth tested,
//! drawn offscreen in an egui_wgpu paint callback and copied into egui's pass.
//! It takes a plain `Scene` and knows nothing of the app or the calibration.

mod mesh;
mod scene;

pub use scene::{OrbitCamera, Scene, Segment, Sphere};

use std::sync::Arc;

use egui_wgpu::wgpu;
use nalgebra::{Matrix4, Rotation3, Vector3};
use wgpu::util::DeviceExt;

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Instance {
    model: [[f32; 4]; 4],
    color: [f32; 4],
}

struct Mesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl Mesh {
    fn new(device: &wgpu::Device, (v, i): (Vec<mesh::Vertex>, Vec<u32>), label: &str) -> Mesh {
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(&v),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: bytemuck::cast_slice(&i),
            usage: wgpu::BufferUsages::INDEX,
        });
        Mesh { vertices, indices, count: i.len() as u32 }
    }
}

struct Targets {
    size: [u32; 2],
    bind_group: wgpu::BindGroup,
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
}

/// GPU resources of the finger view, kept in egui_wgpu's callback resources.
pub struct LinkageRenderer {
    mesh_pipeline: wgpu::RenderPipeline,
    blit_pipeline: wgpu::RenderPipeline,
    blit_layout: wgpu::BindGroupLayout,
    sampler: wgpu::Sampler,
    globals: wgpu::Buffer,
    globals_bind_group: wgpu::BindGroup,
    sphere: Mesh,
    cylinder: Mesh,
    instances: wgpu::Buffer,
    instance_capacity: usize,
    targets: Option<Targets>,
    /// Instances drawn last frame: spheres, then cylinders.
    counts: (u32, u32),
    /// Instances of the last scene that did not fit the device's buffer limit.
    dropped: usize,
}

impl LinkageRenderer {
    /// Builds the pipelines and uploads the meshes once; `target_format` is the
    /// format of egui's pass.
    pub fn new(device: &wgpu::Device, target_format: wgpu::TextureFormat) -> LinkageRenderer {
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("finger globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("finger globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let globals_bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("finger globals"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry { binding: 0, resource: globals.as_entire_binding() }],
        });
        let (blit_pipeline, blit_layout) = blit_pipeline(device, target_format);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("finger blit"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let instance_capacity = 1024;
        LinkageRenderer {
            mesh_pipeline: mesh_pipeline(device, &globals_layout),
            blit_pipeline,
            blit_layout,
            sampler,
            globals,
            globals_bind_group,
            sphere: Mesh::new(device, mesh::uv_sphere(16, 24), "sphere"),
            cylinder: Mesh::new(device, mesh::cylinder(14), "cylinder"),
            instances: instance_buffer(device, instance_capacity),
            instance_capacity,
            targets: None,
            counts: (0, 0),
            dropped: 0,
        }
    }

    fn ensure_targets(&mut self, device: &wgpu::Device, size: [u32; 2]) {
        if self.targets.as_ref().is_some_and(|t| t.size == size) {
            return;
        }
        let extent = wgpu::Extent3d { width: size[0], height: size[1], depth_or_array_layers: 1 };
        let make = |format, usage, label| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        let color = make(
            COLOR_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            "finger colour",
        );
        let depth = make(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT, "finger depth");
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("finger blit"),
            layout: &self.blit_layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&color) },
                wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::Sampler(&self.sampler) },
            ],
        });
        self.targets = Some(Targets { size, bind_group, color, depth });
    }

    /// Uploads this frame's uniforms and instances and draws the scene offscreen.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        size: [u32; 2],
    ) {
        let size = [size[0].clamp(1, 8192), size[1].clamp(1, 8192)];
        self.ensure_targets(device, size);
        let aspect = size[0] as f32 / size[1] as f32;
        let eye = scene.camera.eye();
        let globals = Globals {
            view_proj: scene.camera.view_proj(aspect).into(),
            eye: [eye.x, eye.y, eye.z, 1.0],
            light_dir: [scene.light_dir.x, scene.light_dir.y, scene.light_dir.z, 0.0],
        };
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&globals));
        self.counts = self.upload_instances(device, queue, scene);
        self.draw(encoder, scene.background);
    }

    /// The scene's spheres, then its cylinders, as instances in one buffer;
    /// returns how many of each are drawn.
    fn upload_instances(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, scene: &Scene) -> (u32, u32) {
        let mut instances: Vec<Instance> = Vec::with_capacity(scene.spheres.len() + scene.segments.len());
        instances.extend(scene.spheres.iter().map(|s| Instance {
            model: (Matrix4::new_translation(&s.center) * Matrix4::new_scaling(s.radius)).into(),
            color: s.color,
        }));
        instances.extend(scene.segments.iter().filter_map(segment_instance));
        // Never ask for a buffer the device cannot have: draw what fits, and say so.
        let limit = max_instances(device.limits().max_buffer_size);
        if instances.len() > limit {
            if self.dropped == 0 {
                log::warn!(
                    "the finger view has {} shapes; {} fit the device's buffer limit, the rest are not drawn",
                    instances.len(),
                    limit
                );
            }
            self.dropped = instances.len() - limit;
            instances.truncate(limit);
        } else {
            self.dropped = 0;
        }
        let n_spheres = (scene.spheres.len() as u32).min(instances.len() as u32);
        let n_cylinders = instances.len() as u32 - n_spheres;
        if instances.len() > self.instance_capacity {
            self.instance_capacity = instances.len().next_power_of_two().min(limit);
            self.instances = instance_buffer(device, self.instance_capacity);
        }
        if !instances.is_empty() {
            queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&instances));
        }
        (n_spheres, n_cylinders)
    }

    /// The offscreen pass: cleared to `bg`, then the spheres and cylinders uploaded.
    fn draw(&self, encoder: &mut wgpu::CommandEncoder, bg: [f32; 4]) {
        let Some(t) = &self.targets else { return };
        let (n_spheres, n_cylinders) = self.counts;
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("finger view"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &t.color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: bg[0] as f64,
                        g: bg[1] as f64,
                        b: bg[2] as f64,
                        a: bg[3] as f64,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &t.depth,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.mesh_pipeline);
        pass.set_bind_group(0, &self.globals_bind_group, &[]);
        let stride = std::mem::size_of::<Instance>() as u64;
        for (mesh, first, count) in [(&self.sphere, 0, n_spheres), (&self.cylinder, n_spheres, n_cylinders)] {
            if count == 0 {
                continue;
            }
            pass.set_vertex_buffer(0, mesh.vertices.slice(..));
            pass.set_vertex_buffer(1, self.instances.slice(first as u64 * stride..(first + count) as u64 * stride));
            pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..mesh.count, 0, 0..count);
        }
    }

    /// Copies the offscreen view into egui's pass (viewport already set by egui).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'static>) {
        if let Some(t) = &self.targets {
            pass.set_pipeline(&self.blit_pipeline);
            pass.set_bind_group(0, &t.bind_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }

    /// Instances drawn in the last frame (spheres, cylinders).
    pub fn instance_counts(&self) -> (u32, u32) {
        self.counts
    }

    /// Instances of the last scene left out for the device's buffer limit.
    pub fn dropped_instances(&self) -> usize {
        self.dropped
    }
}

/// The lit, depth-tested pipeline of the instanced spheres and cylinders.
fn mesh_pipeline(device: &wgpu::Device, globals_layout: &wgpu::BindGroupLayout) -> wgpu::RenderPipeline {
    let mesh_shader = device.create_shader_module(wgpu::include_wgsl!("shaders/mesh.wgsl"));
    let mesh_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("finger mesh"),
        bind_group_layouts: &[Some(globals_layout)],
        immediate_size: 0,
    });
    let vertex_attrs = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
    let instance_attrs =
        wgpu::vertex_attr_array![2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4];
    let buffers = [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<mesh::Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &vertex_attrs,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &instance_attrs,
        }),
    ];
    let depth = wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(true),
        depth_compare: Some(wgpu::CompareFunction::Less),
        stencil: Default::default(),
        bias: Default::default(),
    };
    pipeline(device, "finger mesh", &mesh_layout, &mesh_shader, &buffers, Some(depth), COLOR_FORMAT)
}

/// The pipeline that copies the offscreen view into egui's pass, and the
/// layout of its texture and sampler.
fn blit_pipeline(
    device: &wgpu::Device,
    target_format: wgpu::TextureFormat,
) -> (wgpu::RenderPipeline, wgpu::BindGroupLayout) {
    let blit_shader = device.create_shader_module(wgpu::include_wgsl!("shaders/blit.wgsl"));
    let blit_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("finger blit"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    });
    let blit_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("finger blit"),
        bind_group_layouts: &[Some(&blit_layout)],
        immediate_size: 0,
    });
    let blit = pipeline(device, "finger blit", &blit_pipeline_layout, &blit_shader, &[], None, target_format);
    (blit, blit_layout)
}

/// A pipeline with entry points `vs_main` and `fs_main` drawing into `target`.
fn pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    buffers: &[Option<wgpu::VertexBufferLayout<'_>>],
    depth_stencil: Option<wgpu::DepthStencilState>,
    target: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers,
        },
        primitive: wgpu::PrimitiveState { cull_mode: None, ..Default::default() },
        depth_stencil,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(target.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// The most instances one frame may upload: `MAX_SCENE_INSTANCES`, and no more
/// than a buffer of `max_buffer_size` bytes holds.
pub fn max_instances(max_buffer_size: u64) -> usize {
    let fit = max_buffer_size / std::mem::size_of::<Instance>() as u64;
    (fit.min(crate::limits::MAX_SCENE_INSTANCES as u64) as usize).max(1)
}

fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("finger instances"),
        size: (capacity * std::mem::size_of::<Instance>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// The unit cylinder (radius 1, z from 0 to 1) placed on a segment.
fn segment_instance(s: &Segment) -> Option<Instance> {
    let d = s.b - s.a;
    let len = d.norm();
    if !len.is_finite() || len <= 1e-6 {
        return None;
    }
    let dir = d / len;
    let rot = Rotation3::rotation_between(&Vector3::z(), &dir)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f32::consts::PI));
    let m = Matrix4::new_translation(&s.a)
        * rot.to_homogeneous()
        * Matrix4::new_nonuniform_scaling(&Vector3::new(s.radius, s.radius, len));
    Some(Instance { model: m.into(), color: s.color })
}

/// The paint callback of the finger view: carries this frame's scene.
pub struct FingerViewCallback {
    pub scene: Arc<Scene>,
    /// Size of the view in physical pixels.
    pub size_px: [u32; 2],
}

impl egui_wgpu::CallbackTrait for FingerViewCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<LinkageRenderer>() {
            r.prepare(device, queue, encoder, &self.scene, self.size_px);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<LinkageRenderer>() {
            r.paint(pass);
        }
    }
}

/// Installs the renderer into egui_wgpu's resources (once per render state).
pub fn install(render_state: &egui_wgpu::RenderState) {
    let renderer = LinkageRenderer::new(&render_state.device, render_state.target_format);
    render_state.renderer.write().callback_resources.insert(renderer);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instance_uploads_stay_under_the_device_buffer_limit() {
        let size = std::mem::size_of::<Instance>() as u64;
        assert_eq!(size, 80);
        // WebGL2's usual 256 MiB and a small 1 MiB device.
        assert_eq!(max_instances(256 << 20), crate::limits::MAX_SCENE_INSTANCES.min((256 << 20) / 80));
        assert_eq!(max_instances(1 << 20), (1 << 20) / 80);
        assert!(max_instances(1 << 20) as u64 * size <= 1 << 20);
        assert_eq!(max_instances(u64::MAX), crate::limits::MAX_SCENE_INSTANCES);
        assert_eq!(max_instances(0), 1);
    }
}
