//! The compute pipeline and its bind-group layout, built from a declared list
//! of bindings rather than written out per shader.

use super::device::GpuContext;
use super::layout::kernel_source;
use crate::ensemble::{BackendError, Precision};

/// The kernel's bindings in order: (name, kind). Binding i is `@binding(i)`.
pub const BINDINGS: [(&str, BindingKind); 8] = [
    ("job", BindingKind::Uniform),
    ("members", BindingKind::ReadOnly),
    ("states", BindingKind::ReadWrite),
    ("max_abs", BindingKind::ReadWrite),
    ("poincare", BindingKind::ReadWrite),
    ("status", BindingKind::ReadWrite),
    ("shadow", BindingKind::ReadWrite),
    ("growth", BindingKind::ReadWrite),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BindingKind {
    Uniform,
    ReadOnly,
    ReadWrite,
}

fn layout_entry(binding: u32, kind: BindingKind) -> wgpu::BindGroupLayoutEntry {
    let ty = match kind {
        BindingKind::Uniform => wgpu::BufferBindingType::Uniform,
        BindingKind::ReadOnly => wgpu::BufferBindingType::Storage { read_only: true },
        BindingKind::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
    };
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// The ensemble pipeline for one precision.
pub struct Kernel {
    pub pipeline: wgpu::ComputePipeline,
    pub layout: wgpu::BindGroupLayout,
}

impl Kernel {
    pub fn new(ctx: &GpuContext, precision: Precision) -> Result<Kernel, BackendError> {
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("ensemble"),
            source: wgpu::ShaderSource::Wgsl(kernel_source(precision).into()),
        });
        let entries: Vec<_> = BINDINGS
            .iter()
            .enumerate()
            .map(|(i, (_, kind))| layout_entry(i as u32, *kind))
            .collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("ensemble"),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("ensemble"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("ensemble"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("integrate"),
            compilation_options: Default::default(),
            cache: None,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(BackendError::Gpu(format!(
                "the {} kernel does not compile: {e}",
                precision.name()
            )));
        }
        Ok(Kernel { pipeline, layout })
    }
}
