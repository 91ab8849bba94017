//! The compute pipeline and its bind-group layout, built from a declared list
//! of bindings rather than written out per shader.

use super::bindings::{Binding, BindingKind, BINDINGS};
use super::device::GpuContext;
use super::layout::kernel_source;
use crate::ensemble::{BackendError, GpuError, Precision};
use std::cell::OnceCell;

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

/// A kernel's entry points: each a WGSL function with its pipelines.
pub trait EntryPoint: Copy {
    /// How many entry points the kernel has.
    const COUNT: usize;
    /// This one's place among them.
    fn index(self) -> usize;
    /// The WGSL function's name.
    fn name(self) -> &'static str;
}

/// The ensemble kernel's entry points.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Entry {
    /// `integrate`: the ensemble's RK4 dispatch.
    Integrate = 0,
    /// `probe_rhs`: the right-hand side at given states, for checking the
    /// WGSL twin against the CPU's.
    ProbeRhs = 1,
}

impl EntryPoint for Entry {
    const COUNT: usize = 2;

    fn index(self) -> usize {
        self as usize
    }

    fn name(self) -> &'static str {
        match self {
            Entry::Integrate => "integrate",
            Entry::ProbeRhs => "probe_rhs",
        }
    }
}

/// A compiled kernel for one precision: its module and the bind-group
/// layout built from its binding list, and its pipelines, each built when
/// first used: per entry point, the general one and one specialised for
/// members that all have the default exponents (the WGSL override
/// `DEFAULT_EXPONENTS`; same bits, no branches on exponents).
pub struct Kernel<E: EntryPoint> {
    label: &'static str,
    precision: Precision,
    module: wgpu::ShaderModule,
    pipeline_layout: wgpu::PipelineLayout,
    pub layout: wgpu::BindGroupLayout,
    pipelines: Vec<OnceCell<wgpu::ComputePipeline>>,
    entries: std::marker::PhantomData<E>,
}

impl Kernel<Entry> {
    /// The ensemble kernel.
    pub fn new(ctx: &GpuContext, precision: Precision) -> Result<Kernel<Entry>, BackendError> {
        Kernel::build(
            ctx,
            "ensemble",
            kernel_source(precision),
            &BINDINGS,
            precision,
        )
    }
}

impl<E: EntryPoint> Kernel<E> {
    /// Compiles `source`, whose bindings are `bindings`.
    pub fn build(
        ctx: &GpuContext,
        label: &'static str,
        source: String,
        bindings: &[Binding],
        precision: Precision,
    ) -> Result<Kernel<E>, BackendError> {
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let entries: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(i, b)| layout_entry(i as u32, b.kind))
            .collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some(label),
            entries: &entries,
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(label),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        compile_check(scope, precision)?;
        Ok(Kernel {
            label,
            precision,
            module,
            pipeline_layout,
            layout,
            pipelines: (0..2 * E::COUNT).map(|_| OnceCell::new()).collect(),
            entries: std::marker::PhantomData,
        })
    }

    /// The pipeline of `entry` for members that all have the default
    /// exponents (`default_exponents`) or for any members.
    pub fn pipeline(
        &self,
        ctx: &GpuContext,
        entry: E,
        default_exponents: bool,
    ) -> Result<&wgpu::ComputePipeline, BackendError> {
        let cell = &self.pipelines[2 * entry.index() + usize::from(default_exponents)];
        if let Some(p) = cell.get() {
            return Ok(p);
        }
        let device = &ctx.device;
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let constants = [("DEFAULT_EXPONENTS", f64::from(u8::from(default_exponents)))];
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(self.label),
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

    /// Binds binding i of `bindings` (this kernel's list) to the buffer
    /// `named` gives for its name.
    pub fn bind<'a>(
        &self,
        ctx: &GpuContext,
        bindings: &[Binding],
        named: impl Fn(&str) -> &'a wgpu::Buffer,
    ) -> wgpu::BindGroup {
        let entries: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: named(b.name).as_entire_binding(),
            })
            .collect();
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(self.label),
            layout: &self.layout,
            entries: &entries,
        })
    }
}

/// The validation error a shader or pipeline raised inside `scope`, if any.
fn compile_check(scope: wgpu::ErrorScopeGuard, precision: Precision) -> Result<(), BackendError> {
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(GpuError::Compile {
            precision: precision.name(),
            message: e.to_string(),
        }
        .into()),
        None => Ok(()),
    }
}
