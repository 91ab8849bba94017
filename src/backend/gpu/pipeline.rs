//! The compute pipeline and its bind-group layout, built from a declared list
//! of bindings rather than written out per shader.

use super::bindings::{BindingKind, BINDINGS};
use super::device::GpuContext;
use super::layout::kernel_source;
use crate::ensemble::{BackendError, GpuError, Precision};
use std::cell::OnceCell;

pub(super) fn layout_entry(binding: u32, kind: BindingKind) -> wgpu::BindGroupLayoutEntry {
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

/// The kernel's entry points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// `integrate`: the ensemble's RK4 dispatch.
    Integrate = 0,
    /// `probe_rhs`: the right-hand side at given states, for checking the
    /// WGSL twin against the CPU's.
    ProbeRhs = 1,
}

impl Entry {
    /// The WGSL function's name.
    pub fn name(self) -> &'static str {
        match self {
            Entry::Integrate => "integrate",
            Entry::ProbeRhs => "probe_rhs",
        }
    }
}

/// The ensemble kernel for one precision: its module and bind-group layout,
/// and its pipelines, each built when first used: per entry point, the
/// general one and one specialised for members that all have the default
/// exponents (the WGSL override `DEFAULT_EXPONENTS`; same bits, no branches
/// on exponents).
pub struct Kernel {
    precision: Precision,
    module: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    pub layout: wgpu::BindGroupLayout,
    pipelines: [OnceCell<wgpu::ComputePipeline>; 4],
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
            .map(|(i, b)| layout_entry(i as u32, b.kind))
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
        compile_check(scope, precision)?;
        Ok(Kernel {
            precision,
            module,
            pipeline_layout,
            layout,
            pipelines: Default::default(),
        })
    }

    /// The pipeline of `entry` for members that all have the default
    /// exponents (`default_exponents`) or for any members.
    pub fn pipeline(
        &self,
        ctx: &GpuContext,
        entry: Entry,
        default_exponents: bool,
    ) -> Result<&wgpu::ComputePipeline, BackendError> {
        let cell = &self.pipelines[2 * entry as usize + default_exponents as usize];
        if let Some(p) = cell.get() {
            return Ok(p);
        }
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let constants = [("DEFAULT_EXPONENTS", f64::from(u8::from(default_exponents)))];
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("ensemble"),
            layout: Some(&self.pipeline_layout),
            module: &self.module,
            entry_point: Some(entry.name()),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            cache: None,
        });
        compile_check(scope, self.precision)?;
        Ok(cell.get_or_init(|| pipeline))
    }
}

/// The validation error a shader or pipeline raised inside `scope`, if any.
pub(super) fn compile_check(
    scope: wgpu::ErrorScopeGuard,
    precision: Precision,
) -> Result<(), BackendError> {
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(GpuError::Compile {
            precision: precision.name(),
            message: e.to_string(),
        }
        .into()),
        None => Ok(()),
    }
}
