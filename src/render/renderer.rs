//! The pipelines and their uniforms. Preparing (writing uniforms) and painting (recording draw
//! calls into a render pass someone else opened) are kept apart, so the same renderer paints into
//! its own offscreen targets and into eframe's window.

use glam::Mat4;
use wgpu::util::DeviceExt;

use super::colormap::{class_colour, to_linear};
use super::{Camera, DrawSettings, EdgeColouring, RenderError, Scene, Shading};
use crate::analysis::Class;

/// The uniform block of `shaders/common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    plain: [f32; 4],
    undefined_colour: [f32; 4],
    highlight_colour: [f32; 4],
    range: [f32; 4],
    mode: [u32; 4],
    wire: [f32; 4],
    palette: [[f32; 4]; 5],
}

/// The format of the face-id target: face index + 1, 0 where there is no face.
pub const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Pipelines for one colour target format and sample count, the face-id pipeline, and the
/// uniform buffer they share.
pub struct Renderer {
    uniforms: wgpu::Buffer,
    mesh_layout: wgpu::BindGroupLayout,
    lines_layout: wgpu::BindGroupLayout,
    flat: wgpu::RenderPipeline,
    gouraud: wgpu::RenderPipeline,
    phong: wgpu::RenderPipeline,
    /// MVC-Phong where [`Scene`] asks for a depth pass: that pass, then one that shades each
    /// pixel's nearest face alone.
    depth_only: wgpu::RenderPipeline,
    phong_nearest: wgpu::RenderPipeline,
    wire: wgpu::RenderPipeline,
    highlight: wgpu::RenderPipeline,
    pick: wgpu::RenderPipeline,
    sample_count: u32,
}

fn storage_entry(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

fn uniform_entry() -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding: 0,
        visibility: wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

struct PipelineSpec<'a> {
    module: &'a wgpu::ShaderModule,
    vs: &'a str,
    fs: &'a str,
    format: wgpu::TextureFormat,
    samples: u32,
    topology: wgpu::PrimitiveTopology,
    blend: Option<wgpu::BlendState>,
    colour_writes: wgpu::ColorWrites,
    depth_write: bool,
    depth_compare: wgpu::CompareFunction,
    depth_bias: wgpu::DepthBiasState,
}

fn pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    s: PipelineSpec,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(s.fs),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: s.module,
            entry_point: Some(s.vs),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState {
            topology: s.topology,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(s.depth_write),
            depth_compare: Some(s.depth_compare),
            stencil: Default::default(),
            bias: s.depth_bias,
        }),
        multisample: wgpu::MultisampleState {
            count: s.samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: s.module,
            entry_point: Some(s.fs),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: s.format,
                blend: s.blend,
                write_mask: s.colour_writes,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Storage buffers the mesh pipelines read in one stage.
const MESH_STORAGE_BUFFERS: u32 = 5;

impl Renderer {
    /// Whether `device`, of `adapter`, can run these pipelines: they read the mesh from storage
    /// buffers in the vertex stage, which some GL and GLES devices cannot (making the
    /// pipelines there would be a validation error, which panics).
    pub fn check_device(adapter: &wgpu::Adapter, device: &wgpu::Device) -> Result<(), RenderError> {
        let flags = adapter.get_downlevel_capabilities().flags;
        if !flags.contains(wgpu::DownlevelFlags::VERTEX_STORAGE) {
            return Err(RenderError::Unsupported(
                "it cannot read storage buffers in vertex shaders".into(),
            ));
        }
        let n = device.limits().max_storage_buffers_per_shader_stage;
        if n < MESH_STORAGE_BUFFERS {
            return Err(RenderError::Unsupported(format!(
                "it allows {n} storage buffers in a shader stage, and a mesh takes \
                 {MESH_STORAGE_BUFFERS}"
            )));
        }
        Ok(())
    }

    /// Pipelines drawing into `format` with `sample_count` samples (1 or 4).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat, sample_count: u32) -> Renderer {
        let mesh_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("mesh.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                concat!(
                    include_str!("../../shaders/common.wgsl"),
                    include_str!("../../shaders/mesh.wgsl")
                )
                .into(),
            ),
        });
        let lines_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("lines.wgsl"),
            source: wgpu::ShaderSource::Wgsl(
                concat!(
                    include_str!("../../shaders/common.wgsl"),
                    include_str!("../../shaders/lines.wgsl")
                )
                .into(),
            ),
        });
        let mesh_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("mesh"),
            entries: &[
                uniform_entry(),
                storage_entry(1),
                storage_entry(2),
                storage_entry(3),
                storage_entry(4),
                storage_entry(5),
            ],
        });
        let lines_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("lines"),
            entries: &[uniform_entry(), storage_entry(1), storage_entry(2)],
        });
        let mesh_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("mesh"),
            bind_group_layouts: &[Some(&mesh_layout)],
            immediate_size: 0,
        });
        let lines_pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("lines"),
            bind_group_layouts: &[Some(&lines_layout)],
            immediate_size: 0,
        });
        // Faces are pushed back a little so that edges drawn on them win the depth test: toward
        // 0, as depth is reversed (1 near, 0 far).
        let push_back = wgpu::DepthBiasState {
            constant: -2,
            slope_scale: -1.0,
            clamp: 0.0,
        };
        let mesh_spec = |fs, format, samples| PipelineSpec {
            module: &mesh_module,
            vs: "vs_mesh",
            fs,
            format,
            samples,
            topology: wgpu::PrimitiveTopology::TriangleList,
            blend: None,
            colour_writes: wgpu::ColorWrites::ALL,
            depth_write: true,
            // Or equal: a steep face's push back can reach the far plane's 0, which is also the
            // cleared depth (a sphere drawn into one pixel was background).
            depth_compare: wgpu::CompareFunction::GreaterEqual,
            depth_bias: push_back,
        };
        let lines_spec = |vs| PipelineSpec {
            module: &lines_module,
            vs,
            fs: "fs_lines",
            format,
            samples: sample_count,
            topology: wgpu::PrimitiveTopology::LineList,
            blend: Some(wgpu::BlendState::ALPHA_BLENDING),
            colour_writes: wgpu::ColorWrites::ALL,
            depth_write: false,
            depth_compare: wgpu::CompareFunction::GreaterEqual,
            depth_bias: Default::default(),
        };
        let uniforms = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("uniforms"),
            contents: bytemuck::bytes_of(&Uniforms::zeroed()),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        Renderer {
            flat: pipeline(device, &mesh_pl, mesh_spec("fs_flat", format, sample_count)),
            gouraud: pipeline(
                device,
                &mesh_pl,
                mesh_spec("fs_gouraud", format, sample_count),
            ),
            phong: pipeline(
                device,
                &mesh_pl,
                mesh_spec("fs_phong", format, sample_count),
            ),
            depth_only: pipeline(
                device,
                &mesh_pl,
                PipelineSpec {
                    colour_writes: wgpu::ColorWrites::empty(),
                    ..mesh_spec("fs_depth", format, sample_count)
                },
            ),
            // The same depth, bias and all, as the depth pass left: the last of equally near
            // faces is seen, as with one pass.
            phong_nearest: pipeline(
                device,
                &mesh_pl,
                PipelineSpec {
                    depth_write: false,
                    depth_compare: wgpu::CompareFunction::Equal,
                    ..mesh_spec("fs_phong", format, sample_count)
                },
            ),
            pick: pipeline(device, &mesh_pl, mesh_spec("fs_pick", ID_FORMAT, 1)),
            wire: pipeline(device, &lines_pl, lines_spec("vs_wire")),
            highlight: pipeline(device, &lines_pl, lines_spec("vs_highlight")),
            uniforms,
            mesh_layout,
            lines_layout,
            sample_count,
        }
    }

    /// The colour target's sample count the pipelines were made for.
    pub fn sample_count(&self) -> u32 {
        self.sample_count
    }

    pub(super) fn mesh_bind_group(
        &self,
        device: &wgpu::Device,
        buffers: [&wgpu::Buffer; 5],
    ) -> wgpu::BindGroup {
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: self.uniforms.as_entire_binding(),
        }];
        for (i, b) in buffers.iter().enumerate() {
            entries.push(wgpu::BindGroupEntry {
                binding: i as u32 + 1,
                resource: b.as_entire_binding(),
            });
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("mesh"),
            layout: &self.mesh_layout,
            entries: &entries,
        })
    }

    pub(super) fn lines_bind_group(
        &self,
        device: &wgpu::Device,
        verts: &wgpu::Buffer,
        edges: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("lines"),
            layout: &self.lines_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: verts.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: edges.as_entire_binding(),
                },
            ],
        })
    }

    /// Writes the uniforms for one frame: camera, lighting, colour mode and range.
    pub fn prepare(
        &self,
        queue: &wgpu::Queue,
        scene: &Scene,
        camera: &Camera,
        s: &DrawSettings,
        aspect: f32,
    ) {
        let view_proj: Mat4 = camera.view_proj(aspect);
        let rgba = |c: [f32; 3], a: f32| {
            let l = to_linear(c);
            [l[0], l[1], l[2], a]
        };
        let mut palette = [[0.0; 4]; 5];
        for c in Class::ALL {
            palette[c as usize] = rgba(class_colour(c), 1.0);
        }
        // A range past f32 in scene units is taken to its end: faded or saturated, as asked.
        let range = scene.scene_units(s.range, s.colour.length_power());
        let range = if range > 0.0 {
            range.clamp(f64::from(f32::MIN_POSITIVE), f64::from(f32::MAX)) as f32
        } else {
            1.0
        };
        // As the edges' κ: a pair, so an edge just past τ is not rounded onto it.
        let [tau_hi, tau_lo] =
            super::scene::split(Some(scene.scene_units(s.tau, 1))).map(f32::from_bits);
        let u = Uniforms {
            view_proj: view_proj.to_cols_array_2d(),
            eye: camera.eye().extend(1.0).to_array(),
            light: [
                s.lighting.ambient,
                s.lighting.diffuse,
                s.lighting.specular,
                s.lighting.shininess,
            ],
            plain: rgba(s.plain_colour, 1.0),
            undefined_colour: rgba([0.35, 0.35, 0.35], 1.0),
            highlight_colour: rgba([1.0, 0.55, 0.0], 0.45),
            range: [range, tau_hi, tau_lo, 0.0],
            mode: [
                s.colour.shader_mode(),
                s.highlight.map_or(0, |f| f.0 + 1),
                (s.edge_colouring == EdgeColouring::Sign) as u32,
                0,
            ],
            wire: rgba([0.08, 0.08, 0.08], 0.6),
            palette,
        };
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
    }

    /// Records the draw calls for `scene` into a pass whose targets match this renderer, with
    /// a depth buffer cleared to 0: depth is reversed (1 near, 0 far; nearer passes).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>, scene: &Scene, s: &DrawSettings) {
        pass.set_bind_group(0, &scene.mesh_group, &[]);
        let faces = match s.shading {
            Shading::Flat => &self.flat,
            Shading::Gouraud => &self.gouraud,
            Shading::Phong if scene.draws_depth_first() => {
                pass.set_pipeline(&self.depth_only);
                pass.draw(0..3 * scene.triangle_count, 0..1);
                &self.phong_nearest
            }
            Shading::Phong => &self.phong,
        };
        pass.set_pipeline(faces);
        pass.draw(0..3 * scene.triangle_count, 0..1);
        if s.wireframe {
            pass.set_pipeline(&self.wire);
            pass.set_bind_group(0, &scene.wire_group, &[]);
            pass.draw(0..2 * scene.edge_count, 0..1);
        }
        if s.highlight.is_some() && scene.highlight_count > 0 {
            pass.set_pipeline(&self.highlight);
            pass.set_bind_group(0, &scene.highlight_group, &[]);
            pass.draw(0..2 * scene.highlight_count, 0..1);
        }
    }

    /// Records the face-id pass (an [`ID_FORMAT`] target, one sample).
    pub fn paint_ids(&self, pass: &mut wgpu::RenderPass<'_>, scene: &Scene) {
        pass.set_pipeline(&self.pick);
        pass.set_bind_group(0, &scene.mesh_group, &[]);
        pass.draw(0..3 * scene.triangle_count, 0..1);
    }
}

impl Uniforms {
    fn zeroed() -> Uniforms {
        bytemuck::Zeroable::zeroed()
    }
}
