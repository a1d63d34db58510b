//! Headless wgpu rendering of the robot's camera: RGB, depth and the goal mask in one pass,
//! read back once, straight into a frame body.

use sacnav_shared::FrameLayout;
use wgpu::util::DeviceExt;

use super::scene::{Vertex, floor_triangles};
use crate::home::Floor;
use crate::{CAMERA_FOV, CAMERA_HEIGHT, Pose2};

/// Nearest and farthest rendered distance, metres.
const NEAR: f32 = 0.05;
const FAR: f32 = 50.0;

/// Why rendering is not possible or failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No Vulkan adapter.
    #[error(
        "no Vulkan adapter found ({0}); on a machine without a GPU install Mesa's software renderer: apt-get install mesa-vulkan-drivers libvulkan1"
    )]
    NoAdapter(String),
    /// The device could not be created.
    #[error("cannot create a wgpu device: {0}")]
    Device(String),
    /// Reading the images back failed.
    #[error("reading back the rendered images failed: {0}")]
    Readback(String),
    /// The frame body does not match the renderer's resolution.
    #[error("frame layout is {layout_w}x{layout_h}, the renderer draws {w}x{h}")]
    Size {
        /// Layout width.
        layout_w: usize,
        /// Layout height.
        layout_h: usize,
        /// Renderer width.
        w: usize,
        /// Renderer height.
        h: usize,
    },
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct CameraUniform {
    view_proj: [[f32; 4]; 4],
    view: [[f32; 4]; 4],
    goal: u32,
    pad: [u32; 3],
}

struct Target {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    bytes_per_pixel: u32,
}

/// A renderer of one resolution, holding the current floor's triangles on the device.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    targets: [Target; 3],
    zbuffer: wgpu::TextureView,
    /// Triangles of each floor slot.
    floors: Vec<Option<(wgpu::Buffer, u32)>>,
    /// Size of one view.
    width: u32,
    height: u32,
    /// Tiles per row and rows of tiles in the targets.
    cols: u32,
    rows: u32,
    uniform_stride: u64,
    adapter_name: String,
}

/// One view of a batch: where the camera is, which goal the mask shows, which floor slot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Camera pose.
    pub pose: Pose2,
    /// Goal class of the mask.
    pub goal_class: u32,
    /// Floor slot (see [`Renderer::set_floor_slot`]).
    pub slot: usize,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("adapter", &self.adapter_name)
            .field("size", &(self.width, self.height))
            .finish()
    }
}

fn padded_row(width: u32, bytes_per_pixel: u32) -> u32 {
    (width * bytes_per_pixel).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
}

/// Column-major 4×4 product a·b.
fn mul(a: &[[f32; 4]; 4], b: &[[f32; 4]; 4]) -> [[f32; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for (c, col) in out.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    out
}

/// View (world to camera; the camera looks along −z with y up) and projection matrices for a
/// camera at `pose`, column-major.
pub fn camera_matrices(pose: Pose2, aspect: f32) -> ([[f32; 4]; 4], [[f32; 4]; 4]) {
    let (c, s) = (pose.yaw.cos(), pose.yaw.sin());
    let eye = [pose.x, pose.y, CAMERA_HEIGHT];
    let right = [s, -c, 0.0];
    let up = [0.0, 0.0, 1.0];
    let back = [-c, -s, 0.0];
    let dot = |a: [f32; 3], b: [f32; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let rows = [right, up, back];
    let mut view = [[0.0; 4]; 4];
    for (r, axis) in rows.iter().enumerate() {
        for k in 0..3 {
            view[k][r] = axis[k];
        }
        view[3][r] = -dot(*axis, eye);
    }
    view[3][3] = 1.0;
    let f = 1.0 / (CAMERA_FOV / 2.0).tan();
    let mut proj = [[0.0; 4]; 4];
    proj[0][0] = f / aspect;
    proj[1][1] = f;
    proj[2][2] = FAR / (NEAR - FAR);
    proj[3][2] = NEAR * FAR / (NEAR - FAR);
    proj[2][3] = -1.0;
    (view, proj)
}

impl Renderer {
    /// A renderer for `width` × `height` images on the first Vulkan adapter (a GPU, or Mesa's
    /// lavapipe on the CPU).
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        Self::tiled(width, height, 1)
    }

    /// A renderer that draws up to `tiles` views of `width` × `height` together, as tiles of
    /// one target, with one readback for all of them.
    pub fn tiled(width: u32, height: u32, tiles: u32) -> Result<Self, RenderError> {
        let tiles = tiles.max(1);
        let cols = (f64::from(tiles).sqrt().ceil() as u32).max(1);
        let rows = tiles.div_ceil(cols);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends: wgpu::Backends::VULKAN,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..wgpu::RequestAdapterOptions::default()
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let adapter_name = adapter.get_info().name;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("sacnav-render"),
            ..wgpu::DeviceDescriptor::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("sacnav-camera"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let align = u64::from(device.limits().min_uniform_buffer_offset_alignment.max(1));
        let uniform_stride = (size_of::<CameraUniform>() as u64).next_multiple_of(align);
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("camera"),
            size: uniform_stride * u64::from(cols * rows),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("camera"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(size_of::<CameraUniform>() as u64),
                },
                count: None,
            }],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("camera"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &uniform,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<CameraUniform>() as u64),
                }),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("camera"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let formats = [
            wgpu::TextureFormat::Rgba8Unorm,
            wgpu::TextureFormat::R32Float,
            wgpu::TextureFormat::R32Uint,
        ];
        let color_targets: Vec<Option<wgpu::ColorTargetState>> = formats
            .iter()
            .map(|&format| {
                Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })
            })
            .collect();
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Uint32];
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("camera"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: None,
                ..wgpu::PrimitiveState::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: wgpu::StencilState::default(),
                bias: wgpu::DepthBiasState::default(),
            }),
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some("fs_main"),
                compilation_options: wgpu::PipelineCompilationOptions::default(),
                targets: &color_targets,
            }),
            multiview_mask: None,
            cache: None,
        });
        let (full_w, full_h) = (width * cols, height * rows);
        let size = wgpu::Extent3d {
            width: full_w,
            height: full_h,
            depth_or_array_layers: 1,
        };
        let make_target = |format: wgpu::TextureFormat, bytes_per_pixel: u32| {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("camera target"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            let readback = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("camera readback"),
                size: u64::from(padded_row(full_w, bytes_per_pixel) * full_h),
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            Target {
                texture,
                view,
                readback,
                bytes_per_pixel,
            }
        };
        let targets = [
            make_target(formats[0], 4),
            make_target(formats[1], 4),
            make_target(formats[2], 4),
        ];
        let zbuffer = device
            .create_texture(&wgpu::TextureDescriptor {
                label: Some("z-buffer"),
                size,
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Depth32Float,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                view_formats: &[],
            })
            .create_view(&wgpu::TextureViewDescriptor::default());
        Ok(Self {
            device,
            queue,
            pipeline,
            uniform,
            bind_group,
            targets,
            zbuffer,
            floors: Vec::new(),
            width,
            height,
            cols,
            rows,
            uniform_stride,
            adapter_name,
        })
    }

    /// The adapter's name (e.g. "llvmpipe" for Mesa's software Vulkan).
    pub fn adapter_name(&self) -> &str {
        &self.adapter_name
    }

    /// Views drawn together at most.
    pub fn tiles(&self) -> usize {
        (self.cols * self.rows) as usize
    }

    /// Uploads the triangles of `floor` into slot 0; later renders show it.
    pub fn set_floor(&mut self, floor: &Floor) {
        self.set_floor_slot(0, floor);
    }

    /// Uploads the triangles of `floor` into floor slot `slot` (one per environment of a
    /// batch).
    pub fn set_floor_slot(&mut self, slot: usize, floor: &Floor) {
        let tris = floor_triangles(floor);
        let buffer = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("floor"),
                contents: bytemuck::cast_slice(&tris),
                usage: wgpu::BufferUsages::VERTEX,
            });
        if self.floors.len() <= slot {
            self.floors.resize_with(slot + 1, || None);
        }
        self.floors[slot] = Some((buffer, tris.len() as u32));
    }

    /// Renders the view from `pose` and writes RGB, depth (metres along the optical axis, 0
    /// where nothing was drawn) and the mask of `goal_class` into `body`, in `layout`'s
    /// encoding, for the modalities the layout carries.
    pub fn render(
        &mut self,
        pose: Pose2,
        goal_class: u32,
        layout: &FrameLayout,
        body: &mut [u8],
    ) -> Result<(), RenderError> {
        self.render_batch(
            &[View {
                pose,
                goal_class,
                slot: 0,
            }],
            layout,
            &mut [body],
        )
    }

    /// Renders up to [`Renderer::tiles`] views in one pass (each a tile of the targets) and
    /// writes view `i` into `bodies[i]`.
    pub fn render_batch(
        &mut self,
        views: &[View],
        layout: &FrameLayout,
        bodies: &mut [&mut [u8]],
    ) -> Result<(), RenderError> {
        let (lw, lh) = layout.image_size();
        if (lw, lh) != (self.width as usize, self.height as usize) {
            return Err(RenderError::Size {
                layout_w: lw,
                layout_h: lh,
                w: self.width as usize,
                h: self.height as usize,
            });
        }
        let n = views.len().min(bodies.len()).min(self.tiles());
        let aspect = self.width as f32 / self.height as f32;
        for (i, v) in views.iter().take(n).enumerate() {
            let (view, proj) = camera_matrices(v.pose, aspect);
            let uniform = CameraUniform {
                view_proj: mul(&proj, &view),
                view,
                goal: v.goal_class,
                pad: [0; 3],
            };
            self.queue.write_buffer(
                &self.uniform,
                i as u64 * self.uniform_stride,
                bytemuck::bytes_of(&uniform),
            );
        }
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("camera"),
            });
        {
            let attachments: Vec<Option<wgpu::RenderPassColorAttachment>> = self
                .targets
                .iter()
                .map(|t| {
                    Some(wgpu::RenderPassColorAttachment {
                        view: &t.view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })
                })
                .collect();
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("camera"),
                color_attachments: &attachments,
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.zbuffer,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            for (i, v) in views.iter().take(n).enumerate() {
                let Some(Some((buffer, count))) = self.floors.get(v.slot) else {
                    continue;
                };
                let (tx, ty) = (
                    (i as u32 % self.cols) * self.width,
                    (i as u32 / self.cols) * self.height,
                );
                pass.set_viewport(
                    tx as f32,
                    ty as f32,
                    self.width as f32,
                    self.height as f32,
                    0.0,
                    1.0,
                );
                pass.set_scissor_rect(tx, ty, self.width, self.height);
                pass.set_bind_group(
                    0,
                    &self.bind_group,
                    &[(i as u64 * self.uniform_stride) as u32],
                );
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..*count, 0..1);
            }
        }
        let (full_w, full_h) = (self.width * self.cols, self.height * self.rows);
        let size = wgpu::Extent3d {
            width: full_w,
            height: full_h,
            depth_or_array_layers: 1,
        };
        for t in &self.targets {
            encoder.copy_texture_to_buffer(
                wgpu::TexelCopyTextureInfo {
                    texture: &t.texture,
                    mip_level: 0,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                wgpu::TexelCopyBufferInfo {
                    buffer: &t.readback,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(padded_row(full_w, t.bytes_per_pixel)),
                        rows_per_image: Some(full_h),
                    },
                },
                size,
            );
        }
        self.queue.submit([encoder.finish()]);
        for t in &self.targets {
            t.readback.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        }
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        let result = self.copy_out(n, layout, bodies);
        for t in &self.targets {
            t.readback.unmap();
        }
        result
    }

    /// Copies tile `i` of the mapped readbacks into `bodies[i]`: one copy per image.
    fn copy_out(
        &self,
        n: usize,
        layout: &FrameLayout,
        bodies: &mut [&mut [u8]],
    ) -> Result<(), RenderError> {
        let mapped = |t: &Target| {
            t.readback
                .slice(..)
                .get_mapped_range()
                .map_err(|e| RenderError::Readback(format!("{e:?}")))
        };
        let (rgb_map, depth_map, mask_map) = (
            mapped(&self.targets[0])?,
            mapped(&self.targets[1])?,
            mapped(&self.targets[2])?,
        );
        let row = padded_row(self.width * self.cols, 4) as usize;
        let (w, h) = (self.width as usize, self.height as usize);
        for (i, body) in bodies.iter_mut().take(n).enumerate() {
            let (tx, ty) = ((i % self.cols as usize) * w, (i / self.cols as usize) * h);
            let mut views = layout.body_mut(body);
            if let Some(rgb) = views.rgb_mut() {
                for y in 0..h {
                    let src = &rgb_map[(ty + y) * row + tx * 4..(ty + y) * row + (tx + w) * 4];
                    for (d, s) in rgb[y * w * 3..(y + 1) * w * 3]
                        .chunks_exact_mut(3)
                        .zip(src.chunks_exact(4))
                    {
                        d.copy_from_slice(&s[..3]);
                    }
                }
            }
            if let Some(depth) = views.depth_mut() {
                for y in 0..h {
                    let src: &[f32] = bytemuck::cast_slice(
                        &depth_map[(ty + y) * row + tx * 4..(ty + y) * row + (tx + w) * 4],
                    );
                    depth[y * w..(y + 1) * w].copy_from_slice(src);
                }
            }
            if let Some(mask) = views.mask_mut() {
                for y in 0..h {
                    let src: &[u32] = bytemuck::cast_slice(
                        &mask_map[(ty + y) * row + tx * 4..(ty + y) * row + (tx + w) * 4],
                    );
                    for (m, &v) in mask[y * w..(y + 1) * w].iter_mut().zip(src) {
                        *m = u8::from(v != 0);
                    }
                }
            }
        }
        Ok(())
    }
}
