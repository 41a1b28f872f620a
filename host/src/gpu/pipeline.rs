//! The `step` kernel's compute pipelines and the bind-group layout that the
//! shader's own bindings give (naga, `shaders::bindings`).

use super::{shaders, GpuError};

/// The bind-group layout entry of a binding the shader declares.
fn layout_entry(b: &shaders::Binding) -> wgpu::BindGroupLayoutEntry {
    let ty = match b.kind {
        shaders::BindingKind::Storage { read_only } => {
            wgpu::BufferBindingType::Storage { read_only }
        }
        shaders::BindingKind::Uniform { .. } => wgpu::BufferBindingType::Uniform,
    };
    let min_binding_size = match b.kind {
        shaders::BindingKind::Uniform { size } => wgpu::BufferSize::new(size),
        shaders::BindingKind::Storage { .. } => None,
    };
    wgpu::BindGroupLayoutEntry {
        binding: b.binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size,
        },
        count: None,
    }
}

/// The `step` kernel's pipelines: one compiled with `USER_TABLES` false,
/// for chunks without user tables, and (built when a chunk first needs it)
/// one with it true. Untaken, the table branches cost lavapipe about a
/// quarter of the kernel's time; compiled out, they cost nothing.
pub struct Pipelines {
    module: wgpu::ShaderModule,
    layout: wgpu::PipelineLayout,
    plain: wgpu::ComputePipeline,
    tables: Option<wgpu::ComputePipeline>,
}

impl Pipelines {
    /// The shader module, the bind-group layout the shader's own bindings
    /// give, and the pipeline without user tables.
    pub fn new(
        device: &wgpu::Device,
        source: String,
        bindings: &[shaders::Binding],
    ) -> Result<(Pipelines, wgpu::BindGroupLayout), GpuError> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("step.wgsl (composed)"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let entries: Vec<wgpu::BindGroupLayoutEntry> = bindings.iter().map(layout_entry).collect();
        let bind_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("step bindings"),
            entries: &entries,
        });
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("step pipeline layout"),
            bind_group_layouts: &[Some(&bind_layout)],
            immediate_size: 0,
        });
        rejected_by(scope)?;
        let plain = compile(device, &module, &layout, false)?;
        let p = Pipelines {
            module,
            layout,
            plain,
            tables: None,
        };
        Ok((p, bind_layout))
    }

    /// Build the pipeline with user tables if a chunk needs it and it is
    /// not built yet.
    pub fn prepare(&mut self, device: &wgpu::Device, user_tables: bool) -> Result<(), GpuError> {
        if user_tables && self.tables.is_none() {
            self.tables = Some(compile(device, &self.module, &self.layout, true)?);
        }
        Ok(())
    }

    /// The pipeline for a chunk with or without user tables ([`Self::prepare`]d).
    pub fn for_chunk(&self, user_tables: bool) -> &wgpu::ComputePipeline {
        match (&self.tables, user_tables) {
            (Some(t), true) => t,
            (None, true) => panic!("the user-tables pipeline was not prepared"),
            (_, false) => &self.plain,
        }
    }
}

/// Compile the `step` entry point with the override `USER_TABLES`.
fn compile(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    user_tables: bool,
) -> Result<wgpu::ComputePipeline, GpuError> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let constants = [(
        shaders::USER_TABLES_OVERRIDE,
        if user_tables { 1.0 } else { 0.0 },
    )];
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(if user_tables {
            "step pipeline (user tables)"
        } else {
            "step pipeline"
        }),
        layout: Some(layout),
        module,
        entry_point: Some(shaders::ENTRY_POINT),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &constants,
            ..Default::default()
        },
        cache: None,
    });
    rejected_by(scope)?;
    Ok(pipeline)
}

/// The validation error the device reported in `scope`, as a shader error.
fn rejected_by(scope: wgpu::ErrorScopeGuard) -> Result<(), GpuError> {
    match pollster::block_on(scope.pop()) {
        Some(e) => Err(GpuError::Shader(format!(
            "the device rejected the shader: {e}"
        ))),
        None => Ok(()),
    }
}
